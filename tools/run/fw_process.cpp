#include "ff/tools/run/fw_process.hpp"

#include <poll.h>
#include <sys/stat.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "ff/firmware/joint_counts.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/tools/realtime/cycle_stats.hpp"
#include "ff/tools/run/fault_telemetry.hpp"
#include "ff/tools/run/run_outcome.hpp"
#include "ff/tools/run/summary_json.hpp"

namespace ff::tools {

namespace co = hal::canopen;
namespace hrt = hal::rt;  // the runtime (a port); rt:: is ff::tools::rt, its statistics and report

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr std::uint64_t kRealtimeSlotNs = 600'000;        // real time: the compute slot starts 600 µs after SYNC
constexpr std::uint64_t kFaultedLockstepWaitNs = 100'000'000;  // lockstep with faults: a frame may never come

using hrt::monotonic_ns;

// The sockets of every bus, and the wait until one of them has a frame.
class BusSockets {
 public:
  std::vector<std::unique_ptr<hal::socketcan::SocketCanPort>> ports;
  // Waits up to timeout_ms for a frame on any bus; true if one is readable.
  bool wait_readable(int timeout_ms) {
    std::vector<pollfd> fds;
    for (const auto& p : ports) fds.push_back(pollfd{p->fd(), POLLIN, 0});
    return ::poll(fds.data(), fds.size(), timeout_ms) > 0;
  }
};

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
  SocketCanCycle(app::Controller<N>& c, BusSockets& socket, const FirmwareRunOptions& o,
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
      telemetry_.record<N>(c_, summary_);
      ++k;
    }
    return Next::kGoOn;
  }

  long k = 0;
  std::uint64_t late_cycles = 0;

 private:
  app::Controller<N>& c_;
  BusSockets& socket_;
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

// The firmware side of a SocketCAN run, in its phases: open (the socket, the candump log, the
// controller application), start-up, the cycles (lockstep, or on the real-time runtime) and the
// report. Each phase returns kExitOk to go on, else the exit code, with the error on stderr.
template <int N>
class FirmwareCanRun {
 public:
  explicit FirmwareCanRun(const FirmwareRunOptions& o) : o_(o), stamp_clock_(t_) {}

  int open(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config);
  int start_up();
  int run_cycles(double t1);
  int finish();

 private:
  int run_realtime();
  int report_timing();

  int open_buses(const app::ControllerConfig<N>& config);

  const FirmwareRunOptions& o_;
  BusSockets socket_;
  std::uint64_t t_ = 0;  // the controller's clock
  const ControllerTime<N> stamp_clock_;
  std::vector<std::unique_ptr<hal::log::CandumpWriter>> candumps_;  // per bus, when --candump
  std::vector<std::unique_ptr<hal::log::LoggingCanPort>> logged_;
  std::vector<hal::CanPort*> ports_;  // what the controller talks to, per bus
  std::unique_ptr<app::Controller<N>> controller_;
  std::uint64_t startup_ms_ = 0;
  std::uint64_t t1_ns_ = 0;
  std::optional<FaultTelemetry> telemetry_;
  RunSummary fault_summary_;
  std::optional<SocketCanCycle<N>> one_cycle_;
  hrt::RealtimeSetup setup_;
  hrt::LoopCounters loop_counters_;
  hrt::RunStatus run_status_ = hrt::RunStatus::kCompleted;
  std::unique_ptr<rt::CycleStats> stats_;
};

// One socket per bus of the configuration (its filters from the bus assignment, CAN FD where the
// bus is FD), and per bus a candump log when asked for.
template <int N>
int FirmwareCanRun<N>::open_buses(const app::ControllerConfig<N>& config) {
  const canopen::BusAssignment& a = config.master.buses;
  const std::vector<std::string> names = split_interfaces(o_.interface_name);
  if (names.size() != a.bus_count) {
    std::fprintf(stderr, "freefloat-fw: error: --bus %s: %zu interface(s) for a layout of %u bus(es)\n",
                 o_.interface_name.c_str(), names.size(), static_cast<unsigned>(a.bus_count));
    return kExitBadInput;
  }
  for (std::size_t b = 0; b < names.size(); ++b) {
    auto port = std::make_unique<hal::socketcan::SocketCanPort>();
    const bool fd = (a.fd_buses & (1u << b)) != 0;
    if (!port->open(names[b], master_filters(a, N, config.master.navigation_node, config.node, static_cast<int>(b)), fd)) {
      std::fprintf(stderr, "freefloat-fw: error: %s\n", port->error().c_str());
      return kExitRunFailed;
    }
    ports_.push_back(port.get());
    socket_.ports.push_back(std::move(port));
    if (o_.candump.empty()) continue;
    const std::string path = bus_candump_path(o_.candump, b, names[b]);
    candumps_.push_back(std::make_unique<hal::log::CandumpWriter>());
    if (!candumps_.back()->open(path, names[b])) {
      std::fprintf(stderr, "freefloat-fw: error: %s: %s\n", path.c_str(), candumps_.back()->error().c_str());
      return kExitBadInput;
    }
    logged_.push_back(std::make_unique<hal::log::LoggingCanPort>(*socket_.ports.back(), *candumps_.back(), &stamp_clock_));
    ports_.back() = logged_.back().get();
  }
  return kExitOk;
}

template <int N>
int FirmwareCanRun<N>::open(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config) {
  if (const int code = open_buses(config); code != kExitOk) return code;
  controller_ = std::make_unique<app::Controller<N>>(params, config, std::span<hal::CanPort* const>(ports_.data(), ports_.size()));
  if (controller_->init() != executive::ExecutiveStatus::kOk) {
    std::fprintf(stderr, "freefloat-fw: error: the executive refused the configuration\n");
    return kExitBadInput;
  }
  controller_->set_timeline(o_.timeline);
  return kExitOk;
}

// One tick per millisecond of the controller's clock, bounded in wall time by the timeout.
template <int N>
int FirmwareCanRun<N>::start_up() {
  const std::uint64_t wall_limit = monotonic_ns() + static_cast<std::uint64_t>(o_.timeout_s) * 1'000'000'000ull;
  while (!controller_->operational() && !controller_->failed()) {
    controller_->startup_tick(t_);
    if (monotonic_ns() > wall_limit) break;
    socket_.wait_readable(1);
    t_ += kMs;
  }
  if (!controller_->operational()) {
    char text[200];
    controller_->describe_failure(text, sizeof text);
    std::fprintf(stderr, "freefloat-fw: error: CAN start-up on %s failed: %s\n", o_.interface_name.c_str(), text);
    return kExitRunFailed;
  }
  startup_ms_ = t_ / kMs;
  t_ += kMs;
  return kExitOk;
}

template <int N>
int FirmwareCanRun<N>::run_cycles(double t1) {
  t1_ns_ = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  const auto frames = static_cast<long>(std::lround(o_.duration_s / t1));
  telemetry_.emplace(t1, o_.first_fault_s);
  if (std::string e; !o_.telemetry_dir.empty() && (mkdir(o_.telemetry_dir.c_str(), 0777), !telemetry_->open(o_.telemetry_dir, e))) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", e.c_str());
    return kExitBadInput;
  }
  one_cycle_.emplace(*controller_, socket_, o_, t_, t1_ns_, frames, *telemetry_, fault_summary_);
  if (o_.realtime) return run_realtime();
  for (long cycle = 0;; ++cycle) {
    const Next n = (*one_cycle_)(cycle, t_);
    if (n == Next::kFailed) return kExitRunFailed;
    if (n == Next::kDone) return kExitOk;
  }
}

// SCHED_FIFO, mlockall, prefaulted stack (each refused setting is a named warning and the run goes
// on), SYNC at absolute CLOCK_MONOTONIC deadlines, slips skipped and counted.
template <int N>
int FirmwareCanRun<N>::run_realtime() {
  stats_ = std::make_unique<rt::CycleStats>(std::vector<std::string>{});
  hrt::LinuxOs os;
  hrt::RealtimeRuntime runtime(os);
  hrt::RealtimeConfig rc;
  rc.period_ns = t1_ns_;
  rc.priority = o_.priority;
  rc.cpu = o_.cpu;
  setup_ = runtime.setup(rc);
  std::printf("freefloat-fw: real time on %s: %s, memory %s\n", o_.interface_name.c_str(), setup_.policy_text().c_str(),
              setup_.memory_locked ? "locked" : "not locked");
  std::fflush(stdout);
  RealtimeBody<N> body(*one_cycle_, t_, *controller_, *stats_);
  hrt::MonotonicClock mono;
  hrt::PeriodicTask task(mono, t1_ns_);
  run_status_ = task.run(body, 0, &body);
  loop_counters_ = task.counters();
  return body.next == Next::kFailed ? kExitRunFailed : kExitOk;
}

// The controller stopped, the fault summary and the candump log written, the run's line printed,
// and in real time the timing report.
template <int N>
int FirmwareCanRun<N>::finish() {
  controller_->stop();
  fault_summary_.joints = N;
  fault_summary_.bus = o_.interface_name;
  fault_summary_.faults_injected = o_.faults_injected;
  telemetry_->finish(controller_->executive().counters(), controller_->executive().mode(), fault_summary_);
  if (!o_.telemetry_dir.empty() && !write_fault_summary(o_.telemetry_dir, fault_summary_)) return kExitRunFailed;
  for (auto& c : candumps_) c->close();
  std::printf("freefloat-fw: %ld cycles on %s (%s), start-up %llu ms, %llu SDO transfers, %llu cycles incomplete%s%s\n",
              one_cycle_->k, o_.interface_name.c_str(), o_.realtime ? "real time" : "lockstep",
              static_cast<unsigned long long>(startup_ms_),
              static_cast<unsigned long long>(controller_->master().counters().sdo_transfers),
              static_cast<unsigned long long>(one_cycle_->late_cycles), o_.candump.empty() ? "" : ", candump ",
              o_.candump.c_str());
  std::printf("freefloat-fw: %s\n", describe_outcome(fault_summary_).c_str());
  if (const int code = stats_ ? report_timing() : kExitOk; code != kExitOk) return code;
  const int outcome = outcome_exit_code(fault_summary_);
  if (outcome != kExitOk)
    std::fprintf(stderr, "freefloat-fw: error: the run ended %s without an injected fault\n",
                 fault_summary_.final_mode.c_str());
  return outcome;
}

template <int N>
int FirmwareCanRun<N>::report_timing() {
  rt::TimingSummary ts = rt::make_summary(*stats_, loop_counters_, run_status_, setup_, t1_ns_);
  ts.label = "freefloat-fw " + o_.label + " on " + o_.interface_name + ", real time";
  ts.notes = "one cycle: SYNC, the wait for the cycle's TPDOs until the 600 us compute slot, the controller's compute "
             "(warm-up cycles included); compute = wake-up to end of the cycle; own_compute = the thread's CPU time in "
             "the cycle (CLOCK_THREAD_CPUTIME_ID: neither the wait for frames nor a preemption)";
  ts.extra_counters = {{"frames", static_cast<std::uint64_t>(one_cycle_->k)}, {"incomplete_cycles", one_cycle_->late_cycles}};
  rt::print_summary(stdout, ts);
  if (o_.timing_dir.empty()) return kExitOk;
  mkdir(o_.timing_dir.c_str(), 0777);
  std::string err;
  if (!rt::write_summary_json(o_.timing_dir + "/summary.json", ts, err)) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", err.c_str());
    return kExitRunFailed;
  }
  std::printf("  wrote %s/summary.json\n", o_.timing_dir.c_str());
  return kExitOk;
}

}  // namespace

std::vector<hal::CanFilter> master_filters(const canopen::BusAssignment& a, int joints, bool navigation,
                                           const app::BusNodeConfig& node, int bus) {
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < joints; ++j) {
    if (a.joint_bus[static_cast<std::size_t>(j)] != bus) continue;
    const std::uint8_t n = a.joint_node[static_cast<std::size_t>(j)];
    for (const std::uint32_t id : {co::tpdo_id(1, n), co::tpdo_id(2, n), co::sdo_tx_id(n), co::heartbeat_id(n), co::emcy_id(n)})
      filters.push_back(hal::CanFilter::standard(id));
  }
  if (navigation && a.nav_bus == bus) {
    for (int i = 0; i < co::kNavFrames; ++i) filters.push_back(hal::CanFilter::standard(co::nav_frame_id(i, a.nav_node)));
    for (const std::uint32_t id : {co::sdo_tx_id(a.nav_node), co::heartbeat_id(a.nav_node), co::emcy_id(a.nav_node)})
      filters.push_back(hal::CanFilter::standard(id));
  }
  // The controller's own node answers the on-board computer: NMT, its SDO requests, RPDO1 and RPDO2.
  if (node.node_id != 0 && node.bus == bus)
    for (const std::uint32_t id : {co::kNmtId, co::sdo_rx_id(node.node_id), co::rpdo_id(1, node.node_id), co::rpdo_id(2, node.node_id)})
      filters.push_back(hal::CanFilter::standard(id));
  return filters;
}

std::vector<std::string> split_interfaces(const std::string& list) {
  std::vector<std::string> out;
  for (std::size_t at = 0; at <= list.size() && !list.empty();) {
    const std::size_t comma = list.find(',', at);
    out.push_back(list.substr(at, comma == std::string::npos ? std::string::npos : comma - at));
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return out;
}

std::string bus_candump_path(const std::string& path, std::size_t bus, const std::string& interface_name) {
  if (bus == 0) return path;
  const std::size_t dot = path.rfind(".log");
  const std::string stem = dot == std::string::npos ? path : path.substr(0, dot);
  return stem + "-" + interface_name + ".log";
}

template <int N>
int run_firmware_can(const model::ModelParams<N>& params, const app::ControllerConfig<N>& config,
                     const FirmwareRunOptions& o) {
  FirmwareCanRun<N> run(o);
  int code = run.open(params, config);
  if (code == kExitOk) code = run.start_up();
  if (code == kExitOk) code = run.run_cycles(config.executive.inner_period);
  if (code == kExitOk) code = run.finish();
  return code;
}

#define FF_INSTANTIATE(N)                                                                           \
  template int run_firmware_can<N>(const model::ModelParams<N>&, const app::ControllerConfig<N>&, \
                                   const FirmwareRunOptions&);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::tools
