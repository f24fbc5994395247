#include "ff/tools/run/fw_process.hpp"

#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/tools/realtime/cycle_stats.hpp"
#include "ff/tools/run/fault_telemetry.hpp"
#include "ff/tools/run/summary_json.hpp"

namespace ff::tools {

namespace co = hal::canopen;
namespace hrt = hal::rt;  // the runtime (a port); rt:: is ff::tools::rt, its statistics and report

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kRealtimeSlotNs = 600'000;        // real time: the compute slot starts 600 µs after SYNC
constexpr std::uint64_t kFaultedLockstepWaitNs = 100'000'000;  // lockstep with faults: a frame may never come

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

// What the master listens to: the joints' and the nav node's TPDOs, SDO replies, heartbeats, EMCY.
std::vector<hal::CanFilter> master_filters(int joints) {
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < joints; ++j) {
    const auto n = static_cast<std::uint8_t>(co::kFirstJointNode + j);
    for (const std::uint32_t id : {co::tpdo_id(1, n), co::tpdo_id(2, n), co::sdo_tx_id(n), co::heartbeat_id(n), co::emcy_id(n)})
      filters.push_back(hal::CanFilter::standard(id));
  }
  for (int i = 0; i < co::kNavFrames; ++i) filters.push_back(hal::CanFilter::standard(co::nav_frame_id(i)));
  for (const std::uint32_t id : {co::sdo_tx_id(co::kNavNode), co::heartbeat_id(co::kNavNode), co::emcy_id(co::kNavNode)})
    filters.push_back(hal::CanFilter::standard(id));
  return filters;
}

// The clock the candump log is stamped with: the controller's cycle time.
template <int N>
class ControllerTime final : public hal::Clock {
 public:
  explicit ControllerTime(const std::uint64_t& t) : t_(t) {}
  [[nodiscard]] std::uint64_t now_ns() const override { return t_; }

 private:
  const std::uint64_t& t_;
};

enum class Next { kGoOn, kDone, kFailed };

// One cycle of the SocketCAN transport: SYNC, the wait for the frames due (lockstep: all of them,
// bounded; real time: until the compute slot), compute.
template <int N>
class SocketCanCycle {
 public:
  SocketCanCycle(app::Controller<N>& c, hal::socketcan::SocketCanPort& socket, const FirmwareRunOptions& o,
                 std::uint64_t t_start, std::uint64_t t1_ns, long frames, FaultTelemetry& telemetry, RunSummary& summary)
      : c_(c), socket_(socket), o_(o), t_start_(t_start), t1_ns_(t1_ns), frames_(frames), telemetry_(telemetry),
        summary_(summary) {}

  Next operator()(long cycle, std::uint64_t& t) {
    t = t_start_ + static_cast<std::uint64_t>(cycle) * t1_ns_;
    c_.begin_cycle(t);
    const std::uint64_t wait = o_.realtime          ? kRealtimeSlotNs
                               : o_.faults_injected ? kFaultedLockstepWaitNs
                                                    : static_cast<std::uint64_t>(o_.timeout_s) * 1'000'000'000ull;
    const std::uint64_t wait_until = monotonic_ns() + wait;
    while (!c_.receive()) {
      const std::uint64_t now = monotonic_ns();
      if (now >= wait_until) break;
      socket_.wait_readable(static_cast<int>(std::max<std::uint64_t>(1, (wait_until - now) / kMs)));
    }
    if (!c_.cycle_complete()) {
      ++late_cycles;
      if (!o_.realtime && !o_.faults_injected) {
        std::fprintf(stderr, "freefloat-fw: error: cycle %ld: the frames due after SYNC did not arrive within %d s\n",
                     cycle, o_.timeout_s);
        return Next::kFailed;
      }
    }
    if (c_.running() && k == frames_) return Next::kDone;
    const app::CycleOutcome outcome = c_.compute();
    if (outcome == app::CycleOutcome::kWarmupFailed) {
      char text[200];
      c_.describe_failure(text, sizeof text);
      std::fprintf(stderr, "freefloat-fw: error: %s\n", text);
      return Next::kFailed;
    }
    if (outcome == app::CycleOutcome::kStepped) {
      telemetry_.record<N>(c_.executive().last_record(), c_.executive().fault_log(), summary_);
      ++k;
    }
    return Next::kGoOn;
  }

  long k = 0;
  std::uint64_t late_cycles = 0;

 private:
  app::Controller<N>& c_;
  hal::socketcan::SocketCanPort& socket_;
  const FirmwareRunOptions& o_;
  std::uint64_t t_start_, t1_ns_;
  long frames_;
  FaultTelemetry& telemetry_;
  RunSummary& summary_;
};

// The real-time runtime's view of the cycle: the body runs it; the monitor feeds the statistics
// and hands each cycle's slip to the controller (its run of slips reaches the fault monitor).
template <int N>
class RealtimeBody final : public hrt::CycleBody, public hrt::CycleMonitor {
 public:
  RealtimeBody(SocketCanCycle<N>& cycle, std::uint64_t& t, app::Controller<N>& c, rt::CycleStats& stats)
      : cycle_(cycle), t_(t), c_(c), stats_(stats) {}
  static std::uint64_t cpu_ns() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
  }
  bool cycle(const hrt::CycleTiming& ct) override {
    cpu0_ = cpu_ns();
    next = cycle_(static_cast<long>(ct.index), t_);
    return next == Next::kGoOn;
  }
  // Own computation: the CPU time the thread used in the cycle, so that neither the wait for the
  // drives' frames nor a preemption counts as its own.
  [[nodiscard]] std::uint64_t own_compute_ns() const override { return cpu_ns() - cpu0_; }
  void on_cycle(const hrt::CycleTiming& ct) override {
    stats_.on_cycle(ct);
    c_.cycle_ended(ct.slipped);
  }
  Next next = Next::kGoOn;

 private:
  SocketCanCycle<N>& cycle_;
  std::uint64_t& t_;
  app::Controller<N>& c_;
  rt::CycleStats& stats_;
  std::uint64_t cpu0_ = 0;
};

bool write_fault_summary(const std::string& dir, const RunSummary& s) {
  std::string error;
  if (write_fault_summary_json(s, dir + "/fault_summary.json", error)) return true;
  std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
  return false;
}

}  // namespace

template <int N>
int run_firmware_can(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config,
                     const FirmwareRunOptions& o) {
  hal::socketcan::SocketCanPort socket;
  if (!socket.open(o.interface_name, master_filters(N))) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", socket.error().c_str());
    return kExitRunFailed;
  }
  std::uint64_t t = 0;
  const ControllerTime<N> stamp_clock(t);
  hal::log::CandumpWriter candump;
  if (!o.candump.empty() && !candump.open(o.candump, o.interface_name)) {
    std::fprintf(stderr, "freefloat-fw: error: %s: %s\n", o.candump.c_str(), candump.error().c_str());
    return kExitBadInput;
  }
  hal::log::LoggingCanPort logged(socket, candump, &stamp_clock);
  hal::CanPort& port = candump.is_open() ? static_cast<hal::CanPort&>(logged) : socket;
  const auto controller = std::make_unique<app::Controller<N>>(params, config, port);
  if (controller->init() != executive::ExecutiveStatus::kOk) {
    std::fprintf(stderr, "freefloat-fw: error: the executive refused the configuration\n");
    return kExitBadInput;
  }

  // Start-up: one tick per millisecond of the controller's clock.
  const std::uint64_t wall_limit = monotonic_ns() + static_cast<std::uint64_t>(o.timeout_s) * 1'000'000'000ull;
  while (!controller->operational() && !controller->failed()) {
    controller->startup_tick(t);
    if (monotonic_ns() > wall_limit) break;
    socket.wait_readable(1);
    t += kMs;
  }
  if (!controller->operational()) {
    char text[200];
    controller->describe_failure(text, sizeof text);
    std::fprintf(stderr, "freefloat-fw: error: CAN start-up on %s failed: %s\n", o.interface_name.c_str(), text);
    return kExitRunFailed;
  }
  const std::uint64_t startup_ms = t / kMs;
  t += kMs;

  const double t1 = config.executive.inner_period;
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  const auto frames = static_cast<long>(std::lround(o.duration_s / t1));
  FaultTelemetry telemetry(t1, o.first_fault_s);
  RunSummary fault_summary;
  if (std::string e; !o.telemetry_dir.empty() && (mkdir(o.telemetry_dir.c_str(), 0777), !telemetry.open(o.telemetry_dir, e))) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", e.c_str());
    return kExitBadInput;
  }
  SocketCanCycle<N> one_cycle(*controller, socket, o, t, t1_ns, frames, telemetry, fault_summary);

  hrt::RealtimeSetup setup;
  hrt::LoopCounters loop_counters;
  hrt::RunStatus run_status = hrt::RunStatus::kCompleted;
  std::unique_ptr<rt::CycleStats> stats;
  if (!o.realtime) {
    for (long cycle = 0;; ++cycle) {
      const Next n = one_cycle(cycle, t);
      if (n == Next::kFailed) return kExitRunFailed;
      if (n == Next::kDone) break;
    }
  } else {
    // SCHED_FIFO, mlockall, prefaulted stack (each refused setting is a named warning and the run
    // goes on), SYNC at absolute CLOCK_MONOTONIC deadlines, slips skipped and counted.
    stats = std::make_unique<rt::CycleStats>(std::vector<std::string>{});
    hrt::LinuxOs os;
    hrt::RealtimeRuntime runtime(os);
    hrt::RealtimeConfig rc;
    rc.period_ns = t1_ns;
    rc.priority = o.priority;
    rc.cpu = o.cpu;
    setup = runtime.setup(rc);
    std::printf("freefloat-fw: real time on %s: %s, memory %s\n", o.interface_name.c_str(), setup.policy_text().c_str(),
                setup.memory_locked ? "locked" : "not locked");
    std::fflush(stdout);
    RealtimeBody<N> body(one_cycle, t, *controller, *stats);
    hrt::MonotonicClock mono;
    hrt::PeriodicTask task(mono, t1_ns);
    run_status = task.run(body, 0, &body);
    loop_counters = task.counters();
    if (body.next == Next::kFailed) return kExitRunFailed;
  }
  controller->stop();
  if (!o.telemetry_dir.empty()) {
    telemetry.finish(controller->executive().counters(), controller->executive().mode(), fault_summary);
    if (!write_fault_summary(o.telemetry_dir, fault_summary)) return kExitRunFailed;
  }
  candump.close();
  std::printf("freefloat-fw: %ld cycles on %s (%s), start-up %llu ms, %llu SDO transfers, %llu cycles incomplete%s%s\n",
              one_cycle.k, o.interface_name.c_str(), o.realtime ? "real time" : "lockstep",
              static_cast<unsigned long long>(startup_ms),
              static_cast<unsigned long long>(controller->master().counters().sdo_transfers),
              static_cast<unsigned long long>(one_cycle.late_cycles), o.candump.empty() ? "" : ", candump ",
              o.candump.c_str());
  if (stats) {
    rt::TimingSummary ts = rt::make_summary(*stats, loop_counters, run_status, setup, t1_ns);
    ts.label = "freefloat-fw " + o.label + " on " + o.interface_name + ", real time";
    ts.notes = "one cycle: SYNC, the wait for the cycle's TPDOs until the 600 us compute slot, the controller's compute "
               "(warm-up cycles included); compute = wake-up to end of the cycle; own_compute = the thread's CPU time in "
               "the cycle (CLOCK_THREAD_CPUTIME_ID: neither the wait for frames nor a preemption)";
    ts.extra_counters = {{"frames", static_cast<std::uint64_t>(one_cycle.k)}, {"incomplete_cycles", one_cycle.late_cycles}};
    rt::print_summary(stdout, ts);
    if (!o.timing_dir.empty()) {
      mkdir(o.timing_dir.c_str(), 0777);
      std::string err;
      if (!rt::write_summary_json(o.timing_dir + "/summary.json", ts, err)) {
        std::fprintf(stderr, "freefloat-fw: error: %s\n", err.c_str());
        return kExitRunFailed;
      }
      std::printf("  wrote %s/summary.json\n", o.timing_dir.c_str());
    }
  }
  return kExitOk;
}

#define FF_INSTANTIATE(N)                                                                           \
  template int run_firmware_can<N>(const model::ModelParams<N>&, const app::ControllerConfig<N>&, \
                                   const FirmwareRunOptions&);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::tools
