// The simulator process of a two-process CAN run (freefloat-sim): the plant and the drive and
// navigation emulators behind one bus port. Host code.
#include "ff/tools/run/can_process.hpp"

#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstdio>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/linux/slcan_port.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/tools/run/fw_process.hpp"
#include "ff/tools/run/routed_port.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/tools/run/run_log.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace co = hal::canopen;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

using hal::rt::monotonic_ns;

constexpr std::string_view kSlcanPrefix = "slcan:";

// The simulator's link to the firmware: a SocketCAN interface (`--bus vcan0`: kernel filters for
// the identifiers the nodes serve) or a serial line speaking slcan (`--bus slcan:PATH[@BAUD]`, a
// tty, a pty or a Unix-domain socket such as qemu's UART of the bare-metal image). A serial line
// has no kernel filters: the same filters are applied to what it receives, so that both links hand
// the nodes the same frames.
class BusLink {
 public:
  // Opens `spec`. kExitOk on success; else prints why and returns the exit code (kExitBadInput:
  // the spec names nothing usable, kExitRunFailed: the link failed).
  int open(const std::string& spec, std::vector<hal::CanFilter> filters, bool fd = false) {
    filters_ = std::move(filters);
    if (std::string_view(spec).substr(0, kSlcanPrefix.size()) != kSlcanPrefix) {
      if (socket_.open(spec, filters_, fd)) return kExitOk;
      std::fprintf(stderr, "freefloat-sim: error: %s\n", socket_.error().c_str());
      return kExitRunFailed;
    }
    slcan_on_ = true;
    const std::string device = spec.substr(kSlcanPrefix.size());
    if (device.empty()) {
      std::fprintf(stderr, "freefloat-sim: error: --bus %s: no device path (slcan:PATH or slcan:PATH@BAUD)\n", spec.c_str());
      return kExitBadInput;
    }
    if (slcan_.open(device)) return kExitOk;
    std::fprintf(stderr, "freefloat-sim: error: --bus: %s\n", slcan_.error().c_str());
    const int e = slcan_.last_errno();
    return e == ENOENT || e == ENOTDIR || e == EINVAL || e == ENOTSOCK || e == ENOTTY || e == ENAMETOOLONG || e == EACCES ? kExitBadInput : kExitRunFailed;
  }
  hal::CanPort& port() { return slcan_on_ ? static_cast<hal::CanPort&>(slcan_) : socket_; }
  // The descriptor to poll (SocketCAN only).
  [[nodiscard]] int fd() const { return socket_.fd(); }
  [[nodiscard]] bool is_slcan() const { return slcan_on_; }
  bool wait_readable(int timeout_ms) { return slcan_on_ ? slcan_.wait_readable(timeout_ms) : socket_.wait_readable(timeout_ms); }
  // The next frame for the nodes; frames no node serves are passed to `skipped` (for the log).
  template <typename Skipped>
  bool receive(hal::CanFrame& f, Skipped&& skipped) {
    if (!slcan_on_) return socket_.receive(f);
    while (slcan_.receive(f)) {
      for (const hal::CanFilter& filter : filters_)
        if (filter.matches(f.id)) return true;
      skipped(f);
    }
    return false;
  }
  // The link is gone (the serial line's peer hung up); error() says how.
  [[nodiscard]] bool closed() const { return slcan_on_ && slcan_.closed(); }
  [[nodiscard]] const std::string& error() const { return slcan_on_ ? slcan_.error() : socket_.error(); }
  // The interface name written into the candump log.
  [[nodiscard]] std::string log_name(const std::string& spec) const { return slcan_on_ ? "slcan0" : spec; }

 private:
  bool slcan_on_ = false;
  std::vector<hal::CanFilter> filters_;
  hal::socketcan::SocketCanPort socket_;
  hal::slcan::SlcanPort slcan_;
};

// The simulator process in its phases: open (the link, the candump log, the nodes' ports, the
// plant, the run log), the frames until the firmware's NMT stop, and the summary. Each phase
// returns kExitOk to go on, else the exit code, with the error printed.
class SimulatorProcess {
 public:
  SimulatorProcess(const description::Scenario& scenario, const CanProcessOptions& o)
      : scenario_(scenario), o_(o), joints_(static_cast<int>(scenario.robot.joints.size())) {}

  int open();
  int run();
  int finish();

 private:
  int open_link();
  void build_plant();
  bool deliver_batch(std::size_t bus);
  bool deliver_round();
  bool wait_readable(int timeout_ms);
  void log_received(const hal::CanFrame& f) {
    if (candump_.is_open()) received_.push_back(f);
  }

  const description::Scenario& scenario_;
  const CanProcessOptions& o_;
  const int joints_;
  // One link per bus of the layout (`--bus a,b,c`); an slcan line carries the one bus of a layout.
  std::vector<std::unique_ptr<BusLink>> links_;
  std::vector<std::string> names_;
  std::vector<bool> synced_;  // this cycle's SYNC has been handed over, per bus
  // --candump: every frame received from the link and every frame sent on it, at the simulator's
  // lockstep time (the `now` the plant is polled at).
  hal::log::CandumpWriter candump_;
  std::optional<hal::log::LoggingCanPort> logged_;
  std::vector<hal::CanFrame> received_;  // this batch's frames, logged once its `now` is known
  std::vector<std::unique_ptr<RoutedPort>> locals_;  // the joints', then the navigation node's
  std::vector<std::size_t> local_bus_;                // the bus of each of locals_
  std::optional<sim::BusPlant> plant_;
  std::optional<RunLog> log_;
  std::uint64_t wall0_ = 0;
  long syncs_ = 0, k_ = -1;
  std::uint64_t sync_base_ = 0;
  bool stopped_ = false;
};

// The nodes a bus carries (node-ids from the layout), as receive filters.
std::vector<hal::CanFilter> bus_filters(const description::Scenario& s, const std::vector<sim::Cia402DriveConfig>& drives,
                                        std::size_t bus) {
  std::vector<hal::CanFilter> filters;
  for (std::size_t j = 0; j < drives.size(); ++j)
    if (s.bus.bus_of_joint(static_cast<int>(j)) == static_cast<int>(bus))
      for (const hal::CanFilter& f : node_filters(drives[j].node_id)) filters.push_back(f);
  if (std::max(0, s.bus.bus_of_navigation()) == static_cast<int>(bus))
    for (const hal::CanFilter& f : node_filters(nav_config(s).node_id)) filters.push_back(f);
  return filters;
}

int SimulatorProcess::open_link() {
  names_ = split_interfaces(o_.interface_name);
  if (names_.size() != scenario_.bus.buses.size()) {
    std::fprintf(stderr, "freefloat-sim: error: --bus %s: %zu link(s) for the %zu bus(es) of %s\n", o_.interface_name.c_str(),
                 names_.size(), scenario_.bus.buses.size(), scenario_.bus.source.c_str());
    return kExitBadInput;
  }
  const std::vector<sim::Cia402DriveConfig> drives = drive_configs(scenario_);
  for (std::size_t b = 0; b < names_.size(); ++b) {
    links_.push_back(std::make_unique<BusLink>());
    if (const int rc = links_.back()->open(names_[b], bus_filters(scenario_, drives, b), scenario_.bus.buses[b].fd); rc != kExitOk)
      return rc;
  }
  synced_.assign(links_.size(), false);
  if (links_.size() > 1 && (!o_.candump.empty() || links_.front()->is_slcan())) {
    std::fprintf(stderr, "freefloat-sim: error: --candump and slcan links carry one bus; this layout has %zu\n", links_.size());
    return kExitBadInput;
  }
  if (!o_.candump.empty() && !candump_.open(o_.candump, links_[0]->log_name(o_.interface_name))) {
    std::fprintf(stderr, "freefloat-sim: error: %s: %s\n", o_.candump.c_str(), candump_.error().c_str());
    return kExitBadInput;
  }
  logged_.emplace(links_[0]->port(), candump_);
  return kExitOk;
}

void SimulatorProcess::build_plant() {
  const std::vector<sim::Cia402DriveConfig> drives = drive_configs(scenario_);
  auto bus_port = [&](int bus) -> hal::CanPort& {
    if (bus == 0 && candump_.is_open()) return *logged_;
    return links_[static_cast<std::size_t>(bus)]->port();
  };
  std::vector<hal::CanPort*> joint_ports;
  for (int j = 0; j < joints_; ++j) {
    hal::CanPort& bus = bus_port(std::max(0, scenario_.bus.bus_of_joint(j)));
    locals_.push_back(std::make_unique<RoutedPort>(bus, node_filters(drives[static_cast<std::size_t>(j)].node_id)));
    local_bus_.push_back(static_cast<std::size_t>(std::max(0, scenario_.bus.bus_of_joint(j))));
    joint_ports.push_back(locals_.back().get());
  }
  local_bus_.push_back(static_cast<std::size_t>(std::max(0, scenario_.bus.bus_of_navigation())));
  locals_.push_back(std::make_unique<RoutedPort>(bus_port(std::max(0, scenario_.bus.bus_of_navigation())),
                                                 node_filters(nav_config(scenario_).node_id)));
  sim::BusPlantConfig pc;
  pc.cycle_s = scenario_.rates.inner_period;
  pc.velocity_drive = o_.drive == description::VelocityDrive::kPi ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal;
  pc.drives = drives;
  pc.nav = nav_config(scenario_);
  pc.silent_nav = scenario_.bus.navigation_node() == nullptr;
  pc.faults = scenario_.faults;  // the controller faults are the virtual bus's only: skipped here
  std::unique_ptr<sim::Plant> initial = make_plant(scenario_, o_.mode, o_.drive);
  plant_.emplace(std::move(*initial), joint_ports, *locals_.back(), pc);
}

int SimulatorProcess::open() {
  // Before anything is opened: the candump log goes into the output directory too.
  if (std::string error; !o_.force && !check_out_dir(o_.out_dir, error)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  if (const int rc = open_link(); rc != kExitOk) return rc;
  build_plant();
  RunOptions ro;
  ro.out_dir = o_.out_dir;
  ro.force = true;  // checked above, before the candump log was opened
  log_.emplace(scenario_, ro, o_.mode, o_.drive, o_.interface_name);
  std::string error;
  if (!log_->open(plant_->plant(), error)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  wall0_ = monotonic_ns();
  plant_->boot(0);
  if (o_.ready_fd >= 0) {
    const char ready[] = "ready\n";
    if (write(o_.ready_fd, ready, sizeof ready - 1) < 0) return kExitRunFailed;
    close(o_.ready_fd);
  }
  return kExitOk;
}

// Hands the frames to the nodes in bus order, up to and including a SYNC: that is the point at
// which the plant advances, for every node alike. True if the batch ended with a SYNC.
bool SimulatorProcess::deliver_batch(std::size_t bus) {
  bool sync = false;
  hal::CanFrame f;
  BusLink& link = *links_[bus];
  while (!sync && link.receive(f, [this](const hal::CanFrame& skipped) { log_received(skipped); })) {
    log_received(f);
    for (std::size_t j = 0; j < locals_.size(); ++j)
      if (local_bus_[j] == bus) locals_[j]->route(f);
    const co::CobId c = co::classify(f.can_id());
    if (k_ < 0 && c.service == co::Service::kRpdo && c.pdo == 1) {
      k_ = 0;
      plant_->start_faults(sync_base_ + static_cast<std::uint64_t>(syncs_ > 0 ? syncs_ - 1 : 0) * kMs);  // frame 0's SYNC
      log_->record(0, plant_->plant(), plant_->last_command());
    }
    sync = f.can_id() == co::kSyncId;
    co::NmtCommand cs{};
    std::uint8_t node = 0;
    if (co::decode_nmt(f, cs, node) && cs == co::NmtCommand::kStop && node == 0 && syncs_ > 0) stopped_ = true;
  }
  return sync;
}

// One batch from every bus that has not yet handed over this cycle's SYNC. True once every bus
// has: the plant advances then, one cycle for every node alike. Before the first SYNC (start-up)
// every batch is handed to the plant as it comes.
bool SimulatorProcess::deliver_round() {
  for (std::size_t b = 0; b < links_.size(); ++b)
    if (!synced_[b]) synced_[b] = deliver_batch(b);
  for (const bool s : synced_)
    if (!s) return false;
  synced_.assign(links_.size(), false);
  return true;
}

bool SimulatorProcess::wait_readable(int timeout_ms) {
  if (links_.size() == 1) return links_[0]->wait_readable(timeout_ms);
  std::vector<pollfd> fds;
  for (const auto& l : links_) fds.push_back(pollfd{l->fd(), POLLIN, 0});
  return ::poll(fds.data(), fds.size(), timeout_ms) > 0;
}

// The log starts at the last SYNC before the first RPDO1 (frame 0 of the run: the warm-up cycles
// before it leave the robot at rest), as the virtual-bus run does.
int SimulatorProcess::run() {
  auto wall_ms = [&] { return (monotonic_ns() - wall0_) / kMs * kMs; };
  while (!stopped_) {
    if (!wait_readable(o_.timeout_s * 1000)) {
      if (links_[0]->closed()) {
        std::fprintf(stderr, "freefloat-sim: error: %s (after %ld SYNCs)\n", links_[0]->error().c_str(), syncs_);
        return kExitRunFailed;
      }
      std::fprintf(stderr, "freefloat-sim: error: no frame from the firmware on %s for %d s (after %ld SYNCs)\n",
                   o_.interface_name.c_str(), o_.timeout_s, syncs_);
      return kExitRunFailed;
    }
    const bool sync = deliver_round();
    // Several buses: a SYNC handed over on some but not all of them waits for the others.
    if (!sync && std::find(synced_.begin(), synced_.end(), true) != synced_.end()) continue;
    if (sync && syncs_ == 0) sync_base_ = wall_ms() + kMs;
    const std::uint64_t now = syncs_ == 0 && !sync ? wall_ms() : sync_base_ + static_cast<std::uint64_t>(syncs_) * kMs;
    for (const hal::CanFrame& r : received_) candump_.write(r, now);
    received_.clear();
    logged_->set_time_ns(now);
    while (plant_->poll(now)) {
    }
    if (sync) {
      ++syncs_;
      if (k_ >= 0) log_->record(++k_, plant_->plant(), plant_->last_command());
    }
  }
  return kExitOk;
}

int SimulatorProcess::finish() {
  candump_.close();
  RunResult result;
  RunSummary& s = log_->result().summary;
  s.frames = static_cast<unsigned long long>(k_ < 0 ? 0 : k_);
  s.final_mode.clear();  // the firmware's to say (its fault_summary.json; the launcher merges it in)
  if (!log_->finish(plant_->plant(), static_cast<double>(monotonic_ns() - wall0_) * 1e-9, result)) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", result.error.c_str());
    return kExitRunFailed;
  }
  std::printf("freefloat-sim: %ld SYNCs on %s; max |e_P| %.3f mm, at end %.4f mm; wrote %s/log.csv\n", syncs_,
              o_.interface_name.c_str(), 1e3 * result.summary.max_position_error, 1e3 * result.summary.position_error_at_end,
              o_.out_dir.c_str());
  return kExitOk;
}

}  // namespace

int run_simulator_process(const description::Scenario& scenario, const CanProcessOptions& options) {
  std::string error;
  bool ok = description::check_plant_robot(scenario, error);
  if (ok && scenario.bus_jitter_s > 0.0) {
    ok = false;
    error = scenario.source_file + ": bus_jitter_us: frame jitter is the in-process virtual bus's; on SocketCAN the "
                                   "kernel and the interface time the frames: run with --bus virtual";
  }
  if (!ok) {
    std::fprintf(stderr, "freefloat-sim: error: %s\n", error.c_str());
    return kExitBadInput;
  }
  SimulatorProcess p(scenario, options);
  int code = p.open();
  if (code == kExitOk) code = p.run();
  if (code == kExitOk) code = p.finish();
  return code;
}


}  // namespace ff::tools
