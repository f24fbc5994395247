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
#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/joint_counts.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/hal/sim/virtual_can_bus.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/tools/description/converters.hpp"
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

// One bus of the layout: the virtual bus with its timing, the firmware's endpoint on it, its
// candump log and its observer.
struct BusSlot {
  explicit BusSlot(const hal::sim::VirtualCanBusConfig& config) : bus(config), fw_port(bus.add_endpoint("firmware")) {}
  hal::sim::VirtualCanBus bus;
  hal::sim::VirtualCanBus::Endpoint& fw_port;
  hal::log::CandumpWriter candump;
  std::optional<BusObserver> observer;
  std::uint64_t busy_start = 0;
};

// Classic CAN at the bus's bit rate, or FD with its data-phase rate; worst-case stuffing, as the
// schedule check assumes. The scenario's frame jitter, bus b with its own stream of the seed.
hal::sim::VirtualCanBusConfig virtual_bus_config(const description::BusSpec& spec, const description::Scenario& s,
                                                 std::size_t b) {
  hal::sim::VirtualCanBusConfig c;
  c.timing.nominal_bit_rate = spec.bit_rate;
  c.timing.data_bit_rate = spec.fd ? spec.data_bit_rate : 0;
  c.jitter_ns = static_cast<std::uint64_t>(std::llround(s.bus_jitter_s * 1e9));
  c.jitter_seed = hal::sim::derive_seed(s.bus_jitter_seed, b);
  return c;
}

// One run on the virtual buses, in its phases: build (the buses and their endpoints, the
// controller application, the plant with its emulators, the outputs), start-up, the cycles
// (warm-up, then the scenario's frames) and the summary. Each phase that fails leaves its error in
// the result.
template <int N>
class VirtualBusRun {
 public:
  VirtualBusRun(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
                description::VelocityDrive drive, RunResult& result)
      : scenario_(scenario), options_(options), mode_(mode), drive_(drive), result_(result),
        log_(scenario, options, mode, drive, to_string(Bus::kVirtual)),
        telemetry_(scenario.rates.inner_period, first_fault_start_s(scenario.faults)),
        t1_ns_(static_cast<std::uint64_t>(std::llround(scenario.rates.inner_period * 1e9))),
        frames_(std::lround(scenario.duration / scenario.rates.inner_period)),
        compute_ns_(static_cast<std::uint64_t>(options.compute_budget_us * 1e3)) {
    make_buses();
  }

  bool build(const model::ModelParams<N>& params);
  bool start_up();
  bool run_cycles();
  void finish();

 private:
  enum class Next { kContinue, kDone, kFailed };

  // Per bus: the firmware's endpoint, then the joints on it in joint order, then the navigation
  // node (one bus: firmware, joint1..jointN, navigation).
  void make_buses();
  bool build_plant();
  bool open_outputs();
  Next cycle(std::uint64_t t);
  Next after_compute(app::CycleOutcome outcome, std::uint64_t t);
  void advance_all(std::uint64_t t) {
    for (auto& b : buses_) b->bus.advance_to(t);
  }
  void deliver_all() {
    for (auto& b : buses_) b->bus.deliver_all();
  }
  // Runs every bus up to `deadline` (run_bus); returns the latest bus time reached.
  std::uint64_t run_all(std::uint64_t deadline) {
    std::uint64_t latest = 0;
    for (auto& b : buses_) {
      run_bus(b->bus, deadline);
      latest = std::max(latest, b->bus.now_ns());
    }
    return latest;
  }
  void apply_faults(std::uint64_t since_ns) {
    for (auto& b : buses_) apply_controller_faults(scenario_.faults, since_ns, b->fw_port);
  }
  bool fail(std::string error) {
    result_.error = std::move(error);
    return false;
  }
  sim::BusPlant& plant() { return *plant_; }
  RunSummary& summary() { return log_.result().summary; }

  const description::Scenario& scenario_;
  const RunOptions& options_;
  description::Mode mode_;
  description::VelocityDrive drive_;
  RunResult& result_;
  std::vector<std::unique_ptr<BusSlot>> buses_;
  std::vector<hal::CanPort*> fw_ports_;     // bus b's firmware endpoint
  std::vector<hal::CanPort*> joint_ports_;  // joint i's endpoint, on its bus
  hal::CanPort* nav_port_ = nullptr;
  RunLog log_;
  std::unique_ptr<app::Controller<N>> controller_;
  std::vector<app::TimedCommand> timeline_;  // the scenario's commands, for the controller
  std::optional<sim::BusPlant> plant_;
  std::optional<Progress> progress_;
  FaultTelemetry telemetry_;
  const std::uint64_t t1_ns_;
  const long frames_;
  const std::uint64_t compute_ns_;
  std::uint64_t t_ = 0;           // the current cycle's time
  std::uint64_t t_start_ = 0;     // the first cycle after start-up
  std::uint64_t t_frame0_ = 0;    // frame 0 of the run (the faults' time origin)
  long k_ = 0;                    // the run's frame
};

template <int N>
void VirtualBusRun<N>::make_buses() {
  const description::BusLayout& layout = scenario_.bus;
  joint_ports_.assign(N, nullptr);
  for (std::size_t b = 0; b < layout.buses.size(); ++b) {
    buses_.push_back(std::make_unique<BusSlot>(virtual_bus_config(layout.buses[b], scenario_, b)));
    BusSlot& slot = *buses_.back();
    fw_ports_.push_back(&slot.fw_port);
    for (int j = 0; j < N; ++j)
      if (layout.bus_of_joint(j) == static_cast<int>(b))
        joint_ports_[static_cast<std::size_t>(j)] = &slot.bus.add_endpoint("joint" + std::to_string(j + 1));
    // Without a navigation node its (silent) emulator still needs a port: bus 0's.
    const int nav_bus = std::max(0, layout.bus_of_navigation());
    if (nav_bus == static_cast<int>(b)) nav_port_ = &slot.bus.add_endpoint("navigation");
  }
}

// The firmware side, built once before the loop, then the simulator side and the outputs.
template <int N>
bool VirtualBusRun<N>::build(const model::ModelParams<N>& params) {
  const std::span<hal::CanPort* const> ports(fw_ports_.data(), fw_ports_.size());
  controller_ = std::make_unique<app::Controller<N>>(params, controller_config<N>(scenario_, mode_, drive_), ports);
  if (const executive::ExecutiveStatus st = controller_->init(); st != executive::ExecutiveStatus::kOk)
    return fail(scenario_.source_file + ": the executive refused the configuration: " + executive::to_string(st));
  timeline_ = command_timeline(scenario_);
  controller_->set_timeline(timeline_);
  return build_plant() && open_outputs();
}

template <int N>
bool VirtualBusRun<N>::build_plant() {
  sim::BusPlantConfig config;
  config.cycle_s = scenario_.rates.inner_period;
  config.faults = scenario_.faults;
  config.drives = drive_configs(scenario_);  // the emulators' part; the controller faults are applied per cycle
  config.nav = nav_config(scenario_);
  config.silent_nav = scenario_.bus.navigation_node() == nullptr;
  config.velocity_drive =
      drive_ == description::VelocityDrive::kPi ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal;
  std::unique_ptr<sim::Plant> initial = make_plant(scenario_, mode_, drive_);
  try {
    plant_.emplace(std::move(*initial), joint_ports_, *nav_port_, config);
  } catch (const std::invalid_argument& e) {
    return fail(scenario_.source_file + ": " + e.what());
  }
  return true;
}

// The run log, a candump log and an observer per bus (one bus: candump.log on vbus0; several:
// candump-<bus name>.log on vbus<b>), progress and the fault telemetry.
template <int N>
bool VirtualBusRun<N>::open_outputs() {
  if (!log_.open(plant().plant(), result_.error)) return false;
  const description::BusLayout& layout = scenario_.bus;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    BusSlot& slot = *buses_[b];
    const std::string name = layout.buses[b].name;
    summary().bus_names.push_back(name);
    if (!options_.out_dir.empty() && !options_.summary_only) {
      const std::string path = options_.out_dir + (buses_.size() == 1 ? "/candump.log" : "/candump-" + name + ".log");
      if (!slot.candump.open(path, "vbus" + std::to_string(b))) return fail(path + ": " + slot.candump.error());
      if (b == 0) summary().candump = path;
    }
    slot.observer.emplace(slot.candump.is_open() ? &slot.candump : nullptr);
    slot.bus.set_monitor(&*slot.observer);
  }
  for (int j = 0; j < N; ++j) summary().node_bus.push_back(layout.buses[static_cast<std::size_t>(std::max(0, layout.bus_of_joint(j)))].name);
  summary().node_bus.push_back(layout.bus_of_navigation() < 0 ? "" : layout.buses[static_cast<std::size_t>(layout.bus_of_navigation())].name);
  progress_.emplace(options_.progress, summary(), scenario_.duration);
  return telemetry_.open(options_.summary_only ? std::string() : options_.out_dir, result_.error);
}

// One tick per millisecond; the emulators answer within the same millisecond.
template <int N>
bool VirtualBusRun<N>::start_up() {
  plant().boot(t_);
  int ms = 0;
  for (; ms < kStartupLimitMs; ++ms, t_ += kMs) {
    advance_all(t_);
    controller_->startup_tick(t_);
    deliver_all();
    while (plant().poll(t_)) {
    }
    deliver_all();
    if (controller_->operational() || controller_->failed()) break;
  }
  if (!controller_->operational()) {
    char text[200];
    controller_->describe_failure(text, sizeof text);
    return fail(controller_->failed() ? std::string("CAN start-up failed: ") + text
                                      : "CAN start-up did not finish within " + std::to_string(kStartupLimitMs) + " ms");
  }
  summary().startup_ms = ms;
  t_ += kMs;
  return true;
}

// Warm-up: SYNC cycles with the robot at rest (the drives hold zero velocity or zero torque) until
// every measurement has arrived once (positions come every 10th SYNC, the navigation sample over
// five) and the next SYNC counter is 1: frame 0 of the run is an outer-law frame, as in the direct
// run, and the schedule analysed by `freefloat busload` is the one that runs. Then the cycles: SYNC
// k on every bus → the plant advances over the previous cycle with the targets sent after SYNC
// k-1, the drives and the nav node answer → the master decodes → the executive computes → RPDOs.
template <int N>
bool VirtualBusRun<N>::run_cycles() {
  t_start_ = t_;
  for (auto& b : buses_) b->busy_start = b->bus.busy_ns();
  for (long c = 0;; ++c) {
    t_ = t_start_ + static_cast<std::uint64_t>(c) * t1_ns_;
    const Next n = cycle(t_);
    if (n == Next::kFailed) return false;
    if (n == Next::kDone) return true;
  }
}

template <int N>
typename VirtualBusRun<N>::Next VirtualBusRun<N>::cycle(std::uint64_t t) {
  advance_all(t);
  const bool running = controller_->running();
  if (running) apply_faults(t - t_frame0_);
  controller_->begin_cycle(t);
  run_all(t + t1_ns_);
  const std::uint64_t syncs_before = plant().stats().syncs;
  while (plant().poll(t)) {
  }
  // No SYNC reached the nodes this cycle (bus-off, TX timeouts, a flood): the physics goes on.
  if (running && plant().stats().syncs == syncs_before) plant().advance_unsynchronised(t);
  if (running) {
    log_.record(k_, plant().plant(), plant().last_command());
    if (k_ == frames_) return Next::kDone;
  }
  // The firmware's compute slot starts when the frames due have arrived on every bus, at the
  // latest at kReceiveWindow of the cycle; a frame later than that is late (the master sees it
  // missing).
  const std::uint64_t tpdos_in = run_all(t + t1_ns_ * kReceiveWindowPercent / 100);
  controller_->receive();
  if (running) advance_all(std::max(tpdos_in, t) + compute_ns_);  // the firmware's modelled compute time
  return after_compute(controller_->compute(), t);
}

// A stepped frame is recorded; the end of warm-up makes the next cycle frame 0 of the run.
template <int N>
typename VirtualBusRun<N>::Next VirtualBusRun<N>::after_compute(app::CycleOutcome outcome, std::uint64_t t) {
  if (outcome == app::CycleOutcome::kStepped) {
    telemetry_.record<N>(*controller_, summary());
    if (!scenario_.commands.empty()) log_.follow_commands(controller_->command_log(), plant().plant());
    run_all(t + t1_ns_);
    ++k_;
    progress_->update(static_cast<double>(k_) * scenario_.rates.inner_period);
  } else if (controller_->running()) {
    t_frame0_ = t + t1_ns_;
    plant().start_faults(t_frame0_);
    for (auto& b : buses_) {
      b->observer->start_cycles();
      b->busy_start = b->bus.busy_ns();
    }
    summary().warmup_cycles = controller_->warmup_cycles();
  } else if (outcome == app::CycleOutcome::kWarmupFailed) {
    char text[200];
    controller_->describe_failure(text, sizeof text);
    fail(std::string("CAN ") + text);
    return Next::kFailed;
  }
  return Next::kContinue;
}

// The counters of the executive, the buses and the master into the summary; the outputs closed.
template <int N>
void VirtualBusRun<N>::finish() {
  const executive::Executive<N>& exec = controller_->executive();
  RunSummary& s = summary();
  record_executive_counters(exec.counters(), s);
  const double cycles_ns = static_cast<double>(t_ - t_start_ - s.warmup_cycles * t1_ns_);
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    BusSlot& slot = *buses_[b];
    const description::BusSpec& spec = scenario_.bus.buses[b];
    RunSummary::BusStats st;
    st.name = spec.name;
    st.fd = spec.fd;
    st.bit_rate = spec.bit_rate;
    st.data_bit_rate = spec.data_bit_rate;
    st.load = static_cast<double>(slot.bus.busy_ns() - slot.busy_start) / cycles_ns;
    st.max_last_tpdo_us = slot.observer->max_tpdo_us;
    st.max_last_rpdo_us = slot.observer->max_rpdo_us;
    st.frames = slot.bus.frames();
    if (slot.candump.is_open()) st.candump = options_.out_dir + (buses_.size() == 1 ? "/candump.log" : "/candump-" + spec.name + ".log");
    s.bus_load = std::max(s.bus_load, st.load);
    s.max_last_tpdo_us = std::max(s.max_last_tpdo_us, st.max_last_tpdo_us);
    s.max_last_rpdo_us = std::max(s.max_last_rpdo_us, st.max_last_rpdo_us);
    s.can_frames += st.frames;
    slot.candump.close();
    s.buses.push_back(std::move(st));
  }
  s.compute_budget_us = options_.compute_budget_us;
  s.sdo_transfers = controller_->master().counters().sdo_transfers;
  s.tpdo_missing = controller_->master().counters().tpdo_missing;
  s.command_saturated = controller_->master().counters().command_saturated;
  telemetry_.finish(exec.counters(), exec.mode(), s);
  log_.finish(plant().plant(), progress_->elapsed(), result_);
}

}  // namespace

template <int N>
RunResult run_virtual_bus(const description::Scenario& scenario, const RunOptions& options, description::Mode mode,
                          description::VelocityDrive drive) {
  RunResult result;
  model::ModelParams<N> params;
  if (!description::to_model_params<N>(scenario.robot, params, result.error)) return result;
  VirtualBusRun<N> run(scenario, options, mode, drive, result);
  if (run.build(params) && run.start_up() && run.run_cycles()) run.finish();
  return result;
}

#define FF_INSTANTIATE(N)                                                                              \
  template RunResult run_virtual_bus<N>(const description::Scenario&, const RunOptions&, description::Mode, \
                                        description::VelocityDrive);
FF_FOR_EACH_JOINT_COUNT(FF_INSTANTIATE)
#undef FF_INSTANTIATE

}  // namespace ff::tools
