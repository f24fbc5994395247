#pragma once
// The simulator's side of a CAN run: the plant, one Cia402Drive per joint and the navigation
// sensor, each node on its own hal::CanPort endpoint given by the caller (the in-process virtual
// bus, or SocketCAN sockets on vcan0).
//
// The SYNC is the clock. Per SYNC, poll() does:
//   1. every node drains its port up to and including the SYNC (NMT, SDO, RPDOs; at the SYNC the
//      drives latch the targets received since the previous SYNC);
//   2. except at the very first SYNC: the plant advances by one cycle (cycle_s, 1 ms) holding every
//      joint's demand (see "Drive kinds");
//   3. every drive measures its joint and sends its TPDOs due at this SYNC; the navigation node
//      samples / sends its frame of this SYNC;
//   4. heartbeats (tick) of every node.
// So the measurements sent after SYNC k are the state at t0 + (k-1)·cycle, and the targets the
// master sent after SYNC k act over [t0 + (k-1)·cycle, t0 + k·cycle], as in the direct lockstep run.
//
// Drive kinds: the Plant supports one DriveKind for all joints. If every joint's drive demands a
// velocity (Operation enabled or Quick stop active, in CSV), the plant runs `velocity_drive`
// (ideal or PI) with those velocities. Otherwise it runs kTorque with, per joint, the CST torque
// of an enabled CST drive and 0 N·m for every other joint: a disabled drive is torque off (the
// joint free-wheels), and so, while the drives disagree (some CSV and some not), is a CSV joint
// (counted in stats().mixed_cycles). Before the master has enabled all drives the robot therefore
// floats with zero joint torque. A braked drive (Fault, or a dead node: see "Drive protection" in
// cia402_drive.hpp) demands velocity 0 in CSV, so with the other joints in CSV the plant stays in
// the velocity kind; in CST it demands the damping torque, a torque like the others.
//
// Fault injection (config.faults, the scenario's `faults:`; the controller faults are the runner's
// and are skipped here). Nothing is active before start_faults(t0), t0 = the time of the run's
// frame 0; times in the specs are relative to it. A node that a frame fault or node death /
// nav dropout targets gets a FaultyPort around its port (faults/faulty_port.hpp); a node that no
// fault targets keeps its port as given, so a run without faults is the run it always was. At each
// SYNC, after the plant has advanced and before the nodes publish, BusPlant applies:
//   stuck_encoder    set_stuck_encoder(): this SYNC's sample is the last true position; at the end
//                    the encoder reads the joint again;
//   drive_fault      inject_fault(emcy_code): EMCY, Fault reaction → Fault, the joint brakes; with a
//                    duration the cause persists (a fault reset leaves the drive in Fault) until
//                    at + duration; duration 0: a transient fault that a fault reset clears;
//   leave_operation  the drive → Switch on disabled without fault bit or EMCY (torque off; the
//                    duration is not used: the master has to re-enable it);
//   node_death       (a joint) the FaultyPort swallows every frame and the drive's brake holds; at
//                    the end the node resumes (sends again, brake released) in whatever state the
//                    frames it kept receiving left it;
//   nav_nan          the navigation node is given an all-NaN solution (see navigation_sensor.hpp
//                    for what it sends: zero fields, flags invalid | saturated).
// fault_log() says what was injected when.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "ff/sim/drives/cia402_drive.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "ff/sim/faults/fault_spec.hpp"
#include "ff/sim/faults/faulty_port.hpp"
#include "ff/sim/sensors/navigation_sensor.hpp"

namespace ff::sim {

struct BusPlantConfig {
  double cycle_s = 1e-3;  // physics advance per SYNC; a whole multiple of the plant's physics_dt
  // The drive model CSV feeds: kVelocityIdeal or kVelocityPi. Empty: the plant's configured kind if
  // that is a velocity kind, else kVelocityIdeal.
  std::optional<DriveKind> velocity_drive;
  // Per joint; empty: node kFirstJointNode + i with the defaults of Cia402DriveConfig.
  std::vector<Cia402DriveConfig> drives;
  NavigationSensorConfig nav;
  // Nodes that never boot (stay silent), to test the master's start-up timeout.
  std::vector<int> silent_joints;
  bool silent_nav = false;
  // The scenario's faults; the controller faults (is_controller_fault) are skipped. Each is checked
  // (validate_fault, joint in range): a bad one throws std::invalid_argument.
  std::vector<FaultSpec> faults;
};

struct BusPlantStats {
  std::uint64_t syncs = 0;
  std::uint64_t advances = 0;
  std::uint64_t velocity_cycles = 0;  // advanced with the velocity drive
  std::uint64_t torque_cycles = 0;    // advanced with the torque drive (CST and/or torque off)
  std::uint64_t mixed_cycles = 0;     // some drives demanded a velocity and others did not
  std::uint64_t sync_mismatches = 0;
  std::uint64_t unsynchronised_cycles = 0;  // advance_unsynchronised() calls  // booted nodes disagreed on whether a SYNC arrived
};

class BusPlant {
 public:
  // joint_ports[i] is the endpoint of joint i's drive; joint_ports.size() must equal the plant's
  // joint count. The ports must outlive the BusPlant. Throws std::invalid_argument on bad sizes.
  BusPlant(Plant plant, std::span<hal::CanPort* const> joint_ports, hal::CanPort& nav_port,
           BusPlantConfig config = {});

  // Power-on of every node that is not silent: boot-up messages, pre-operational; the drives take
  // the initial measurement (readable by SDO before the first SYNC).
  void boot(std::uint64_t now_ns);
  // Handles at most one SYNC (steps 1-4 above) and returns true, or, if no SYNC was pending,
  // handles the other frames, sends due heartbeats and returns false. Call it until it returns
  // false: each true is one SYNC handled, so a backlog of SYNCs is worked off one cycle at a time.
  bool poll(std::uint64_t now_ns);
  // The run's frame 0 is at t0_ns (the caller's clock, as given to poll()): the faults' times count
  // from it. Before the first call no fault is active. Calling it again restarts nothing.
  void start_faults(std::uint64_t t0_ns);
  // A cycle in which no SYNC reached the nodes (the master's controller is bus-off, its frames time
  // out, a babbling node starves the SYNC): the world does not stop. The plant advances one cycle
  // with every drive's present demand (a drive that has faulted on SYNC loss brakes) and the drives
  // measure their joints (a synchronous TPDO is never due without a SYNC, so nothing is sent).
  // Nothing happens before the first SYNC.
  void advance_unsynchronised(std::uint64_t now_ns);
  // One record per fault of config.faults that BusPlant handles (controller faults left out), in
  // their order: started / ended, at which poll time, frames affected.
  [[nodiscard]] std::vector<FaultRecord> fault_log() const;
  // The FaultyPort around joint i's / the nav node's port, or nullptr if no fault targets it.
  [[nodiscard]] const FaultyPort* faulty_port(int joint) const { return joint_faulty_[static_cast<std::size_t>(joint)].get(); }
  [[nodiscard]] const FaultyPort* nav_faulty_port() const { return nav_faulty_.get(); }

  [[nodiscard]] Plant& plant() { return plant_; }
  [[nodiscard]] const Plant& plant() const { return plant_; }
  [[nodiscard]] int joint_count() const { return static_cast<int>(drives_.size()); }
  [[nodiscard]] Cia402Drive& drive(int i) { return *drives_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] const Cia402Drive& drive(int i) const { return *drives_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] NavigationSensor& nav() { return *nav_; }
  // The command and drive kind of the last advance (zeros/kTorque before the first).
  [[nodiscard]] const Eigen::VectorXd& last_command() const { return command_; }
  [[nodiscard]] DriveKind last_kind() const { return plant_.drive_kind(); }
  [[nodiscard]] const BusPlantStats& stats() const { return stats_; }
  // The base state the navigation node reports, from a plant state.
  static hal::BaseNavState nav_state(const PlantState& s, std::uint64_t stamp_ns);

 private:
  void advance();
  void publish(std::uint64_t now_ns);
  void publish_drives(std::uint64_t now_ns);  // every drive measures its joint (and sends what is due)
  void tick(std::uint64_t now_ns);
  void apply_faults(std::uint64_t now_ns);
  void end_cycles();
  [[nodiscard]] bool nav_nan_active() const;

  // Where fault_log()'s entry i lives: in a FaultyPort (port != nullptr, its record `index`) or in
  // plant_faults_[index].
  struct LogSlot {
    const FaultyPort* port = nullptr;
    std::size_t index = 0;
  };
  struct PlantFault {
    FaultRecord record;
    bool active = false;
    std::uint64_t frames_before = 0;  // the drive's TPDOs / nav frames when it started
  };
  [[nodiscard]] std::uint64_t plant_fault_frames(const PlantFault& pf) const;
  // Where a fault of config.faults goes: to node `node`'s FaultyPort (on_port; its fault `index`),
  // or to plant_faults_[index]. Node n is the navigation node.
  struct FaultSlot {
    bool on_port;
    std::size_t node;
    std::size_t index;
  };
  // Checks config.faults and sorts them for a plant of n joints: the plant's into plant_faults_,
  // the others into the result, one list per node (joints 0..n-1, then the navigation node); one
  // slot per fault, in their order.
  std::vector<std::vector<FaultSpec>> sort_faults(int n, std::vector<FaultSlot>& slots);
  // The drives on joint_ports, each behind a FaultyPort if faults act on its frames.
  void make_drives(std::span<hal::CanPort* const> joint_ports, const std::vector<std::vector<FaultSpec>>& port_faults);
  // The navigation node on nav_port, behind a FaultyPort if `faults` is not empty.
  void make_nav(hal::CanPort& nav_port, const std::vector<FaultSpec>& faults);

  Plant plant_;
  BusPlantConfig config_;
  DriveKind velocity_kind_ = DriveKind::kVelocityIdeal;
  std::vector<std::unique_ptr<Cia402Drive>> drives_;
  std::unique_ptr<NavigationSensor> nav_;
  std::vector<bool> silent_;
  std::vector<std::unique_ptr<FaultyPort>> joint_faulty_;  // per joint, null if no fault targets it
  std::unique_ptr<FaultyPort> nav_faulty_;
  std::vector<PlantFault> plant_faults_;
  std::vector<LogSlot> log_slots_;
  bool faults_started_ = false;
  std::uint64_t faults_t0_ns_ = 0;
  Eigen::VectorXd command_;
  bool first_sync_done_ = false;
  BusPlantStats stats_;
};

}  // namespace ff::sim
