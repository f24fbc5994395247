// freefloat-microbench: Google Benchmark of the firmware's pieces, for N = 3 (the paper robot) and
// N = 7 (the arm on its satellite), both loaded from their URDFs as the CLI loads them:
//   model/...      forward kinematics, the inertia (CRBA), J*, H*, C* (firmware/model), and the parts
//                  of the first two (the joints' sin/cos, the world-frame inertias, the CRBA pass, the
//                  base elimination) so that the profile can say what each one costs;
//   executive/...  one whole 100 Hz outer frame and one whole 1 kHz inner frame of Executive<N>::step()
//                  on a lockstep port holding a fixed measurement, in both input modes; for N = 7
//                  also the outer frame with each null-space term (null_space_variants.hpp:
//                  outer_frame_MODE_{none,joint_damping,projected,projected_reaction});
//   canopen/...    the master's encode and decode of one cycle (can_bench.cpp);
//   vs_kdl/...     Orocos KDL side by side on the 7-joint chain (kdl_bench.cpp).
// Run with --benchmark_repetitions=N --benchmark_report_aggregates_only=true: it then prints, after
// Google Benchmark's table, the medians of the KDL pairs and their ratios (KDL time / project time).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <memory>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "bench_registry.hpp"
#include "null_space_variants.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/model/sin_cos.hpp"
#include "ff/tools/run/direct_transport.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::bench {
namespace {

std::string name(const char* group, const char* what, int n) {
  return std::string(group) + "/" + what + "/N=" + std::to_string(n);
}

// ---- The model's pieces ----
template <int N>
struct ModelFixture {
  explicit ModelFixture(const description::Scenario& s) : model(model_params_or_die<N>(s.robot)) {
    for (int i = 0; i < N; ++i) q(i) = s.initial.q[static_cast<std::size_t>(i)];
    dq = sample_dq<N>();
    base = sample_base();
    // Every input of every piece, so that each one can be timed alone.
    model.update_kinematics(d, base, q);
    model.update_inertia(d);
    model.update_generalized_jacobian(d);
    model.update_reduced_inertia(d);
    model.update_bias(d, base.velocity, base.angular_velocity, dq);
  }
  model::Model<N> model;
  model::Data<N> d;
  model::BaseState base;
  model::JointVector<N> q = model::JointVector<N>::Zero();
  model::JointVector<N> dq = model::JointVector<N>::Zero();
};

template <int N>
ModelFixture<N>& model_fixture() {
  static ModelFixture<N> f(load_scenario_or_die(source_path(scenario_file(N))));
  return f;
}

// The inputs may change and the outputs are read: nothing is hoisted out of the loop or elided.
template <typename T>
void touch(T& x) {
  benchmark::DoNotOptimize(&x);
  benchmark::ClobberMemory();
}

// A piece that is one update of the model on the fixture's data (a direct call: the member is a
// template argument).
template <int N, void (model::Model<N>::*Update)(model::Data<N>&) const>
void add_update(const char* what, ModelFixture<N>* f) {
  add_piece(name("model", what, N), [f] {
    (f->model.*Update)(f->d);
    touch(f->d);
  });
}

template <int N>
void register_model() {
  using M = model::Model<N>;
  ModelFixture<N>* f = &model_fixture<N>();
  add_piece(name("model", "fk", N), [f] {
    touch(f->q);
    f->model.update_kinematics(f->d, f->base, f->q);
    touch(f->d);
  });
  add_update<N, &M::update_inertia>("inertia", f);
  // The parts of fk and inertia, each alone.
  add_piece(name("model", "sincos", N), [f] {
    touch(f->q);
    std::array<double, N> s{}, c{};
    for (int i = 0; i < N; ++i)
      model::sin_cos(f->q(i), s[static_cast<std::size_t>(i)], c[static_cast<std::size_t>(i)]);
    touch(s);
    touch(c);
  });
  add_update<N, &M::update_body_inertias>("body_inertias", f);
  add_update<N, &M::update_composite_inertia>("composite_inertia", f);
  add_update<N, &M::update_base_elimination>("base_elimination", f);
  add_piece(name("model", "jstar", N), [f] {
    f->model.update_inertia(f->d);
    f->model.update_generalized_jacobian(f->d);
    touch(f->d);
  });
  add_update<N, &M::update_generalized_jacobian>("jstar_given_inertia", f);
  add_update<N, &M::update_reduced_inertia>("hstar_given_inertia", f);
  add_piece(name("model", "cstar", N), [f] {
    touch(f->dq);
    f->model.update_bias(f->d, f->base.velocity, f->base.angular_velocity, f->dq);
    touch(f->d);
  });
}

// ---- Whole frames of the executive ----
// Each iteration is exactly one step(). The outer law runs on every frame_ % n == 0, so with n = 1
// every frame is an outer frame, and with n = 2^30 every frame after the first is an inner frame;
// the code path of each kind of frame is the one it has at n = 10. `frames_per_iteration` > 1 times
// a whole outer period at the scenario's own n (one outer frame and n − 1 inner ones).
enum class FrameKind { kOuter, kInner, kPeriod };

// `variant`: the null-space term set on the configuration in place of the scenario's (none: the
// scenario's own gains, as loaded).
template <int N>
void frame_benchmark(benchmark::State& st, executive::InputMode mode, FrameKind kind,
                     const NullSpaceVariant* variant = nullptr) {
  const description::Scenario s = load_scenario_or_die(source_path(scenario_file(N)));
  const auto model = std::make_unique<model::Model<N>>(model_params_or_die<N>(s.robot));
  executive::ExecutiveConfig config = tools::executive_config(
      s, mode == executive::InputMode::kVelocity ? description::Mode::kVelocity : description::Mode::kTorque);
  if (variant != nullptr) apply_null_space_variant<N>(config, *variant);
  const int n = config.minor_frames_per_outer;
  if (kind == FrameKind::kOuter) config.minor_frames_per_outer = 1;
  if (kind == FrameKind::kInner) config.minor_frames_per_outer = 1 << 30;
  app::ControllerConfig<N> cc;
  cc.executive = config;
  const auto direct = std::make_unique<tools::DirectTransport<N>>(model_params_or_die<N>(s.robot), cc);
  hal::sim::LockstepPort& port = direct->port();
  model::JointVector<N> q;
  for (int i = 0; i < N; ++i) q(i) = s.initial.q[static_cast<std::size_t>(i)];
  publish_fixed_measurement<N>(port, q, 0);
  const executive::Executive<N>& exec = direct->executive();
  // One frame of the controller at t = 0 (the fixed measurement's time), its status.
  auto frame = [&] {
    direct->cycle(0);
    return exec.last_record().status;
  };
  if (direct->init() != executive::ExecutiveStatus::kOk) {
    st.SkipWithError("the executive refused the configuration");
    return;
  }
  if (kind == FrameKind::kInner && frame() != executive::ExecutiveStatus::kOk) {  // frame 0: the outer law
    st.SkipWithError("the first (outer) frame failed");
    return;
  }
  const int frames = kind == FrameKind::kPeriod ? n : 1;
  const std::uint64_t writes0 = port.write_count();
  bool ok = true;
  for (auto _ : st) {
    for (int k = 0; k < frames; ++k) ok = (frame() == executive::ExecutiveStatus::kOk) && ok;
    touch(port);
  }
  if (!ok) st.SkipWithError("a frame did not return kOk");
  const bool expect_outer = kind == FrameKind::kOuter;
  if (kind != FrameKind::kPeriod && exec.last_record().outer_step != expect_outer)
    st.SkipWithError("the timed frame was not of the kind it is named after");
  st.counters["writes_per_iter"] =
      benchmark::Counter(static_cast<double>(port.write_count() - writes0), benchmark::Counter::kAvgIterations);
}

template <int N>
void register_executive() {
  using executive::InputMode;
  struct Case {
    const char* what;
    InputMode mode;
    FrameKind kind;
  };
  const Case cases[] = {
      {"outer_frame_velocity", InputMode::kVelocity, FrameKind::kOuter},
      {"inner_frame_velocity", InputMode::kVelocity, FrameKind::kInner},
      {"outer_frame_torque", InputMode::kTorque, FrameKind::kOuter},
      {"inner_frame_torque", InputMode::kTorque, FrameKind::kInner},
      {"outer_period_velocity", InputMode::kVelocity, FrameKind::kPeriod},
      {"outer_period_torque", InputMode::kTorque, FrameKind::kPeriod},
  };
  for (const Case& c : cases) {
    const InputMode mode = c.mode;
    const FrameKind kind = c.kind;
    configure(benchmark::RegisterBenchmark(name("executive", c.what, N).c_str(),
                                           [mode, kind](benchmark::State& st) { frame_benchmark<N>(st, mode, kind); }));
  }
}

// The outer frame of a redundant arm with each null-space term, in both input modes:
// executive/outer_frame_velocity_projected/N=7 and so on (the _none case equals outer_frame_velocity
// when the scenario has no term of its own).
template <int N>
void register_null_space_frames() {
  using executive::InputMode;
  for (const InputMode mode : {InputMode::kVelocity, InputMode::kTorque}) {
    for (const NullSpaceVariant v : kNullSpaceVariants) {
      const std::string what = std::string(mode == InputMode::kVelocity ? "outer_frame_velocity_" : "outer_frame_torque_") +
                               variant_name(v);
      configure(benchmark::RegisterBenchmark(name("executive", what.c_str(), N).c_str(), [mode, v](benchmark::State& st) {
        frame_benchmark<N>(st, mode, FrameKind::kOuter, &v);
      }));
    }
  }
}

// ---- Medians, and the KDL ratios ----
class MedianReporter final : public benchmark::ConsoleReporter {
 public:
  MedianReporter() : ConsoleReporter(isatty(STDOUT_FILENO) ? OO_ColorTabular : OO_Tabular) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      const bool single = r.run_type == Run::RT_Iteration;
      const std::string key = r.run_name.str();
      if (median || (single && medians_.count(key) == 0))
        medians_[key] = {to_ns(r.GetAdjustedCPUTime(), r.time_unit), to_ns(r.GetAdjustedRealTime(), r.time_unit)};
      if (median) have_median_.insert(key);
    }
  }

  void print_kdl_ratios() const {
    const std::vector<KdlPair> pairs = kdl_pairs();
    if (pairs.empty()) return;
    std::printf("\nOrocos KDL side by side, N = 7 (%s; CPU time, wall time in brackets):\n",
                have_median_.empty() ? "single runs" : "medians over the repetitions");
    std::printf("  %-32s %18s %18s %16s\n", "computation", "KDL [ns]", "freefloat [ns]", "KDL / freefloat");
    for (const KdlPair& p : pairs) {
      const auto k = medians_.find(p.kdl_benchmark), f = medians_.find(p.ff_benchmark);
      if (k == medians_.end() || f == medians_.end()) continue;
      std::printf("  %-32s %8.1f (%7.1f) %8.1f (%7.1f) %6.2fx (%5.2fx)\n", p.label.c_str(), k->second.cpu, k->second.wall,
                  f->second.cpu, f->second.wall, k->second.cpu / f->second.cpu, k->second.wall / f->second.wall);
    }
  }

 private:
  struct Times {
    double cpu = 0, wall = 0;
  };
  static double to_ns(double t, benchmark::TimeUnit u) {
    switch (u) {
      case benchmark::kNanosecond: return t;
      case benchmark::kMicrosecond: return t * 1e3;
      case benchmark::kMillisecond: return t * 1e6;
      case benchmark::kSecond: return t * 1e9;
    }
    return t;
  }
  std::map<std::string, Times> medians_;
  std::set<std::string> have_median_;
};

// --callgrind=CALLS: instead of timing, runs each piece CALLS times with callgrind's collection on
// (start valgrind --tool=callgrind with --collect-atstart=no [--instr-atstart=no]) and dumps its cost as
// "piece NAME calls=CALLS"; "piece baseline/empty calls=CALLS" is the cost of the call itself.
int callgrind_pieces(long calls) {
  std::vector<Piece> all = pieces();
  all.insert(all.begin(), Piece{"baseline/empty", [] {}});
  char label[160];
  CALLGRIND_START_INSTRUMENTATION;  // with --instr-atstart=no: the set-up is not instrumented
  for (const Piece& p : all) {
    for (int k = 0; k < 10; ++k) p.body();  // first calls: lazy binding, caches
    CALLGRIND_TOGGLE_COLLECT;
    for (long k = 0; k < calls; ++k) p.body();
    CALLGRIND_TOGGLE_COLLECT;
    std::snprintf(label, sizeof label, "piece %s calls=%ld", p.name.c_str(), calls);
    CALLGRIND_DUMP_STATS_AT(label);
  }
  std::printf("%s %zu pieces %ld times each%s\n", RUNNING_ON_VALGRIND ? "counted" : "ran", all.size(), calls,
              RUNNING_ON_VALGRIND ? "" : " (not under valgrind: nothing counted)");
  return 0;
}

}  // namespace
}  // namespace ff::bench

int main(int argc, char** argv) {
  long callgrind_calls = 0;
  for (int i = 1; i < argc; ++i) {
    if (std::strncmp(argv[i], "--callgrind=", 12) != 0) continue;
    callgrind_calls = std::atol(argv[i] + 12);
    for (int j = i; j + 1 < argc; ++j) argv[j] = argv[j + 1];
    --argc;
    break;
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  ff::bench::register_model<3>();
  ff::bench::register_model<7>();
  ff::bench::register_executive<3>();
  ff::bench::register_executive<7>();
  ff::bench::register_null_space_frames<7>();
  ff::bench::register_can_benchmarks();
  ff::bench::register_kdl_benchmarks();  // checks KDL against the model first; exits if they differ
  if (callgrind_calls > 0) return ff::bench::callgrind_pieces(callgrind_calls);
  ff::bench::MedianReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_kdl_ratios();
  benchmark::Shutdown();
  return 0;
}
