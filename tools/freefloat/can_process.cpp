#include "can_process.hpp"

#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <vector>

#include "canopen/master.hpp"
#include "description/converters.hpp"
#include "drives/bus_plant.hpp"
#include "executive/executive.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/cycle_stats.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/joint_counts.hpp"
#include "model/free_floating_model.hpp"
#include "fault_telemetry.hpp"
#include "run_log.hpp"
#include "setup.hpp"

namespace ff::tools {

namespace co = hal::canopen;
namespace rt = hal::rt;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

class ManualClock final : public hal::Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override { return now_; }
  void set(std::uint64_t t) { now_ = t; }

 private:
  std::uint64_t now_ = 0;
};

hal::CanFilter exact(std::uint32_t id) { return hal::CanFilter::standard(id); }

// ---------------------------------------------------------------- firmware process

template <int N>
int firmware_process(const description::Scenario& scenario, const CanProcessOptions& o) {
  model::ModelParams<N> params;
  std::string error;
  if (!description::to_model_params<N>(scenario.robot, params, error)) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", error.c_str());
    return 2;
  }
  // What the master listens to: the joints' and the nav node's TPDOs, SDO replies, heartbeats, EMCY.
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < N; ++j) {
    const auto n = static_cast<std::uint8_t>(co::kFirstJointNode + j);
    for (const std::uint32_t id : {co::tpdo_id(1, n), co::tpdo_id(2, n), co::sdo_tx_id(n), co::heartbeat_id(n), co::emcy_id(n)})
      filters.push_back(exact(id));
  }
  for (int i = 0; i < co::kNavFrames; ++i) filters.push_back(exact(co::nav_frame_id(i)));
  for (const std::uint32_t id : {co::sdo_tx_id(co::kNavNode), co::heartbeat_id(co::kNavNode), co::emcy_id(co::kNavNode)})
    filters.push_back(exact(id));
  hal::socketcan::SocketCanPort socket;
  if (!socket.open(o.interface_name, filters)) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", socket.error().c_str());
    return 1;
  }
  ManualClock clock;
  hal::log::CandumpWriter candump;
  if (!o.candump.empty() && !candump.open(o.candump, o.interface_name)) {
    std::fprintf(stderr, "freefloat-fw: error: %s: %s\n", o.candump.c_str(), candump.error().c_str());
    return 2;
  }
  hal::log::LoggingCanPort logged(socket, candump, &clock);
  hal::CanPort& port = candump.is_open() ? static_cast<hal::CanPort&>(logged) : socket;

  canopen::MasterConfig mc;
  mc.mode = o.mode == description::Mode::kVelocity ? hal::CommandMode::kVelocity : hal::CommandMode::kTorque;
  mc.cycle_period_s = scenario.rates.inner_period;
  const auto model = std::make_unique<model::Model<N>>(params);
  auto master = std::make_unique<canopen::CanopenMaster<N>>(port, mc);
  executive::ExecutiveConfig exec_config = executive_config(scenario, o.mode);
  exec_config.drive_control = master.get();
  exec_config.link = master.get();
  auto exec = std::make_unique<executive::Executive<N>>(*model, exec_config, *master, *master, clock,
                                                        fault_config<N>(scenario, o.mode, o.drive));
  if (exec->init() != executive::ExecutiveStatus::kOk) {
    std::fprintf(stderr, "freefloat-fw: error: %s: the executive refused the configuration\n", scenario.source_file.c_str());
    return 2;
  }

  // Start-up: one master step per millisecond of the master's clock.
  std::uint64_t t = 0;
  const std::uint64_t wall_limit = monotonic_ns() + static_cast<std::uint64_t>(o.timeout_s) * 1'000'000'000ull;
  while (master->phase() != canopen::MasterPhase::kOperational && master->phase() != canopen::MasterPhase::kFailed) {
    clock.set(t);
    master->poll(t);
    if (monotonic_ns() > wall_limit) break;
    socket.wait_readable(1);
    t += kMs;
  }
  if (master->phase() != canopen::MasterPhase::kOperational) {
    char text[200] = "start-up timed out";
    if (master->phase() == canopen::MasterPhase::kFailed) canopen::describe(master->fault(), text, sizeof text);
    std::fprintf(stderr, "freefloat-fw: error: CAN start-up on %s failed: %s\n", o.interface_name.c_str(), text);
    return 1;
  }
  const std::uint64_t startup_ms = t / kMs;
  t += kMs;

  const double t1 = scenario.rates.inner_period;
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  const double duration = o.duration_s > 0.0 ? o.duration_s : scenario.duration;
  const auto frames = static_cast<long>(std::lround(duration / t1));
  const std::uint64_t t_start = t;
  std::uint64_t late_cycles = 0;
  // Warm-up cycles at rest until every measurement has arrived and the next SYNC counter is 1
  // (as on the virtual bus), then frames 0..frames of the run. One cycle: SYNC (begin_cycle), wait
  // for the frames due (lockstep: all of them; real time: until the compute slot), step.
  bool running = false;
  long k = 0;
  const bool faults_injected = !scenario.faults.empty();
  double first_fault_s = -1.0;
  for (const sim::FaultSpec& f : scenario.faults)
    if (first_fault_s < 0.0 || f.at_s < first_fault_s) first_fault_s = f.at_s;
  FaultTelemetry telemetry(t1, first_fault_s);
  RunSummary fault_summary;
  if (std::string e; !o.telemetry_dir.empty() && (mkdir(o.telemetry_dir.c_str(), 0777), !telemetry.open(o.telemetry_dir, e))) {
    std::fprintf(stderr, "freefloat-fw: error: %s\n", e.c_str());
    return 2;
  }
  enum class Next { kGoOn, kDone, kFailed };
  auto one_cycle = [&](long cycle) -> Next {
    t = t_start + static_cast<std::uint64_t>(cycle) * t1_ns;
    clock.set(t);
    master->begin_cycle(t);
    // With injected faults a frame may never come: lockstep then waits a bounded 100 ms (wall
    // time; the simulator answers a SYNC within a few ms, ~2.5 ms inside user-mode Linux; 30 ms
    // was seen to be too short on a loaded machine) and the master sees the frame missing.
    const std::uint64_t lockstep_wait = faults_injected ? 100'000'000ull
                                                        : static_cast<std::uint64_t>(o.timeout_s) * 1'000'000'000ull;
    const std::uint64_t wait_until = monotonic_ns() + (o.realtime ? 600'000ull : lockstep_wait);
    master->poll(t);
    while (!master->cycle_complete()) {
      const std::uint64_t now = monotonic_ns();
      if (now >= wait_until) break;
      socket.wait_readable(static_cast<int>(std::max<std::uint64_t>(1, (wait_until - now) / 1'000'000ull)));
      master->poll(t);
    }
    if (!master->cycle_complete()) {
      ++late_cycles;
      if (!o.realtime && !faults_injected) {
        std::fprintf(stderr, "freefloat-fw: error: cycle %ld: the frames due after SYNC did not arrive within %d s\n",
                     cycle, o.timeout_s);
        return Next::kFailed;
      }
    }
    if (!running) {
      running = master->measurements_ready() && master->sync_counter() == co::kSyncCounterOverflow;
      if (!running && cycle > 10 * co::kSyncCounterOverflow) {
        std::fprintf(stderr, "freefloat-fw: error: warm-up: the measurements were not complete after %ld cycles\n", cycle);
        return Next::kFailed;
      }
      return Next::kGoOn;
    }
    if (k == frames) return Next::kDone;
    exec->step();
    telemetry.record<N>(exec->last_record(), exec->fault_log(), fault_summary);
    ++k;
    return Next::kGoOn;
  };

  rt::RealtimeSetup setup;
  rt::LoopCounters loop_counters;
  rt::RunStatus run_status = rt::RunStatus::kCompleted;
  std::unique_ptr<rt::CycleStats> stats;
  if (!o.realtime) {
    for (long cycle = 0;; ++cycle) {
      const Next n = one_cycle(cycle);
      if (n == Next::kFailed) return 1;
      if (n == Next::kDone) break;
    }
  } else {
    // On the hal::rt runtime: SCHED_FIFO, mlockall, prefaulted stack (each refused setting is a
    // named warning and the run goes on), SYNC at absolute CLOCK_MONOTONIC deadlines, slips skipped
    // and counted.
    stats = std::make_unique<rt::CycleStats>(std::vector<std::string>{});
    rt::LinuxOs os;
    rt::RealtimeRuntime runtime(os);
    rt::RealtimeConfig rc;
    rc.period_ns = t1_ns;
    rc.priority = o.priority;
    rc.cpu = o.cpu;
    setup = runtime.setup(rc);
    std::printf("freefloat-fw: real time on %s: %s, memory %s\n", o.interface_name.c_str(), setup.policy_text().c_str(),
                setup.memory_locked ? "locked" : "not locked");
    std::fflush(stdout);
    // Own computation: the CPU time the thread used in the cycle (CLOCK_THREAD_CPUTIME_ID), so
    // that neither the wait for the drives' frames nor a preemption counts as its own.
    struct Body final : rt::CycleBody {
      Body(decltype(one_cycle)& f, executive::Executive<N>& e, std::uint64_t period) : f_(f), exec_(e), period_(period) {}
      static std::uint64_t cpu_ns() {
        timespec ts{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
        return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
      }
      bool cycle(const rt::CycleTiming& ct) override {
        cpu0_ = cpu_ns();
        // The run of consecutive slips goes to the fault monitor (fault slip_run at its limit): the
        // previous cycle slipped if this deadline is more than a period after its own.
        slips_ = ct.index > 0 && ct.deadline_ns - previous_deadline_ > period_ ? slips_ + 1 : 0;
        previous_deadline_ = ct.deadline_ns;
        exec_.report_slips(slips_);
        next = f_(static_cast<long>(ct.index));
        return next == Next::kGoOn;
      }
      std::uint64_t own_compute_ns() const override { return cpu_ns() - cpu0_; }
      decltype(one_cycle)& f_;
      executive::Executive<N>& exec_;
      std::uint64_t period_;
      std::uint64_t previous_deadline_ = 0;
      int slips_ = 0;
      std::uint64_t cpu0_ = 0;
      Next next = Next::kGoOn;
    } body(one_cycle, *exec, t1_ns);
    rt::MonotonicClock mono;
    rt::PeriodicTask task(mono, t1_ns);
    run_status = task.run(body, 0, stats.get());
    loop_counters = task.counters();
    if (body.next == Next::kFailed) return 1;
  }
  master->stop_nodes();
  if (!o.telemetry_dir.empty()) {
    telemetry.finish(exec->counters(), exec->mode(), fault_summary);
    const std::string path = o.telemetry_dir + "/fault_summary.json";
    if (std::FILE* f = std::fopen(path.c_str(), "w"); f != nullptr) {
      std::fprintf(f, "%s\n", fault_json(fault_summary, "").c_str());
      std::fclose(f);
    } else {
      std::fprintf(stderr, "freefloat-fw: error: %s: cannot be written\n", path.c_str());
      return 1;
    }
  }
  candump.close();
  std::printf("freefloat-fw: %ld cycles on %s (%s), start-up %llu ms, %llu SDO transfers, %llu cycles incomplete%s%s\n",
              k, o.interface_name.c_str(), o.realtime ? "real time" : "lockstep",
              static_cast<unsigned long long>(startup_ms),
              static_cast<unsigned long long>(master->counters().sdo_transfers),
              static_cast<unsigned long long>(late_cycles), o.candump.empty() ? "" : ", candump ",
              o.candump.c_str());
  if (stats) {
    rt::TimingSummary ts = rt::make_summary(*stats, loop_counters, run_status, setup, t1_ns);
    ts.label = "freefloat-fw " + scenario.name + " on " + o.interface_name + ", real time";
    ts.notes = "one cycle: SYNC, the wait for the cycle's TPDOs until the 600 us compute slot, Executive::step (warm-up "
               "cycles included); compute = wake-up to end of the cycle; own_compute = the thread's CPU time in the "
               "cycle (CLOCK_THREAD_CPUTIME_ID: neither the wait for frames nor a preemption)";
    ts.extra_counters = {{"frames", static_cast<std::uint64_t>(k)}, {"incomplete_cycles", late_cycles}};
    rt::print_summary(stdout, ts);
    if (!o.fw_out_dir.empty()) {
      mkdir(o.fw_out_dir.c_str(), 0777);
      std::string err;
      if (!rt::write_summary_json(o.fw_out_dir + "/summary.json", ts, err)) {
        std::fprintf(stderr, "freefloat-fw: error: %s\n", err.c_str());
        return 1;
      }
      std::printf("  wrote %s/summary.json\n", o.fw_out_dir.c_str());
    }
  }
  return 0;
}

// ---------------------------------------------------------------- simulator process

// One emulator's endpoint: frames come from the shared socket through route(); frames go out on it.
class LocalPort final : public hal::CanPort {
 public:
  LocalPort(hal::CanPort& bus, std::vector<hal::CanFilter> filters) : bus_(bus), filters_(std::move(filters)) {}
  hal::Status send(const hal::CanFrame& f) override {
    const hal::Status s = bus_.send(f);
    if (s == hal::Status::kOk) ++counters_.tx_frames;
    return s;
  }
  bool receive(hal::CanFrame& out) override {
    if (rx_.empty()) return false;
    out = rx_.front();
    rx_.pop_front();
    return true;
  }
  [[nodiscard]] hal::BusState state() const override { return bus_.state(); }
  [[nodiscard]] const hal::CanCounters& counters() const override { return counters_; }
  void route(const hal::CanFrame& f) {
    for (const hal::CanFilter& filter : filters_) {
      if (filter.matches(f.id)) {
        rx_.push_back(f);
        ++counters_.rx_frames;
        return;
      }
    }
  }

 private:
  hal::CanPort& bus_;
  std::vector<hal::CanFilter> filters_;
  std::deque<hal::CanFrame> rx_;
  hal::CanCounters counters_{};
};

std::vector<hal::CanFilter> node_filters(std::uint8_t node) {
  std::vector<hal::CanFilter> f{exact(co::kNmtId), exact(co::kSyncId), exact(co::sdo_rx_id(node))};
  for (int pdo = 1; pdo <= 4; ++pdo) f.push_back(exact(co::rpdo_id(pdo, node)));
  return f;
}

int simulator_process(const description::Scenario& scenario, const CanProcessOptions& o) {
  const int n = static_cast<int>(scenario.robot.joints.size());
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < n; ++j)
    for (const hal::CanFilter& f : node_filters(static_cast<std::uint8_t>(co::kFirstJointNode + j))) filters.push_back(f);
  for (const hal::CanFilter& f : node_filters(co::kNavNode)) filters.push_back(f);
  hal::socketcan::SocketCanPort socket;
  if (!socket.open(o.interface_name, filters)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", socket.error().c_str());
    return 1;
  }
  std::vector<std::unique_ptr<LocalPort>> locals;
  std::vector<hal::CanPort*> joint_ports;
  for (int j = 0; j < n; ++j) {
    locals.push_back(std::make_unique<LocalPort>(socket, node_filters(static_cast<std::uint8_t>(co::kFirstJointNode + j))));
    joint_ports.push_back(locals.back().get());
  }
  locals.push_back(std::make_unique<LocalPort>(socket, node_filters(co::kNavNode)));

  sim::BusPlantConfig pc;
  pc.cycle_s = scenario.rates.inner_period;
  pc.velocity_drive = o.drive == description::VelocityDrive::kPi ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal;
  pc.drives = drive_configs(scenario);
  pc.faults = scenario.faults;  // the controller faults are the virtual bus's only: skipped here
  std::unique_ptr<sim::Plant> initial = make_plant(scenario, o.mode, o.drive);
  sim::BusPlant plant(std::move(*initial), joint_ports, *locals.back(), pc);
  RunOptions ro;
  ro.out_dir = o.out_dir;
  RunLog log(scenario, ro, o.mode, o.drive, o.interface_name);
  std::string error;
  if (!log.open(plant.plant(), error)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", error.c_str());
    return 2;
  }
  const std::uint64_t wall0 = monotonic_ns();
  auto wall_ms = [&] { return (monotonic_ns() - wall0) / kMs * kMs; };
  plant.boot(0);
  if (o.ready_fd >= 0) {
    const char ready[] = "ready\n";
    if (write(o.ready_fd, ready, sizeof ready - 1) < 0) return 1;
    close(o.ready_fd);
  }

  // The log starts at the last SYNC before the first RPDO1 (frame 0 of the run: the warm-up
  // cycles before it leave the robot at rest), as the virtual-bus run does.
  long syncs = 0, k = -1;
  std::uint64_t sync_base = 0;
  bool stopped = false;
  while (!stopped) {
    if (!socket.wait_readable(o.timeout_s * 1000)) {
      std::fprintf(stderr, "freefloat-sim: error: no frame from the firmware on %s for %d s (after %ld SYNCs)\n",
                   o.interface_name.c_str(), o.timeout_s, syncs);
      return 1;
    }
    // Hand the frames to the nodes in bus order, up to and including a SYNC: that is the point at
    // which the plant advances, for every node alike.
    bool sync = false;
    hal::CanFrame f;
    while (!sync && socket.receive(f)) {
      for (const auto& local : locals) local->route(f);
      const co::CobId c = co::classify(f.can_id());
      if (k < 0 && c.service == co::Service::kRpdo && c.pdo == 1) {
        k = 0;
        plant.start_faults(sync_base + static_cast<std::uint64_t>(syncs > 0 ? syncs - 1 : 0) * kMs);  // frame 0's SYNC
        log.record(0, plant.plant(), plant.last_command());
      }
      sync = f.can_id() == co::kSyncId;
      co::NmtCommand cs{};
      std::uint8_t node = 0;
      if (co::decode_nmt(f, cs, node) && cs == co::NmtCommand::kStop && node == 0 && syncs > 0) stopped = true;
    }
    if (sync && syncs == 0) sync_base = wall_ms() + kMs;
    const std::uint64_t now = syncs == 0 && !sync ? wall_ms() : sync_base + static_cast<std::uint64_t>(syncs) * kMs;
    while (plant.poll(now)) {
    }
    if (sync) {
      ++syncs;
      if (k >= 0) log.record(++k, plant.plant(), plant.last_command());
    }
  }
  RunResult result;
  RunSummary& s = log.result().summary;
  s.frames = static_cast<unsigned long long>(k < 0 ? 0 : k);
  if (!log.finish(plant.plant(), static_cast<double>(monotonic_ns() - wall0) * 1e-9, result)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", result.error.c_str());
    return 1;
  }
  std::printf("freefloat-sim: %ld SYNCs on %s; max |e_P| %.3f mm, at end %.4f mm; wrote %s/log.csv\n", syncs,
              o.interface_name.c_str(), 1e3 * result.summary.max_position_error, 1e3 * result.summary.position_error_at_end,
              o.out_dir.c_str());
  return 0;
}

}  // namespace

int run_firmware_process(const description::Scenario& scenario, const CanProcessOptions& options) {
  const std::size_t n = scenario.robot.joints.size();
#define FF_DISPATCH(N) \
  if (n == N) return firmware_process<N>(scenario, options);
  FF_FOR_EACH_JOINT_COUNT(FF_DISPATCH)
#undef FF_DISPATCH
  std::fprintf(stderr, "freefloat-fw: error: %s: %zu joints is not a joint count this build supports\n",
               scenario.robot.source_file.c_str(), n);
  return 2;
}

int run_simulator_process(const description::Scenario& scenario, const CanProcessOptions& options) {
  return simulator_process(scenario, options);
}

int launch_can_run(const std::string& exe_dir, const std::string& scenario_path, const CanProcessOptions& o) {
  const char* mode = o.mode == description::Mode::kVelocity ? "velocity" : "torque";
  const char* drive = o.drive == description::VelocityDrive::kPi ? "pi" : "ideal";
  int ready[2];
  if (pipe(ready) != 0) return 1;
  const std::string sim_exe = exe_dir + "/freefloat-sim", fw_exe = exe_dir + "/freefloat-fw";
  const std::string timeout = std::to_string(o.timeout_s);
  const pid_t sim = fork();
  if (sim == 0) {
    close(ready[0]);
    const std::string fd = std::to_string(ready[1]);
    execl(sim_exe.c_str(), "freefloat-sim", scenario_path.c_str(), "--mode", mode, "--drive", drive, "--bus",
          o.interface_name.c_str(), "--out", o.out_dir.c_str(), "--timeout", timeout.c_str(), "--ready-fd", fd.c_str(),
          static_cast<char*>(nullptr));
    std::fprintf(stderr, "freefloat: error: cannot start %s\n", sim_exe.c_str());
    _exit(127);
  }
  close(ready[1]);
  char buf[16] = {};
  pollfd p{ready[0], POLLIN, 0};
  const bool up = poll(&p, 1, o.timeout_s * 1000) == 1 && read(ready[0], buf, sizeof buf) > 0;
  close(ready[0]);
  if (!up) {
    kill(sim, SIGTERM);
    int status = 0;
    waitpid(sim, &status, 0);
    std::fprintf(stderr, "freefloat: error: freefloat-sim did not come up on %s\n", o.interface_name.c_str());
    return 1;
  }
  const pid_t fw = fork();
  if (fw == 0) {
    std::vector<const char*> args{"freefloat-fw", scenario_path.c_str(), "--mode", mode, "--bus", o.interface_name.c_str(),
                                  "--timeout", timeout.c_str(), "--telemetry", o.out_dir.c_str()};
    if (!o.candump.empty()) {
      args.push_back("--candump");
      args.push_back(o.candump.c_str());
    }
    if (o.realtime) args.push_back("--realtime");
    args.push_back(nullptr);
    execv(fw_exe.c_str(), const_cast<char* const*>(args.data()));
    std::fprintf(stderr, "freefloat: error: cannot start %s\n", fw_exe.c_str());
    _exit(127);
  }
  int fw_status = 0, sim_status = 0;
  waitpid(fw, &fw_status, 0);
  if (!(WIFEXITED(fw_status) && WEXITSTATUS(fw_status) == 0)) kill(sim, SIGTERM);
  waitpid(sim, &sim_status, 0);
  const int fw_code = WIFEXITED(fw_status) ? WEXITSTATUS(fw_status) : 1;
  const int sim_code = WIFEXITED(sim_status) ? WEXITSTATUS(sim_status) : 1;
  return fw_code != 0 ? fw_code : sim_code;
}

}  // namespace ff::tools
