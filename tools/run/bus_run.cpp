#include "ff/tools/run/bus_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "ff/firmware/app/controller.hpp"
#include "ff/firmware/canopen/master.hpp"
#include "ff/tools/description/converters.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/hal/sim/virtual_can_bus.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/tools/run/fault_telemetry.hpp"
#include "ff/tools/run/progress.hpp"
#include "ff/tools/run/run_log.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace {

constexpr std::uint64_t kMs = 1'000'000;
constexpr int kStartupLimitMs = 5000;
// The frames due after a SYNC must have arrived by 70 % of the cycle (the nominal schedule's last
// TPDO ends at 545-610 µs); the compute slot starts then at the latest.
constexpr std::uint64_t kReceiveWindowPercent = 70;  // start-up that takes longer has hung: stop with the master's fault

// Watches every frame on the bus: writes the candump log, and measures each cycle's timeline
// relative to its SYNC (the last frame a node sends, the last RPDO).
class BusObserver final : public hal::sim::BusMonitor {
 public:
  explicit BusObserver(hal::log::CandumpWriter* candump) : candump_(candump) {}
  void on_frame(const hal::CanFrame& f, const hal::sim::BusTraceEntry& e) override {
    if (candump_) candump_->write(f, e.end_ns);
    if (!cycles_) return;
    const std::uint32_t id = f.can_id();
    if (id == hal::canopen::kSyncId) {
      sync_start_ = e.start_ns;
      return;
    }
    const double offset_us = static_cast<double>(e.end_ns - sync_start_) * 1e-3;
    const hal::canopen::CobId c = hal::canopen::classify(id);
    if (c.service == hal::canopen::Service::kRpdo) max_rpdo_us = std::max(max_rpdo_us, offset_us);
    else if (c.service == hal::canopen::Service::kTpdo) max_tpdo_us = std::max(max_tpdo_us, offset_us);
  }
  void start_cycles() { cycles_ = true; }
  double max_tpdo_us = 0.0, max_rpdo_us = 0.0;

 private:
  hal::log::CandumpWriter* candump_;
  bool cycles_ = false;
  std::uint64_t sync_start_ = 0;
};

// Runs the bus until it is idle or until `deadline`, whichever is first: what is still on the wire
// or pending then stays there, as on a real bus at that instant (an overloaded bus carries frames
// over into the next cycle). Returns true if it went idle; the bus time is then the end of the last
// frame, exactly as deliver_all() leaves it, else the deadline. While the bus keeps up (every
// nominal run) this is deliver_all().
bool run_bus(hal::sim::VirtualCanBus& bus, std::uint64_t deadline) {
  while (!bus.idle()) {
    const std::uint64_t next = bus.next_event_ns();
    if (next > deadline) {
      bus.advance_to(deadline);
      return false;
    }
    // A frame that could start at `next` only starts when the bus is run past that instant.
    bus.advance_to(next > bus.now_ns() ? next : next + 1);
  }
  return true;
}

// The faults of the firmware's own CAN controller (the others are the emulators'), at `since_ns`
// after frame 0: the controller's fault-confinement state, and TX timeouts.
void apply_controller_faults(const std::vector<sim::FaultSpec>& faults, std::uint64_t since_ns,
                             hal::sim::VirtualCanBus::Endpoint& port) {
  hal::BusState state = hal::BusState::kErrorActive;
  bool tx_timeout = false;
  for (const sim::FaultSpec& f : faults) {
    if (!sim::is_controller_fault(f.type)) continue;
    const std::uint64_t start = sim::fault_start_ns(f);
    const std::uint64_t end = sim::fault_end_ns(f);
    if (since_ns < start || (end != 0 && since_ns >= end)) continue;
    switch (f.type) {
      case sim::FaultType::kBusErrorWarning: state = std::max(state, hal::BusState::kErrorWarning); break;
      case sim::FaultType::kBusErrorPassive: state = std::max(state, hal::BusState::kErrorPassive); break;
      case sim::FaultType::kBusOff: state = hal::BusState::kBusOff; break;
      case sim::FaultType::kTxTimeout: tx_timeout = true; break;
      default: break;
    }
  }
  port.set_state(state);
  port.set_tx_timeout(tx_timeout);
}

}  // namespace

template <int N>
RunResult run_virtual_bus(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
                          description::VelocityDrive drive) {
  RunResult result;
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(scenario.robot, params, result.error)) return result;

  hal::sim::VirtualCanBusConfig bus_config;  // classic CAN, 1 Mbit/s, worst-case stuffing
  hal::sim::VirtualCanBus bus(bus_config);
  hal::sim::VirtualCanBus::Endpoint& fw_port = bus.add_endpoint("firmware");
  std::vector<hal::CanPort*> joint_ports;
  for (int i = 0; i < N; ++i) joint_ports.push_back(&bus.add_endpoint("joint" + std::to_string(i + 1)));
  hal::CanPort& nav_port = bus.add_endpoint("navigation");

  RunLog log(scenario, options, mode, drive, to_string(Bus::kVirtual));
  hal::log::CandumpWriter candump;  // opened after RunLog::open has made the directory

  // The firmware side, built once before the loop.
  const auto controller =
      std::make_unique<app::Controller<N>>(params, controller_config<N>(scenario, mode, drive), fw_port);
  if (const executive::ExecutiveStatus st = controller->init(); st != executive::ExecutiveStatus::kOk) {
    result.error = scenario.source_file + ": the executive refused the configuration: " + executive::to_string(st);
    return result;
  }

  // The simulator side.
  sim::BusPlantConfig plant_config;
  plant_config.cycle_s = scenario.rates.inner_period;
  plant_config.faults = scenario.faults;
  plant_config.drives = drive_configs(scenario);  // the emulators' part; the controller faults are applied below
  plant_config.velocity_drive =
      drive == description::VelocityDrive::kPi ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal;
  std::unique_ptr<sim::Plant> initial = make_plant(scenario, mode, drive);
  std::optional<sim::BusPlant> plant_holder;
  try {
    plant_holder.emplace(std::move(*initial), joint_ports, nav_port, plant_config);
  } catch (const std::invalid_argument& e) {
    result.error = scenario.source_file + ": " + e.what();
    return result;
  }
  sim::BusPlant& plant = *plant_holder;

  if (!log.open(plant.plant(), result.error)) return result;
  if (!options.out_dir.empty()) {
    const std::string path = options.out_dir + "/candump.log";
    if (!candump.open(path, "vbus0")) {
      result.error = path + ": " + candump.error();
      return result;
    }
    log.result().summary.candump = path;
  }
  BusObserver observer(candump.is_open() ? &candump : nullptr);
  bus.set_monitor(&observer);
  Progress progress(options.progress, log.result().summary, scenario.duration);
  double first_fault_s = -1.0;
  for (const sim::FaultSpec& f : scenario.faults)
    if (first_fault_s < 0.0 || f.at_s < first_fault_s) first_fault_s = f.at_s;
  FaultTelemetry telemetry(scenario.rates.inner_period, first_fault_s);
  if (!telemetry.open(options.out_dir, result.error)) return result;

  // Start-up: one tick per millisecond; the emulators answer within the same millisecond.
  std::uint64_t t = 0;
  plant.boot(t);
  int ms = 0;
  for (; ms < kStartupLimitMs; ++ms, t += kMs) {
    bus.advance_to(t);
    controller->startup_tick(t);
    bus.deliver_all();
    while (plant.poll(t)) {
    }
    bus.deliver_all();
    if (controller->operational() || controller->failed()) break;
  }
  if (!controller->operational()) {
    char text[200];
    controller->describe_failure(text, sizeof text);
    result.error = controller->failed() ? std::string("CAN start-up failed: ") + text
                                        : "CAN start-up did not finish within " + std::to_string(kStartupLimitMs) + " ms";
    return result;
  }
  RunSummary& s = log.result().summary;
  s.startup_ms = ms;
  t += kMs;

  // Warm-up: SYNC cycles with the robot at rest (the drives hold zero velocity or zero torque)
  // until every measurement has arrived once (positions come every 10th SYNC, the navigation sample
  // over five) and the next SYNC counter is 1: frame 0 of the run is an outer-law frame, as in the
  // direct run, and the schedule analysed by `freefloat busload` is the one that runs.
  // Then the cycles: SYNC k → the plant advances over the previous cycle with the targets sent
  // after SYNC k-1, the drives and the nav node answer → the master decodes → the executive
  // computes → RPDOs.
  const double t1 = scenario.rates.inner_period;
  const auto t1_ns = static_cast<std::uint64_t>(std::llround(t1 * 1e9));
  const auto frames = static_cast<long>(std::lround(scenario.duration / t1));
  const auto compute_ns = static_cast<std::uint64_t>(options.compute_budget_us * 1e3);
  const std::uint64_t t_start = t;
  std::uint64_t busy_start = bus.busy_ns();
  const executive::Executive<N>& exec = controller->executive();
  long k = 0;
  std::uint64_t t_frame0 = 0;
  for (long cycle = 0;; ++cycle) {
    t = t_start + static_cast<std::uint64_t>(cycle) * t1_ns;
    bus.advance_to(t);
    const bool running = controller->running();
    if (running) apply_controller_faults(scenario.faults, t - t_frame0, fw_port);
    controller->begin_cycle(t);
    run_bus(bus, t + t1_ns);
    const std::uint64_t syncs_before = plant.stats().syncs;
    while (plant.poll(t)) {
    }
    // No SYNC reached the nodes this cycle (bus-off, TX timeouts, a flood): the physics goes on.
    if (running && plant.stats().syncs == syncs_before) plant.advance_unsynchronised(t);
    if (running) {
      log.record(k, plant.plant(), plant.last_command());
      if (k == frames) break;
    }
    // The firmware's compute slot starts when the frames due have arrived, at the latest at
    // kReceiveWindow of the cycle; a frame later than that is late (the master sees it missing).
    run_bus(bus, t + t1_ns * kReceiveWindowPercent / 100);
    const std::uint64_t tpdos_in = bus.now_ns();
    controller->receive();
    if (running) bus.advance_to(std::max(tpdos_in, t) + compute_ns);  // the firmware's modelled compute time
    const app::CycleOutcome outcome = controller->compute();
    if (outcome == app::CycleOutcome::kStepped) {
      telemetry.record<N>(exec.last_record(), exec.fault_log(), log.result().summary);
      run_bus(bus, t + t1_ns);
      ++k;
      progress.update(static_cast<double>(k) * t1);
    } else if (controller->running()) {
      t_frame0 = t + t1_ns;  // the next cycle is frame 0 of the run
      plant.start_faults(t_frame0);
      observer.start_cycles();
      busy_start = bus.busy_ns();
      s.warmup_cycles = controller->warmup_cycles();
    } else if (outcome == app::CycleOutcome::kWarmupFailed) {
      char text[200];
      controller->describe_failure(text, sizeof text);
      result.error = std::string("CAN ") + text;
      return result;
    }
  }
  s.frames = exec.counters().frames;
  s.outer_steps = exec.counters().outer_steps;
  s.measurement_missing = exec.counters().measurement_missing;
  s.write_failures = exec.counters().write_failures;
  s.bus_load = static_cast<double>(bus.busy_ns() - busy_start) /
               static_cast<double>(t - t_start - s.warmup_cycles * t1_ns);
  s.max_last_tpdo_us = observer.max_tpdo_us;
  s.max_last_rpdo_us = observer.max_rpdo_us;
  s.compute_budget_us = options.compute_budget_us;
  s.can_frames = bus.frames();
  s.sdo_transfers = controller->master().counters().sdo_transfers;
  s.tpdo_missing = controller->master().counters().tpdo_missing;
  s.command_saturated = controller->master().counters().command_saturated;
  candump.close();
  telemetry.finish(exec.counters(), exec.mode(), s);
  log.finish(plant.plant(), progress.elapsed(), result);
  return result;
}

#define FF_INSTANTIATE(N)                                                                              \
  template RunResult run_virtual_bus<N>(const description::Scenario&, const RunOptions&, description::Mode, \
                                        description::VelocityDrive);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::tools
