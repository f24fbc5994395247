// The simulator process of a two-process CAN run (freefloat-sim): the plant and the drive and
// navigation emulators behind one bus port. Host code.
#include "ff/tools/run/can_process.hpp"

#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <deque>
#include <memory>
#include <string_view>
#include <vector>

#include "ff/sim/drives/bus_plant.hpp"
#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/slcan_port.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/hal/log/candump.hpp"
#include "ff/tools/run/run_log.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace co = hal::canopen;

namespace {

constexpr std::uint64_t kMs = 1'000'000;

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

hal::CanFilter exact(std::uint32_t id) { return hal::CanFilter::standard(id); }


// One emulator's endpoint: frames come from the shared link through route(); frames go out on it.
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

constexpr std::string_view kSlcanPrefix = "slcan:";

// The simulator's link to the firmware: a SocketCAN interface (`--bus vcan0`: kernel filters for
// the identifiers the nodes serve) or a serial line speaking slcan (`--bus slcan:PATH[@BAUD]`, a
// tty, a pty or a Unix-domain socket such as qemu's UART of the bare-metal image). A serial line
// has no kernel filters: the same filters are applied to what it receives, so that both links hand
// the nodes the same frames.
class BusLink {
 public:
  // Opens `spec`. 0 on success; else prints why and returns the exit code (2: the spec names
  // nothing usable, 1: the link failed).
  int open(const std::string& spec, std::vector<hal::CanFilter> filters) {
    filters_ = std::move(filters);
    if (std::string_view(spec).substr(0, kSlcanPrefix.size()) != kSlcanPrefix) {
      if (socket_.open(spec, filters_)) return 0;
      std::fprintf(stderr, "freefloat-sim: error: %s\n", socket_.error().c_str());
      return 1;
    }
    slcan_on_ = true;
    const std::string device = spec.substr(kSlcanPrefix.size());
    if (device.empty()) {
      std::fprintf(stderr, "freefloat-sim: error: --bus %s: no device path (slcan:PATH or slcan:PATH@BAUD)\n", spec.c_str());
      return 2;
    }
    if (slcan_.open(device)) return 0;
    std::fprintf(stderr, "freefloat-sim: error: --bus: %s\n", slcan_.error().c_str());
    const int e = slcan_.last_errno();
    return e == ENOENT || e == ENOTDIR || e == EINVAL || e == ENOTSOCK || e == ENOTTY || e == ENAMETOOLONG || e == EACCES ? 2 : 1;
  }
  hal::CanPort& port() { return slcan_on_ ? static_cast<hal::CanPort&>(slcan_) : socket_; }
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

int simulator_process(const description::Scenario& scenario, const CanProcessOptions& o) {
  const int n = static_cast<int>(scenario.robot.joints.size());
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < n; ++j)
    for (const hal::CanFilter& f : node_filters(static_cast<std::uint8_t>(co::kFirstJointNode + j))) filters.push_back(f);
  for (const hal::CanFilter& f : node_filters(co::kNavNode)) filters.push_back(f);
  BusLink link;
  if (const int rc = link.open(o.interface_name, filters); rc != 0) return rc;
  // --candump: every frame received from the link and every frame sent on it, at the simulator's
  // lockstep time (the `now` the plant is polled at).
  hal::log::CandumpWriter candump;
  if (!o.candump.empty() && !candump.open(o.candump, link.log_name(o.interface_name))) {
    std::fprintf(stderr, "freefloat-sim: error: %s: %s\n", o.candump.c_str(), candump.error().c_str());
    return 2;
  }
  hal::log::LoggingCanPort logged(link.port(), candump);
  hal::CanPort& bus = candump.is_open() ? static_cast<hal::CanPort&>(logged) : link.port();
  std::vector<hal::CanFrame> received;  // this batch's frames, logged once its `now` is known
  auto log_received = [&](const hal::CanFrame& f) {
    if (candump.is_open()) received.push_back(f);
  };
  std::vector<std::unique_ptr<LocalPort>> locals;
  std::vector<hal::CanPort*> joint_ports;
  for (int j = 0; j < n; ++j) {
    locals.push_back(std::make_unique<LocalPort>(bus, node_filters(static_cast<std::uint8_t>(co::kFirstJointNode + j))));
    joint_ports.push_back(locals.back().get());
  }
  locals.push_back(std::make_unique<LocalPort>(bus, node_filters(co::kNavNode)));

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
    if (!link.wait_readable(o.timeout_s * 1000)) {
      if (link.closed()) {
        std::fprintf(stderr, "freefloat-sim: error: %s (after %ld SYNCs)\n", link.error().c_str(), syncs);
        return 1;
      }
      std::fprintf(stderr, "freefloat-sim: error: no frame from the firmware on %s for %d s (after %ld SYNCs)\n",
                   o.interface_name.c_str(), o.timeout_s, syncs);
      return 1;
    }
    // Hand the frames to the nodes in bus order, up to and including a SYNC: that is the point at
    // which the plant advances, for every node alike.
    bool sync = false;
    hal::CanFrame f;
    while (!sync && link.receive(f, log_received)) {
      log_received(f);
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
    for (const hal::CanFrame& r : received) candump.write(r, now);
    received.clear();
    logged.set_time_ns(now);
    while (plant.poll(now)) {
    }
    if (sync) {
      ++syncs;
      if (k >= 0) log.record(++k, plant.plant(), plant.last_command());
    }
  }
  candump.close();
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

int run_simulator_process(const description::Scenario& scenario, const CanProcessOptions& options) {
  return simulator_process(scenario, options);
}


}  // namespace ff::tools
