#pragma once
// The controller application: the one place that owns the firmware's 1 ms cycle.
//
// It owns the model, the CANopen master (when it runs on a bus), the cyclic executive (and in it
// the fault monitor and the safety mode machine) and the cycle clock, and it *is* the cycle:
//
//   start-up      startup_tick(t) once per millisecond until operational() or failed():
//                 the master's NMT / SDO / CiA 402 start-up (no bus: operational at once);
//   begin cycle   begin_cycle(t): the clock is set to t and SYNC goes out (on a bus);
//   frames in     receive(): decodes what has arrived; true once every frame due in this cycle is
//                 in (no bus: always). A transport waits for it (lockstep) or stops waiting at its
//                 compute slot (real time);
//   compute       compute(): the warm-up rule until the run starts, then one Executive step:
//                 fault detection, the outer law on every n-th frame, the inner loop, and the
//                 commands written (RPDOs on a bus);
//   slips in      cycle_ended(slipped) after each cycle, from the transport's runtime: the run of
//                 consecutive slips goes to the fault monitor with the next step.
//   commands      submit(command) between cycles, from any link (a scenario's timeline, the bus,
//                 the ground): checked at once against the current configuration and mode, and
//                 taken or refused with a reason; a taken goto waits in the queue until the path
//                 before it ends, and starts in compute(). Every outcome goes to command_log().
//
// Every transport (the in-process virtual bus, SocketCAN in lockstep or real time, slcan, the
// in-process lockstep port, the bare-metal image) is a loop that only moves frames or samples and
// calls these in this order. No heap: the caller places the object (static storage on a target, one
// allocation before the loop on a host).
#include <cstddef>
#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/firmware/app/commands.hpp"
#include "ff/firmware/app/ground_protocol.hpp"
#include "ff/firmware/canopen/master.hpp"
#include "ff/firmware/executive/executive.hpp"
#include "ff/firmware/fault/fault.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/firmware/model/model_params.hpp"
#include "ff/hal/can_port.hpp"
#include "ff/hal/clock.hpp"

namespace ff::app {

// The clock of a transport that sets the time itself (lockstep, replay, a target whose cycle
// comes from a timer): now_ns() is the time of the cycle being run.
class CycleClock final : public hal::Clock {
 public:
  [[nodiscard]] std::uint64_t now_ns() const override { return now_; }
  void set(std::uint64_t t) { now_ = t; }

 private:
  std::uint64_t now_ = 0;
};

template <int N>
struct ControllerConfig {
  executive::ExecutiveConfig executive;
  fault::FaultConfig<N> faults;
  canopen::MasterConfig master;  // on a bus; its mode follows executive.mode
  CommandLimits commands;
  BusNodeConfig node;  // the controller's own CANopen node (node_id 0: none; ignored without a bus)
  // Warm-up cycles after which a run that has not started is a failure (the measurements never
  // became complete): ten SYNC counter periods.
  std::uint32_t warmup_cycle_limit = 10u * hal::canopen::kSyncCounterOverflow;
};

// What compute() did this cycle.
enum class CycleOutcome : std::uint8_t {
  kNotOperational,  // start-up has not finished (or failed): nothing computed
  kWarmingUp,       // at rest, waiting for every measurement and the SYNC counter to come round
  kWarmupFailed,    // the measurements were not complete within warmup_cycle_limit cycles
  kStepped,         // one executive step ran: see executive().last_record()
};
[[nodiscard]] const char* to_string(CycleOutcome o);

template <int N>
class Controller {
 public:
  // On a CAN bus: the controller's own CANopen master on `bus` serves the joints, the navigation
  // sample, drive control and link health; the clock is the cycle clock.
  Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config, hal::CanPort& bus,
             executive::PhaseObserver* observer = nullptr);
  // On several CAN buses: buses[b] is bus b of config.master.buses.
  Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config,
             std::span<hal::CanPort* const> buses, executive::PhaseObserver* observer = nullptr);
  // Without a bus: the ports are given (the in-process lockstep port). The clock is the cycle
  // clock unless `ports.clock` is set.
  Controller(const model::ModelParams<N>& params, const ControllerConfig<N>& config, const executive::Ports& ports);

  // Placed once and never moved: the executive holds references into it.
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;
  Controller(Controller&&) = delete;
  Controller& operator=(Controller&&) = delete;
  ~Controller() = default;

  // Checks the configuration; call once before the first tick.
  [[nodiscard]] executive::ExecutiveStatus init();

  // ---- start-up ----
  void startup_tick(std::uint64_t now_ns);
  [[nodiscard]] bool operational() const;
  [[nodiscard]] bool failed() const;
  // One line naming what failed (the node, the object, the abort code), for a failed start-up.
  void describe_failure(char* out, std::size_t size) const;

  // ---- one cycle ----
  void begin_cycle(std::uint64_t now_ns);
  bool receive();
  [[nodiscard]] bool cycle_complete() const;
  CycleOutcome compute();
  void cycle_ended(bool slipped) { slip_run_ = slipped ? slip_run_ + 1 : 0; }

  // ---- commands ----
  // Checks `c` and takes it (a goto is queued; the others act from the next step) or refuses it;
  // either way the outcome is logged. At most `commands.per_cycle` submissions per cycle.
  CommandResult submit(const Command& c);
  // A timeline of commands (a scenario's `commands:`), owned by the caller and kept until the run
  // ends: compute() submits each at the first cycle at or after its frame, once the run has had
  // its first outer step (before it, a goto has no configuration to be checked against).
  void set_timeline(std::span<const TimedCommand> timeline) {
    timeline_ = timeline;
    next_timed_ = 0;
  }
  [[nodiscard]] const CommandLog& command_log() const { return command_log_; }
  [[nodiscard]] const CommandCounters& command_counters() const { return command_counters_; }
  [[nodiscard]] std::size_t queued_commands() const { return queue_.size(); }
  // The sequence number of the goto being followed (0: the scenario's path), or -1 if none.
  [[nodiscard]] std::int64_t active_command() const { return active_ ? static_cast<std::int64_t>(active_goto_.sequence) : -1; }
  // The last frame's telemetry (bus_load is NaN: a transport with a bus sets it).
  void telemetry(ground::Telemetry& out) const;
  // The arm's reach from its first joint (the workspace bound of a goto), m.
  [[nodiscard]] double reach() const { return reach_; }
  // The controller's own CANopen node (bus_node.hpp); enabled() only with config.node.node_id set.
  [[nodiscard]] const BusNode& node() const { return node_; }

  // ---- end of a run ----
  // NMT stop to every node (PDOs stop, heartbeats go on). False if a frame could not be sent.
  bool stop();

  // ---- what it has done ----
  [[nodiscard]] bool running() const { return running_; }
  [[nodiscard]] std::uint32_t warmup_cycles() const { return warmup_cycles_; }
  [[nodiscard]] const executive::Executive<N>& executive() const { return executive_; }
  // On a bus only.
  [[nodiscard]] const canopen::CanopenMaster<N>& master() const { return *master_; }

 private:
  executive::Ports bus_ports(executive::PhaseObserver* observer);
  Refusal check(const Command& c) const;
  Refusal check_goto(const GotoArgs& g) const;
  Refusal apply(const Command& c);
  void carry_out(const Command& c);
  void feed_timeline();
  void dispatch_commands();
  void track_commands();
  void log_command(CommandEventKind kind, const Command& c, Refusal reason = Refusal::kAccepted);
  void drop_queue();
  // The commands the node has buffered, submitted, and their outcomes handed back.
  void serve_node();
  void publish_node();
  // The pose the next goto to be queued would start from: the last queued goto's target, else the
  // current path's end, else where Σ_E is.
  void planned_start(Eigen::Vector3d& p, Eigen::Matrix3d& r) const;

  // Declared in construction order (config_, model_, master_ come before executive_, which holds
  // references into them), then by alignment.
  ControllerConfig<N> config_;
  model::Model<N> model_;
  CycleClock clock_;
  std::optional<canopen::CanopenMaster<N>> master_;
  executive::Executive<N> executive_;
  BusNode node_;
  hal::CanPort* node_port_ = nullptr;  // the bus of config.node.bus, if the controller has a bus
  std::uint64_t now_ns_ = 0;
  std::uint64_t startup_ticks_ = 0;
  double reach_ = 0.0;
  std::span<const TimedCommand> timeline_{};
  std::size_t next_timed_ = 0;
  Eigen::Vector3d plan_position_ = Eigen::Vector3d::Zero();  // the last queued goto's target
  Eigen::Matrix3d plan_rotation_ = Eigen::Matrix3d::Identity();
  CommandQueue queue_;
  CommandLog command_log_;
  CommandCounters command_counters_;
  Command active_goto_{};  // the goto being followed, if active_
  std::array<std::uint32_t, static_cast<std::size_t>(CommandSource::kCount)> last_sequence_{};
  std::uint32_t warmup_cycles_ = 0;
  int slip_run_ = 0;
  int submitted_this_cycle_ = 0;
  std::array<bool, static_cast<std::size_t>(CommandSource::kCount)> seen_sequence_{};
  bool running_ = false;
  bool active_ = false;
};

}  // namespace ff::app
