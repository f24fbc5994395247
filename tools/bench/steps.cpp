// freefloat-steps: the paper scenario's executive, frame by frame, for instruction counts.
//
//   freefloat-steps record SCENARIO torque|velocity FILE
//       Runs the scenario in one process on the direct port (executive + simulator in lockstep, as
//       `freefloat run --bus direct` does) and writes every frame's measurement and command to FILE.
//   freefloat-steps replay SCENARIO torque|velocity FILE
//       Runs a fresh executive on the recorded measurements, without the simulator, and checks that
//       it sends the recorded commands bit for bit (the executive is deterministic, so this is the
//       closed-loop run's sequence of steps). Under `valgrind --tool=callgrind --collect-atstart=no`
//       only step() is counted (add --instr-atstart=no: instrumentation starts at the loop), and every
//       step ends with a dump named "outer K" or "inner K":
//       one instruction count per step. Natively it prints each step's wall time instead.
//
// Splitting the run this way keeps the simulator (by far the larger cost) out of valgrind.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/run/direct_transport.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::bench {
namespace {

constexpr std::uint32_t kMagic = 0x66667331;  // "ffs1"

template <int N>
struct Frame {
  std::array<hal::JointMeasurement, N> joints{};
  hal::BaseNavState nav{};
  std::uint64_t t_ns = 0;
  std::array<double, N> command{};
  std::uint8_t outer = 0;
  std::uint8_t wrote = 0;
};

template <int N>
void publish(hal::sim::LockstepPort& port, const Frame<N>& f) {
  port.publish_joints(std::span<const hal::JointMeasurement>(f.joints.data(), f.joints.size()));
  port.publish_navigation(f.nav);
  port.set_time_ns(f.t_ns);
}

// What runner.cpp's direct run publishes: the plant's state, stamped now.
template <int N>
Frame<N> measure(const sim::Plant& plant, std::uint64_t t_ns) {
  Frame<N> f;
  const sim::PlantState& st = plant.state();
  for (int i = 0; i < N; ++i) {
    auto& m = f.joints[static_cast<std::size_t>(i)];
    m.position_rad = st.q(i);
    m.velocity_rad_s = st.dq(i);
    m.torque_nm = plant.applied_torque().size() == st.q.size() ? plant.applied_torque()(i) : 0.0;
    m.stamp_ns = t_ns;
    m.health = hal::JointHealth::kOk;
  }
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    f.nav.position_m[u] = st.base_position(i);
    f.nav.velocity_m_s[u] = st.base_velocity(i);
    f.nav.angular_velocity_rad_s[u] = st.base_angular_velocity(i);
  }
  f.nav.attitude_wxyz = {st.base_attitude.w(), st.base_attitude.x(), st.base_attitude.y(), st.base_attitude.z()};
  f.nav.stamp_ns = t_ns;
  f.nav.health = hal::NavHealth::kOk;
  f.t_ns = t_ns;
  return f;
}

struct Run {
  description::Scenario scenario;
  description::Mode mode = description::Mode::kTorque;
  long frames = 0;
  std::uint64_t t1_ns = 0;
};

// The firmware as the direct run has it (the fault protection at its defaults: the benchmark times
// the law, whatever the limits), initialised.
template <int N>
std::unique_ptr<tools::DirectTransport<N>> make_direct(const Run& r) {
  app::ControllerConfig<N> config;
  config.executive = tools::executive_config(r.scenario, r.mode);
  auto direct = std::make_unique<tools::DirectTransport<N>>(model_params_or_die<N>(r.scenario.robot), config);
  if (direct->init() != executive::ExecutiveStatus::kOk) die("the executive refused the scenario's configuration");
  return direct;
}

template <int N>
int record(const Run& r, const std::string& file) {
  const auto direct = make_direct<N>(r);
  hal::sim::LockstepPort& port = direct->port();
  const executive::Executive<N>& exec = direct->executive();
  const std::unique_ptr<sim::Plant> plant = tools::make_plant(r.scenario, r.mode, r.scenario.drives.velocity_drive);
  std::vector<Frame<N>> frames(static_cast<std::size_t>(r.frames));
  Eigen::VectorXd command = Eigen::VectorXd::Zero(N);
  for (long k = 0; k < r.frames; ++k) {
    Frame<N>& f = frames[static_cast<std::size_t>(k)];
    f = measure<N>(*plant, static_cast<std::uint64_t>(k) * r.t1_ns);
    publish<N>(port, f);
    const std::uint64_t writes = port.write_count();
    direct->cycle(f.t_ns);
    f.outer = exec.last_record().outer_step ? 1 : 0;
    f.wrote = port.write_count() != writes ? 1 : 0;
    for (int i = 0; i < N; ++i) command(i) = f.command[static_cast<std::size_t>(i)] = port.command()[static_cast<std::size_t>(i)];
    plant->advance(r.scenario.rates.inner_period, command);
  }
  std::FILE* out = std::fopen(file.c_str(), "wb");
  if (!out) die(file + ": cannot write");
  const std::uint32_t header[3] = {kMagic, static_cast<std::uint32_t>(N), static_cast<std::uint32_t>(frames.size())};
  bool ok = std::fwrite(header, sizeof header, 1, out) == 1 &&
            std::fwrite(frames.data(), sizeof(Frame<N>), frames.size(), out) == frames.size();
  ok = std::fclose(out) == 0 && ok;
  if (!ok) die(file + ": write failed");
  std::printf("recorded %ld frames (%llu outer steps) of %s, %s input, to %s\n", r.frames,
              static_cast<unsigned long long>(exec.counters().outer_steps), r.scenario.name.c_str(),
              description::to_string(r.mode), file.c_str());
  return 0;
}

struct Stats {
  double min = 0, median = 0, p99 = 0, max = 0;
};
Stats stats(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.min = v.front();
  s.max = v.back();
  s.median = v[v.size() / 2];
  s.p99 = v[std::min(v.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(v.size())))];
  return s;
}

template <int N>
int replay(const Run& r, const std::string& file) {
  std::FILE* in = std::fopen(file.c_str(), "rb");
  if (!in) die(file + ": cannot read (record it first)");
  std::uint32_t header[3] = {};
  if (std::fread(header, sizeof header, 1, in) != 1 || header[0] != kMagic || header[1] != static_cast<std::uint32_t>(N))
    die(file + ": not a recording of this joint count");
  std::vector<Frame<N>> frames(header[2]);
  const bool ok = std::fread(frames.data(), sizeof(Frame<N>), frames.size(), in) == frames.size();
  std::fclose(in);
  if (!ok) die(file + ": truncated");

  const auto direct = make_direct<N>(r);
  hal::sim::LockstepPort& port = direct->port();
  const executive::Executive<N>& exec = direct->executive();
  const bool under_valgrind = RUNNING_ON_VALGRIND != 0;
  std::vector<double> outer_ns, inner_ns;
  outer_ns.reserve(frames.size());
  inner_ns.reserve(frames.size());
  long mismatches = 0;
  char label[48];
  // Under --instr-atstart=no the set-up (YAML, URDF) is not even instrumented: each dump then
  // walks only the code of the loop, which keeps 15 000 dumps fast.
  CALLGRIND_START_INSTRUMENTATION;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame<N>& f = frames[k];
    publish<N>(port, f);
    const std::uint64_t writes = port.write_count();
    const auto t0 = std::chrono::steady_clock::now();
    CALLGRIND_TOGGLE_COLLECT;
    direct->cycle(f.t_ns);
    CALLGRIND_TOGGLE_COLLECT;
    const auto t1 = std::chrono::steady_clock::now();
    const bool outer = exec.last_record().outer_step;
    std::snprintf(label, sizeof label, "%s %zu", outer ? "outer" : "inner", k);
    CALLGRIND_DUMP_STATS_AT(label);
    (outer ? outer_ns : inner_ns).push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    bool same = (outer ? 1 : 0) == f.outer && (port.write_count() != writes ? 1 : 0) == f.wrote;
    for (int i = 0; i < N; ++i)
      same = same && std::memcmp(&port.command()[static_cast<std::size_t>(i)], &f.command[static_cast<std::size_t>(i)],
                                 sizeof(double)) == 0;
    if (!same) ++mismatches;
  }
  std::printf("replayed %zu frames of %s, %s input: %zu outer and %zu inner steps; %ld frames differ from the recording\n",
              frames.size(), r.scenario.name.c_str(), description::to_string(r.mode), outer_ns.size(), inner_ns.size(),
              mismatches);
  if (!under_valgrind) {
    const Stats o = stats(outer_ns), i = stats(inner_ns);
    std::printf("  wall time per step [ns] (noisy; callgrind counts instructions): outer min %.0f median %.0f p99 %.0f max %.0f;"
                " inner min %.0f median %.0f p99 %.0f max %.0f\n",
                o.min, o.median, o.p99, o.max, i.min, i.median, i.p99, i.max);
  }
  return mismatches == 0 ? 0 : 1;
}

int usage() {
  std::fprintf(stderr, "usage: freefloat-steps record|replay SCENARIO.yaml torque|velocity FILE\n");
  return 2;
}

}  // namespace
}  // namespace ff::bench

int main(int argc, char** argv) {
  using namespace ff;
  if (argc != 5) return bench::usage();
  const std::string command = argv[1];
  if (command != "record" && command != "replay") return bench::usage();
  bench::Run r;
  r.scenario = bench::load_scenario_or_die(argv[2]);
  if (!description::parse_mode(argv[3], r.mode)) return bench::usage();
  r.frames = std::lround(r.scenario.duration / r.scenario.rates.inner_period);
  r.t1_ns = static_cast<std::uint64_t>(std::llround(r.scenario.rates.inner_period * 1e9));
  const std::size_t n = r.scenario.robot.joints.size();
  if (n == 3) return command == "record" ? bench::record<3>(r, argv[4]) : bench::replay<3>(r, argv[4]);
  if (n == 7) return command == "record" ? bench::record<7>(r, argv[4]) : bench::replay<7>(r, argv[4]);
  bench::die("freefloat-steps is built for N = 3 and N = 7");
}
