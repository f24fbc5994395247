#pragma once
// The CANopen master: NMT master, SDO client, CiA 402 power state machine, SYNC producer, PDOs,
// heartbeat and EMCY consumers, for N joint drives and the navigation node. Independent of the
// transport (it talks to a hal::CanPort) and allocation-free. To the executive it is just another
// hal::JointIo and hal::Navigation.
//
// Start-up, one call of poll() per millisecond until phase() is kOperational or kFailed:
//   1. NMT reset communication to all nodes; wait for every node's boot-up message;
//   2. per node, a table of expedited SDO transfers: check 0x1000, set 0x6060 (CSV 9 / CST 10),
//      0x6076, 0x1017, and remap TPDO1/2, RPDO1/2 to freefloat's profile (hal/canopen/profile.hpp);
//   3. NMT start all;
//   4. per joint, walk 0x6040/0x6041 one CiA 402 transition at a time (co::next_controlword):
//      (fault reset | disable voltage) → shutdown → switch on → enable operation.
// Every cycle afterwards:
//   begin_cycle(): SYNC with counter 1..10 (counter 1 is the outer-law frame);
//   poll(): decode TPDOs (velocity + statusword every cycle, position + torque every 10th), the
//           navigation frames, heartbeats and EMCYs;
//   write(): RPDO1 with each joint's target, applied by the drives at the next SYNC.
// Positions arrive every 10 ms; between them read() propagates each one by the trapezoidal integral
// of the velocities received since (velocities arrive every cycle).
#include <array>
#include <cstdint>
#include <span>

#include "ff/firmware/canopen/frame_listener.hpp"
#include "ff/hal/can_port.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/hal/drive_control.hpp"
#include "ff/hal/joint_io.hpp"
#include "ff/hal/link_health.hpp"
#include "ff/hal/navigation.hpp"

namespace ff::canopen {

enum class MasterPhase : std::uint8_t { kBoot, kConfigure, kStart, kEnable, kOperational, kFailed };

enum class MasterError : std::uint8_t {
  kNone = 0,
  kBootTimeout,      // a node never sent its boot-up message
  kSdoTimeout,       // a node did not answer an SDO request
  kSdoAbort,         // a node refused an SDO transfer
  kWrongDevice,      // 0x1000 is not what the node-id should be
  kEnableTimeout,    // a drive did not reach Operation Enabled
  kSendFailed,       // the port refused a frame during start-up
  kBadLayout,        // the bus assignment does not fit the ports given (a node on a missing bus)
};

// Enough to say what went wrong, which node and which object.
struct MasterFault {
  MasterError error = MasterError::kNone;
  std::uint8_t node = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::uint32_t code = 0;  // SDO abort code, or the value read for kWrongDevice
};
// Writes a one-line description ("node 2 (joint 2) aborted SDO write 0x6060:00 with 0x06090030 ...").
void describe(const MasterFault& f, char* out, std::size_t size);

// The most joints a master serves: its per-cycle bookkeeping is one 32-bit mask of 2N + 1 frames.
inline constexpr int kMaxJoints = 15;

// Node i + kFirstJointNode for joint i: the layout of a single bus.
constexpr std::array<std::uint8_t, kMaxJoints> default_joint_nodes() {
  std::array<std::uint8_t, kMaxJoints> ids{};
  for (int j = 0; j < kMaxJoints; ++j) ids[static_cast<std::size_t>(j)] = static_cast<std::uint8_t>(hal::canopen::kFirstJointNode + j);
  return ids;
}

// Which bus (an index into the master's ports) carries which node, and which buses carry their
// PDOs on CAN FD frames. The default is one classic bus with joint i at node i + 1 and the
// navigation node at kNavNode.
struct BusAssignment {
  std::uint8_t bus_count = 1;                         // 1..kMaxBuses ports
  std::array<std::uint8_t, kMaxJoints> joint_node = default_joint_nodes();
  std::array<std::uint8_t, kMaxJoints> joint_bus{};   // 0..bus_count-1
  std::uint8_t nav_node = hal::canopen::kNavNode;     // its frames: TPDO1..4 of nav_node, TPDO1 of nav_node + 1
  std::uint8_t nav_bus = 0;
  std::uint8_t fd_buses = 0;                          // bit b: bus b's PDOs are CAN FD frames with BRS
};

struct MasterConfig {
  hal::CommandMode mode = hal::CommandMode::kVelocity;  // CSV or CST
  std::uint32_t rated_torque_mnm = hal::canopen::kDefaultRatedTorqueMnm;  // 0x6076 of every drive
  bool navigation_node = true;
  std::uint32_t boot_timeout_ms = 1000;
  std::uint32_t sdo_timeout_ms = 50;
  std::uint32_t enable_timeout_ms = 200;
  std::uint32_t heartbeat_consumer_ms = 3 * hal::canopen::kHeartbeatPeriodMs;  // loss after 3 periods
  std::uint16_t heartbeat_period_ms = hal::canopen::kHeartbeatPeriodMs;          // every node's 0x1017
  double cycle_period_s = 0.001;
  BusAssignment buses;
};

struct MasterCounters {
  std::uint64_t cycles = 0;
  std::uint64_t sdo_transfers = 0;
  std::uint64_t tpdo_received = 0;
  std::uint64_t tpdo_missing = 0;      // a joint's TPDO1 did not arrive in its cycle
  std::uint64_t nav_samples = 0;
  std::uint64_t emcy_received = 0;
  std::uint64_t heartbeat_lost = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t command_saturated = 0;  // a target did not fit its integer object
};

template <int N>
class CanopenMaster final : public hal::JointIo,
                            public hal::Navigation,
                            public hal::DriveControl,
                            public hal::LinkMonitor {
 public:
  static constexpr int kNodes = N + 1;  // the joints, then the navigation node
  static_assert(N <= kMaxJoints, "cycle bookkeeping uses one 32-bit mask");

  // One bus: every node on `port`.
  CanopenMaster(hal::CanPort& port, const MasterConfig& config);
  // Several buses: ports[b] is bus b of config.buses. With more than kMaxBuses ports, or a node on
  // a bus that is not given, the master starts in kFailed with kBadLayout.
  CanopenMaster(std::span<hal::CanPort* const> ports, const MasterConfig& config);

  // Start-up state machine and receive processing; call once per cycle. Never blocks.
  void poll(std::uint64_t now_ns);
  // Where NMT commands, SDO requests and RPDOs read from the ports go (nullptr: dropped, as
  // before): the frames of a node on the bus that is not one of the master's.
  void set_listener(FrameListener* listener) { listener_ = listener; }
  // Sends this cycle's SYNC on every bus, in bus order, at the same tick (operational only).
  void begin_cycle(std::uint64_t now_ns);
  // Takes every drive out of Operation Enabled (RPDO2 controlword: shutdown, so the drives go to
  // Ready to Switch On with the torque off). SYNC and TPDOs go on; read() then reports the joints as
  // not operational. Returns false if a frame could not be sent.
  bool disable_drives();
  // NMT stop to every node (end of a run): PDOs stop, heartbeats go on.
  bool stop_nodes();
  // True when every frame due after this cycle's SYNC has arrived: each joint's TPDO1, the TPDO2
  // of the joint whose turn it is, and the navigation frame of this SYNC counter. A lockstep
  // runtime waits for this before it runs the executive.
  [[nodiscard]] bool cycle_complete() const;
  // True once every joint's position and velocity and a navigation sample have arrived: from the
  // next cycle on read() can report every joint healthy.
  [[nodiscard]] bool measurements_ready() const;

  [[nodiscard]] MasterPhase phase() const { return phase_; }
  [[nodiscard]] const MasterFault& fault() const { return fault_; }
  [[nodiscard]] const MasterCounters& counters() const { return counters_; }
  [[nodiscard]] std::uint8_t sync_counter() const { return sync_counter_; }
  [[nodiscard]] std::uint8_t joint_node(int joint) const { return nodes_[static_cast<std::size_t>(joint)].id; }
  [[nodiscard]] int bus_count() const { return bus_count_; }

  // hal::JointIo
  [[nodiscard]] std::size_t joint_count() const override { return static_cast<std::size_t>(N); }
  hal::Status read(std::span<hal::JointMeasurement> out) override;
  hal::Status write(hal::CommandMode mode, std::span<const double> command) override;
  // hal::Navigation: the last complete navigation sample (stamp = when it was taken).
  hal::Status read(hal::BaseNavState& out) override;
  // hal::DriveControl: controlwords over RPDO2 to every joint drive (operational only). Quick stop
  // 0x0002, disable operation 0x0007, fault reset 0x0080 (also clears the EMCY flags); enable walks
  // each drive from its statusword (TPDO1) one transition per cycle, at begin_cycle(), as the
  // start-up walk does (co::next_controlword), until all are in Operation enabled.
  hal::Status request(hal::DriveRequest r) override;
  // hal::LinkMonitor: each port's controller state and counters (and the worst state and the sums
  // over the buses), heartbeat losses, active EMCYs, and which node is on which bus.
  void link_health(hal::LinkHealth& out) const override;

 private:
  struct SdoStep {
    std::uint16_t index;
    std::uint8_t sub;
    std::uint8_t size;    // 1..4: download `value`; 0: upload, then compare (read & mask) with value
    std::uint32_t value;
    std::uint32_t mask;   // upload only; 0 accepts anything
  };
  static constexpr int kMaxSteps = 40;
  struct NodeState {
    std::uint8_t id = 0;
    std::uint8_t bus = 0;
    bool booted = false;
    std::array<SdoStep, kMaxSteps> steps{};
    int step_count = 0;
    int next_step = 0;
    std::uint64_t last_heartbeat_ns = 0;
    bool heartbeat_seen = false;
    hal::canopen::NmtState nmt = hal::canopen::NmtState::kBootUp;
    // After NMT start: false until a heartbeat reports Operational. A Pre-operational heartbeat
    // before that was sent before the node handled the start (its heartbeat timer is its own).
    bool start_confirmed = false;
    bool lost = false;         // heartbeat consumer time exceeded, not seen since
    bool emcy_active = false;  // an EMCY with an error code, not reset since
  };
  struct JointState {
    double velocity = 0.0, torque = 0.0;
    double position_sample = 0.0;     // last received position
    double position_integral = 0.0;   // ∫ velocity since that sample
    double previous_velocity = 0.0;
    bool have_position = false;
    bool have_velocity = false;
    std::uint16_t statusword = 0;
    std::uint16_t controlword = 0;     // the last one written (SDO or RPDO2); 0 at the drive's reset
    std::uint64_t velocity_cycle = 0;  // cycle of the last TPDO1
    std::uint64_t stamp_ns = 0;
    bool emcy_fault = false;
  };

  void build_configuration();
  void add_step(NodeState& n, std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value,
                std::uint32_t mask = 0);
  void add_pdo_steps(NodeState& n, std::uint16_t comm, std::uint16_t map, std::uint32_t cob_id, std::uint8_t type,
                     std::uint8_t sync_start, std::span<const std::uint32_t> entries);
  void handle(const hal::CanFrame& f, std::uint64_t now_ns, int bus);
  void handle_tpdo(int joint, int pdo, const hal::CanFrame& f);
  void handle_nav(int frame, const hal::CanFrame& f);
  void handle_sdo_reply(const hal::CanFrame& f, std::uint64_t now_ns, int bus);
  void run_startup(std::uint64_t now_ns);
  // run_startup's phases. boot_complete / configuration_complete: true once every node has booted /
  // been configured (the phase then moves on), else false (waiting, an SDO issued, or failed).
  bool boot_complete(std::uint64_t now_ns);
  bool configuration_complete(std::uint64_t now_ns);
  void start_nodes(std::uint64_t now_ns);  // NMT start, then the enable walk's first statusword read
  void poll_enable(std::uint64_t now_ns);  // the enable timeout, else the next statusword read
  bool send(const hal::CanFrame& f, int bus);
  bool send_all(const hal::CanFrame& f);  // on every bus with a node of the master's (NMT broadcasts)
  bool send_pdo(hal::CanFrame f, int bus);  // a cyclic frame (PDO, SYNC): CAN FD with BRS on an FD bus
  bool check_layout(std::size_t ports);
  void issue_sdo(const SdoStep& step, int node_index, std::uint64_t now_ns);
  void sdo_done(std::uint32_t value, std::uint64_t now_ns);
  void enable_next(std::uint64_t now_ns, std::uint32_t statusword);
  void fail(MasterError e, std::uint8_t node, std::uint16_t index = 0, std::uint8_t sub = 0, std::uint32_t code = 0);
  void check_heartbeats(std::uint64_t now_ns);
  bool send_controlword(int joint, std::uint16_t cw);
  void reenable_step();

  std::array<hal::CanPort*, hal::canopen::kMaxBuses> ports_{};
  FrameListener* listener_ = nullptr;
  std::array<std::uint64_t, hal::canopen::kMaxBuses> bus_send_failures_{};
  int bus_count_ = 1;
  MasterConfig config_;
  MasterPhase phase_ = MasterPhase::kBoot;
  MasterFault fault_{};
  MasterCounters counters_{};
  std::array<NodeState, kNodes> nodes_{};
  static constexpr std::uint8_t kNoJoint = 0xFF;
  std::array<std::uint8_t, hal::canopen::kMaxNodeId + 1> joint_of_node_{};  // node-id → joint, kNoJoint: none
  std::array<JointState, N> joints_{};
  int node_count_ = 0;
  std::uint64_t phase_start_ns_ = 0;
  bool started_ = false;

  // SDO client: one transfer outstanding at a time.
  int sdo_node_ = 0;            // index into nodes_ being configured / enabled
  bool sdo_pending_ = false;
  std::uint64_t sdo_sent_ns_ = 0;
  SdoStep sdo_current_{};

  // CiA 402 walk at start-up: the joint being enabled.
  int enable_joint_ = 0;

  // Cyclic.
  std::uint8_t sync_counter_ = 0;
  std::uint64_t cycle_ = 0;
  std::uint64_t cycle_start_ns_ = 0;
  std::uint32_t due_ = 0;       // frames due this cycle: bit j TPDO1 of joint j, bit N+j TPDO2, bit 2N nav
  std::uint32_t received_ = 0;  // of those, received

  bool reenable_ = false;
  std::uint16_t last_emcy_code_ = 0;

  // Navigation frames being assembled, and the last complete sample.
  std::array<std::int32_t, 6> nav_pose_raw_{};
  std::array<std::int16_t, 6> nav_rate_raw_{};
  std::uint8_t nav_frames_seen_ = 0;  // bit i: frame i of the current sample
  std::uint8_t nav_flags_ = 0;
  std::uint8_t nav_counter_ = 0;
  std::uint64_t nav_sample_ns_ = 0;
  hal::BaseNavState nav_{};
};

}  // namespace ff::canopen
