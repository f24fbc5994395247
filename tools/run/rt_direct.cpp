#include "ff/tools/run/rt_direct.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/sim/lockstep_port.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/tools/run/direct_transport.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "ff/tools/run/joint_dispatch.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace hrt = hal::rt;  // the runtime (a port); rt:: is ff::tools::rt, its statistics and plant link

std::vector<std::string> direct_phase_names() {
  return {"read", "estimate", "outer_law", "inner_loop", "write", "bus", "plant", "ground"};
}

const char* to_string(PlantPlacement p) { return p == PlantPlacement::kThread ? "thread" : "inline"; }

int other_cpu(int loop_cpu) {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  if (loop_cpu < 0 || n < 2) return -1;
  return loop_cpu == 0 ? 1 : 0;
}

std::string direct_notes(const DirectRtLoop& loop) {
  return loop.plant_text() +
         "; phases: read/estimate/outer_law/inner_loop/write = Executive::step; bus = the port's I/O (plant thread: "
         "newest measurement from the ring onto the lockstep port, the command into the ring, and the futex doorbell when it is used); "
         "plant = the simulator's step, inline only; compute = wake-up to end of the cycle; own_compute = the sum of "
         "the phases, what attributes a slip to the loop's own computation";
}

std::vector<std::pair<std::string, std::uint64_t>> DirectRtLoop::handoff_counters() const {
  const rt::PlantLink* l = link();
  if (l == nullptr) return {};
  const rt::PlantLinkCounters& c = l->counters();
  return {{"measurements_fresh", c.fresh},
          {"measurements_stale", c.stale},
          {"measurements_missing", c.missing},
          {"measurement_waits", c.waits},
          {"commands_dropped", c.commands_dropped},
          {"measurements_dropped", l->measurements_dropped()},
          {"plant_steps", l->plant_steps()},
          {"plant_wakes", c.wakes}};
}

std::string DirectRtLoop::plant_text() const {
  const rt::PlantLink* l = link();
  if (l == nullptr) return "plant inline (on the real-time thread)";
  std::string s = "plant on its own thread (";  // policy, CPU, hand-off, read policy
  s += l->config().priority > 0 && l->plant_warning().find("SCHED_FIFO") == std::string::npos
           ? "SCHED_FIFO priority " + std::to_string(l->config().priority) + ", "
           : std::string("SCHED_OTHER, ");
  s += l->plant_cpu() >= 0 ? "CPU " + std::to_string(l->plant_cpu()) : std::string("no affinity");
  s += l->config().poll_ns > 0 ? ", polls every " + std::to_string(l->config().poll_ns / 1000) + " us"
                               : std::string(", futex doorbell");
  s += l->config().max_wait_ns > 0 ? ", bounded wait " + std::to_string(l->config().max_wait_ns / 1000) + " us)"
                                   : ", newest measurement, no wait)";
  return s;
}

namespace {

static_assert(static_cast<std::size_t>(executive::Phase::kRead) == kPhRead);
static_assert(static_cast<std::size_t>(executive::Phase::kWrite) == kPhWrite);

// The executive's phase marks, timed on CLOCK_MONOTONIC into the loop's CycleStats.
class PhaseTimer final : public executive::PhaseObserver {
 public:
  explicit PhaseTimer(rt::CycleStats& stats) : stats_(stats) {}
  void frame_begin() override { last_ = hrt::monotonic_ns(); }
  void phase_end(executive::Phase p) override {
    const std::uint64_t now = hrt::monotonic_ns();
    stats_.add_phase(static_cast<std::size_t>(p), now - last_);
    last_ = now;
  }

 private:
  rt::CycleStats& stats_;
  std::uint64_t last_ = 0;
};

// The plant on the plant thread (PlantLink): the measurements publish_to_port would publish, one
// frame of Plant::advance per command. The plant's time is the number of frames it applied.
class SimPlantSide final : public rt::PlantSide {
 public:
  SimPlantSide(sim::Plant& plant, double t1, std::uint64_t t1_ns, int n)
      : plant_(plant), t1_(t1), t1_ns_(t1_ns), n_(n), command_(Eigen::VectorXd::Zero(n)) {}
  void measure(rt::PlantMeasurement& out) override {
    const std::uint64_t t = steps_ * t1_ns_;
    measure_plant(plant_, t, std::span<hal::JointMeasurement>(out.joints.data(), static_cast<std::size_t>(n_)), out.nav);
    out.stamp_ns = t;
    out.joint_count = static_cast<std::uint32_t>(n_);
  }
  void advance(const rt::PlantCommand& c) override {
    for (int i = 0; i < n_; ++i) command_(i) = c.value[static_cast<std::size_t>(i)];
    plant_.advance(t1_, command_);
    ++steps_;
  }

 private:
  sim::Plant& plant_;
  double t1_;
  std::uint64_t t1_ns_;
  int n_;
  Eigen::VectorXd command_;
  std::uint64_t steps_ = 0;
};

template <int N>
class Loop final : public DirectRtLoop, private hrt::CycleBody, private hrt::CycleMonitor {
 public:
  Loop(const description::Scenario& s, description::Mode mode, description::VelocityDrive drive,
       const model::ModelParams<N>& params, const rt::StatsConfig& sc, const DirectLoopOptions& o)
      : stats_(direct_phase_names(), sc),
        timer_(stats_),
        t1_(s.rates.inner_period),
        t1_ns_(static_cast<std::uint64_t>(std::llround(s.rates.inner_period * 1e9))),
        command_(Eigen::VectorXd::Zero(N)),
        placement_(o.plant),
        options_(o) {
    if (o.invalid_measurement_at_s >= 0.0)
      invalid_frame_ = static_cast<std::uint64_t>(std::llround(o.invalid_measurement_at_s / s.rates.inner_period));
    static_assert(N <= static_cast<int>(rt::kLinkMaxJoints));
    direct_ = std::make_unique<DirectTransport<N>>(params, controller_config<N>(s, mode, drive), &timer_);
    timeline_ = command_timeline(s);
    plant_ = make_plant(s, mode, drive);
    if (placement_ == PlantPlacement::kThread) {
      plant_side_ = std::make_unique<SimPlantSide>(*plant_, t1_, t1_ns_, N);
      link_ = std::make_unique<rt::PlantLink>(o.link);
    }
  }
  ~Loop() override { stop_plant(); }
  bool init(std::string& error) {
    if (const executive::ExecutiveStatus st = direct_->init(); st != executive::ExecutiveStatus::kOk) {
      error = std::string("the executive refused the configuration: ") + executive::to_string(st);
      return false;
    }
    direct_->controller().set_timeline(timeline_);
    if (options_.ground) {
      ground_ = std::make_unique<rt::GroundLink>();
      if (!ground_->start(options_.ground_link, t1_, error)) return false;
    }
    if (link_ && !link_->start(*plant_side_, error)) {
      error = "the plant thread did not start: " + error;
      return false;
    }
    return true;
  }

  hrt::RunStatus run(hrt::PeriodicTask& task, std::uint64_t cycles, hrt::CycleMonitor* extra) override {
    extra_ = extra;
    return task.run(*this, cycles, this);
  }
  rt::CycleStats& stats() override { return stats_; }
  std::uint64_t frames() const override { return frame_; }
  double max_position_error() const override { return max_error_; }
  double last_position_error() const override { return direct_->executive().last_record().position_error; }
  std::uint64_t executive_faults() const override { return faults_; }
  std::uint64_t period_ns() const override { return t1_ns_; }
  PlantPlacement plant_placement() const override { return placement_; }
  const rt::PlantLink* link() const override { return link_.get(); }
  void stop_plant() override {
    if (link_) link_->stop();
  }
  const rt::GroundLink* ground() const override { return ground_.get(); }
  void stop_ground() override {
    if (!ground_) return;
    ground_->flush(direct_->controller());
    ground_->stop();
  }

 private:
  void on_cycle(const hrt::CycleTiming& t) override {
    stats_.on_cycle(t);
    if (extra_ != nullptr) extra_->on_cycle(t);
    // The run of consecutive slips goes to the fault monitor (fault slip_run at its limit).
    direct_->controller().cycle_ended(t.slipped);
  }
  // Every phase this body measures is its own work: the executive's phases, the port's I/O and,
  // inline, the plant.
  std::uint64_t own_compute_ns() const override { return stats_.phase_sum_ns(); }

  bool cycle(const hrt::CycleTiming&) override {
    if (link_) return cycle_with_plant_thread();
    const std::uint64_t a = hrt::monotonic_ns();
    publish_to_port(direct_->port(), *plant_, frame_ * t1_ns_);
    inject();
    stats_.add_phase(kPhBus, hrt::monotonic_ns() - a);
    step();
    const std::uint64_t b = hrt::monotonic_ns();
    direct_->command(command_);
    const std::uint64_t c = hrt::monotonic_ns();
    stats_.add_phase(kPhBus, c - b);
    plant_->advance(t1_, command_);
    stats_.add_phase(kPhPlant, hrt::monotonic_ns() - c);
    finish_frame();
    return true;
  }

  bool cycle_with_plant_thread() {
    const std::uint64_t a = hrt::monotonic_ns();
    const rt::PlantMeasurement* m = nullptr;
    link_->take_measurement(frame_, m);
    hal::sim::LockstepPort& port = direct_->port();
    if (m != nullptr) {
      port.publish_joints(std::span<const hal::JointMeasurement>(m->joints.data(), N));
      port.publish_navigation(m->nav);
    }
    port.set_time_ns(frame_ * t1_ns_);
    inject();
    stats_.add_phase(kPhBus, hrt::monotonic_ns() - a);
    step();
    const std::uint64_t b = hrt::monotonic_ns();
    rt::PlantCommand c;
    c.sequence = frame_;
    c.mode = port.command_mode();
    c.joint_count = N;
    const std::span<const double> cmd = port.command();
    for (std::size_t i = 0; i < static_cast<std::size_t>(N); ++i) c.value[i] = cmd[i];
    link_->send_command(c);
    stats_.add_phase(kPhBus, hrt::monotonic_ns() - b);
    finish_frame();
    return true;
  }

  void step() {
    direct_->cycle(frame_ * t1_ns_);
    if (direct_->executive().last_record().status != executive::ExecutiveStatus::kOk) ++faults_;
  }

  // The injected invalid measurement: joint 1's velocity of this frame's sample is NaN.
  void inject() {
    if (frame_ != invalid_frame_) return;
    hal::sim::LockstepPort& port = direct_->port();
    std::array<hal::JointMeasurement, N> j{};
    if (port.read(std::span<hal::JointMeasurement>(j)) != hal::Status::kOk) return;
    j[0].velocity_rad_s = std::numeric_limits<double>::quiet_NaN();
    port.publish_joints(std::span<const hal::JointMeasurement>(j));
  }

  void finish_frame() {
    const double e = direct_->executive().last_record().position_error;
    if (e > max_error_) max_error_ = e;
    if (ground_) {
      const std::uint64_t a = hrt::monotonic_ns();
      ground_->after_frame(direct_->controller());
      stats_.add_phase(kPhGround, hrt::monotonic_ns() - a);
    }
    ++frame_;
  }

  rt::CycleStats stats_;
  PhaseTimer timer_;
  std::unique_ptr<DirectTransport<N>> direct_;
  std::vector<app::TimedCommand> timeline_;  // the scenario's commands
  std::unique_ptr<rt::GroundLink> ground_;
  std::unique_ptr<sim::Plant> plant_;
  double t1_;
  std::uint64_t t1_ns_;
  Eigen::VectorXd command_;
  PlantPlacement placement_;
  DirectLoopOptions options_;
  std::uint64_t invalid_frame_ = ~std::uint64_t{0};
  std::unique_ptr<SimPlantSide> plant_side_;
  std::unique_ptr<rt::PlantLink> link_;  // after the plant: destroyed (stopped) before it
  std::uint64_t frame_ = 0;
  std::uint64_t faults_ = 0;
  double max_error_ = 0.0;
  hrt::CycleMonitor* extra_ = nullptr;
};

template <int N>
std::unique_ptr<DirectRtLoop> make_loop(const description::Scenario& s, description::Mode mode,
                                        description::VelocityDrive drive, const rt::StatsConfig& sc,
                                        const DirectLoopOptions& o, std::string& error) {
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(s.robot, params, error)) return nullptr;
  auto loop = std::make_unique<Loop<N>>(s, mode, drive, params, sc, o);
  if (!loop->init(error)) return nullptr;
  return loop;
}

hrt::PeriodicTask* g_task = nullptr;
void on_signal(int) {
  if (g_task != nullptr) g_task->request_stop();
}

}  // namespace

std::unique_ptr<DirectRtLoop> DirectRtLoop::create(const description::Scenario& s, description::Mode mode,
                                                   description::VelocityDrive drive, const rt::StatsConfig& sc,
                                                   std::string& error, const DirectLoopOptions& o) {
  std::unique_ptr<DirectRtLoop> loop;
  error = direct_run_refusal(s);
  if (!error.empty() || !description::check_plant_robot(s, error)) return loop;
  if (!with_joint_count(s.robot.joints.size(), [&](auto n) { loop = make_loop<n()>(s, mode, drive, sc, o, error); }))
    error = s.robot.source_file + ": " + std::to_string(s.robot.joints.size()) + " joints; " + supported_joint_counts();
  return loop;
}

namespace {

// Runs the loop for `cycles` periods; SIGINT and SIGTERM stop it at the end of the current cycle.
hrt::RunStatus run_until_signalled(DirectRtLoop& loop, hrt::PeriodicTask& task, std::uint64_t cycles) {
  g_task = &task;
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const hrt::RunStatus status = loop.run(task, cycles);
  g_task = nullptr;
  return status;
}

// The timing report of the run: printed, and with an output directory written to summary.json
// (cycles.csv is the log writer's). A slip fault fails the run.
int report_direct_run(const description::Scenario& scenario, const DirectRtOptions& o, DirectRtLoop& loop,
                      const hrt::PeriodicTask& task, hrt::RunStatus status, const hrt::RealtimeSetup& setup,
                      std::uint64_t period_ns, const rt::CycleLogWriter& log) {
  rt::TimingSummary s = rt::make_summary(loop.stats(), task.counters(), status, setup, period_ns);
  s.label = "freefloat-fw " + scenario.name + ", direct port, real time";
  s.notes = direct_notes(loop);
  s.extra_counters = loop.handoff_counters();
  if (const rt::PlantLink* l = loop.link(); l != nullptr && !l->plant_warning().empty())
    s.setup.warnings.push_back(l->plant_warning());
  if (const rt::GroundLink* g = loop.ground(); g != nullptr && !g->warning().empty())
    s.setup.warnings.push_back(g->warning());
  if (rt::SpscRing<rt::CycleSample>* ring = loop.stats().log(); ring != nullptr) s.log_dropped = ring->dropped();
  rt::print_summary(stdout, s);
  std::printf("  executive: %llu frames, %llu with a fault status; max |e_P| %.3f mm, last %.4f mm\n",
              static_cast<unsigned long long>(loop.frames()), static_cast<unsigned long long>(loop.executive_faults()),
              1e3 * loop.max_position_error(), 1e3 * loop.last_position_error());
  if (const rt::GroundLink* g = loop.ground(); g != nullptr) {
    const rt::GroundLinkCounters& k = g->counters();
    std::uint64_t refused = 0;
    for (const auto& r : k.decode_refused) refused += r.load();
    std::printf("  ground link: %llu telemetry (%llu dropped), %llu events (%llu dropped), %llu acks; %llu sent, "
                "%llu send failures; %llu received, %llu commands, %llu refused undecoded, %llu dropped\n",
                static_cast<unsigned long long>(k.telemetry_queued.load()),
                static_cast<unsigned long long>(k.telemetry_dropped.load()),
                static_cast<unsigned long long>(k.events_queued.load()),
                static_cast<unsigned long long>(k.events_dropped.load()),
                static_cast<unsigned long long>(k.acks_queued.load()), static_cast<unsigned long long>(k.sent.load()),
                static_cast<unsigned long long>(k.send_failures.load()), static_cast<unsigned long long>(k.received.load()),
                static_cast<unsigned long long>(k.commands_decoded.load()), static_cast<unsigned long long>(refused),
                static_cast<unsigned long long>(k.commands_dropped.load()));
  }
  if (!o.out_dir.empty()) {
    std::string error;
    if (!rt::write_summary_json(o.out_dir + "/summary.json", s, error)) {
      std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
      return kExitRunFailed;
    }
    std::printf("  wrote %s/summary.json, %s/cycles.csv (%llu records)\n", o.out_dir.c_str(), o.out_dir.c_str(),
                static_cast<unsigned long long>(log.written()));
  }
  if (status == hrt::RunStatus::kSlipFault) {
    std::fflush(stdout);
    std::fprintf(stderr, "freefloat-fw: error: %s after %llu cycles\n", hrt::to_string(status),
                 static_cast<unsigned long long>(task.counters().cycles));
    return kExitRunFailed;
  }
  return kExitOk;
}

}  // namespace

int run_firmware_direct_realtime(const description::Scenario& scenario, const DirectRtOptions& o) {
  rt::StatsConfig sc;
  sc.log_capacity = o.out_dir.empty() ? 0 : 16384;
  std::string error;
  DirectLoopOptions lo = o.loop;
  if (o.plant_cpu_auto && lo.link.cpu < 0) lo.link.cpu = other_cpu(o.rt.cpu);
  if (lo.ground_link.cpu < 0) lo.ground_link.cpu = other_cpu(o.rt.cpu);
  const std::unique_ptr<DirectRtLoop> loop = DirectRtLoop::create(scenario, o.mode, o.drive, sc, error, lo);
  if (!loop) {
    std::fprintf(stderr, "freefloat-fw: error: %s: %s\n", scenario.source_file.c_str(), error.c_str());
    return kExitBadInput;
  }
  if (!o.out_dir.empty()) mkdir(o.out_dir.c_str(), 0777);
  rt::CycleLogWriter log;
  if (rt::SpscRing<rt::CycleSample>* ring = loop->stats().log(); ring != nullptr) {
    // Started before the real-time set-up, and SCHED_OTHER in any case.
    if (!log.start(*ring, direct_phase_names(), o.out_dir + "/cycles.csv", error)) {
      std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
      return kExitBadInput;
    }
  }
  hrt::LinuxOs os;
  hrt::RealtimeRuntime runtime(os);
  hrt::RealtimeConfig rc = o.rt;
  rc.period_ns = loop->period_ns();
  const hrt::RealtimeSetup& setup = runtime.setup(rc);
  const double duration = o.duration_s > 0.0 ? o.duration_s : scenario.duration;
  const auto cycles = static_cast<std::uint64_t>(std::llround(duration * 1e9 / static_cast<double>(rc.period_ns)));
  std::printf("freefloat-fw: %s on the direct port in real time: %llu cycles of %.3f ms, %s; %s\n",
              scenario.name.c_str(), static_cast<unsigned long long>(cycles), static_cast<double>(rc.period_ns) * 1e-6,
              setup.policy_text().c_str(), loop->plant_text().c_str());
  if (const rt::GroundLink* g = loop->ground(); g != nullptr) {
    const std::string& listen = o.loop.ground_link.listen;
    std::printf("freefloat-fw: ground link: telemetry and events to %s, commands on %s:%u\n",
                o.loop.ground_link.send_to.c_str(), listen.substr(0, listen.rfind(':')).c_str(),
                static_cast<unsigned>(g->command_port()));
  }
  std::fflush(stdout);

  hrt::MonotonicClock clock;
  hrt::PeriodicTask task(clock, rc.period_ns, rc.max_consecutive_slips);
  const hrt::RunStatus status = run_until_signalled(*loop, task, cycles);
  loop->stop_plant();
  loop->stop_ground();
  log.stop();
  return report_direct_run(scenario, o, *loop, task, status, setup, rc.period_ns, log);
}

}  // namespace ff::tools
