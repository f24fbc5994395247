// freefloat-sim --standalone: the emulators on wall time for any CANopen master (see
// sim_standalone.hpp). Host code.
#include "ff/tools/run/sim_standalone.hpp"
#include "ff/tools/run/routed_port.hpp"

#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ff/hal/canopen/profile.hpp"
#include "ff/hal/linux/realtime.hpp"
#include "ff/hal/linux/socketcan_port.hpp"
#include "ff/sim/drives/bus_plant.hpp"
#include "ff/tools/description/scenario.hpp"
#include "ff/tools/run/exit_code.hpp"
#include "ff/tools/run/setup.hpp"

namespace ff::tools {

namespace co = hal::canopen;

namespace {

constexpr const char* kName = "freefloat-sim";
// The longest the loop waits for a frame before it polls the nodes again: the resolution of the
// heartbeat producer and of the SYNC-loss watchdog.
constexpr int kPollMs = 1;

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int /*signal*/) { g_stop = 1; }

struct StandaloneOptions {
  std::string scenario_path;
  std::string interface_name;
  std::string nodes;          // "1,2,nav"
  bool nodes_given = false;   // false: every joint and the navigation node
  double duration_s = 0.0;    // 0: until SIGINT/SIGTERM
  int sync_timeout_ms = -1;   // the drives' SYNC-loss timeout; -1: Cia402DriveConfig's default
  std::string drive = "ideal";
  int ready_fd = -1;
};

// The nodes that run: joint i (0-based) if joints[i], and the navigation node if nav.
struct NodeSelection {
  std::vector<bool> joints;
  bool nav = false;
};

// Parses --nodes: joint numbers 1..joint_count and "nav", comma-separated.
bool select_nodes(const StandaloneOptions& o, int joint_count, NodeSelection& out, std::string& error) {
  out.joints.assign(static_cast<std::size_t>(joint_count), !o.nodes_given);
  out.nav = !o.nodes_given;
  if (o.nodes_given && o.nodes.empty()) {
    error = "--nodes: no node given (joint numbers 1.." + std::to_string(joint_count) + " and/or 'nav')";
    return false;
  }
  std::string_view rest = o.nodes;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view item = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
    if (item == "nav") {
      out.nav = true;
      continue;
    }
    int joint = 0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), joint);
    if (ec != std::errc{} || end != item.data() + item.size() || joint < 1 || joint > joint_count) {
      error = "--nodes: '" + std::string(item) + "' is neither a joint number 1.." + std::to_string(joint_count) +
              " of the scenario's robot nor 'nav'";
      return false;
    }
    out.joints[static_cast<std::size_t>(joint - 1)] = true;
  }
  return true;
}

// The emulators of the selected nodes behind one socket, polled on wall time.
class StandaloneSimulator {
 public:
  StandaloneSimulator(const description::Scenario& scenario, const StandaloneOptions& o, NodeSelection nodes)
      : scenario_(scenario), o_(o), nodes_(std::move(nodes)) {}
  int open();
  int run();

 private:
  void build_plant();

  const description::Scenario& scenario_;
  const StandaloneOptions& o_;
  const NodeSelection nodes_;
  hal::socketcan::SocketCanPort socket_;
  std::vector<std::unique_ptr<RoutedPort>> ports_;  // the joints', then the navigation node's
  std::vector<RoutedPort*> active_;                 // the ports of the nodes that run
  std::optional<sim::BusPlant> plant_;
  long syncs_ = 0;
  unsigned long long frames_ = 0;
};

void StandaloneSimulator::build_plant() {
  const int n = static_cast<int>(nodes_.joints.size());
  sim::BusPlantConfig pc;
  pc.cycle_s = scenario_.rates.inner_period;
  pc.velocity_drive = o_.drive == "pi" ? sim::DriveKind::kVelocityPi : sim::DriveKind::kVelocityIdeal;
  pc.drives = drive_configs(scenario_);
  pc.nav.error = nav_error_model(scenario_);
  std::vector<hal::CanPort*> joint_ports;
  for (int j = 0; j < n; ++j) {
    if (o_.sync_timeout_ms >= 0) pc.drives[static_cast<std::size_t>(j)].sync_timeout_ms = static_cast<std::uint32_t>(o_.sync_timeout_ms);
    ports_.push_back(std::make_unique<RoutedPort>(socket_, node_filters(pc.drives[static_cast<std::size_t>(j)].node_id)));
    joint_ports.push_back(ports_.back().get());
    if (nodes_.joints[static_cast<std::size_t>(j)]) active_.push_back(ports_.back().get());
    else pc.silent_joints.push_back(j);
  }
  ports_.push_back(std::make_unique<RoutedPort>(socket_, node_filters(co::kNavNode)));
  if (nodes_.nav) active_.push_back(ports_.back().get());
  pc.silent_nav = !nodes_.nav;
  const description::VelocityDrive drive = o_.drive == "pi" ? description::VelocityDrive::kPi : description::VelocityDrive::kIdeal;
  std::unique_ptr<sim::Plant> initial = make_plant(scenario_, description::Mode::kTorque, drive);
  plant_.emplace(std::move(*initial), joint_ports, *ports_.back(), pc);
}

// The socket passes only what the selected nodes serve, so a node left out never sees a frame.
int StandaloneSimulator::open() {
  const int n = static_cast<int>(nodes_.joints.size());
  std::vector<hal::CanFilter> filters;
  for (int j = 0; j < n; ++j)
    if (nodes_.joints[static_cast<std::size_t>(j)])
      for (const hal::CanFilter& f : node_filters(static_cast<std::uint8_t>(co::kFirstJointNode + j))) filters.push_back(f);
  if (nodes_.nav)
    for (const hal::CanFilter& f : node_filters(co::kNavNode)) filters.push_back(f);
  if (!socket_.open(o_.interface_name, filters)) {
    std::fprintf(stderr, "%s: error: --bus %s: %s\n", kName, o_.interface_name.c_str(), socket_.error().c_str());
    return kExitRunFailed;
  }
  build_plant();
  return kExitOk;
}

// Boots the selected nodes, says so (stdout, and "ready" on --ready-fd), then routes every frame
// to the nodes and polls them with the wall clock until a signal or the end of --duration.
int StandaloneSimulator::run() {
  const std::uint64_t t0 = hal::rt::monotonic_ns();
  const std::uint64_t end = o_.duration_s > 0.0 ? t0 + static_cast<std::uint64_t>(o_.duration_s * 1e9) : 0;
  plant_->boot(t0);
  std::string list;
  for (std::size_t j = 0; j < nodes_.joints.size(); ++j)
    if (nodes_.joints[j]) list += (list.empty() ? "" : ",") + std::to_string(co::kFirstJointNode + j);
  if (nodes_.nav) list += (list.empty() ? "" : ",") + std::to_string(co::kNavNode) + " (nav)";
  std::printf("%s: standalone on %s: node-ids %s booted\n", kName, o_.interface_name.c_str(), list.c_str());
  std::fflush(stdout);
  if (o_.ready_fd >= 0) {
    const char ready[] = "ready\n";
    if (write(o_.ready_fd, ready, sizeof ready - 1) < 0) return kExitRunFailed;
    close(o_.ready_fd);
  }
  while (g_stop == 0) {
    socket_.wait_readable(kPollMs);
    hal::CanFrame f;
    while (socket_.receive(f)) {
      ++frames_;
      for (RoutedPort* p : active_) p->route(f);
    }
    if (const int e = socket_.last_errno(); e == ENETDOWN || e == ENODEV || e == ENXIO) {
      std::fprintf(stderr, "%s: error: --bus %s: %s (after %ld SYNCs)\n", kName, o_.interface_name.c_str(),
                   std::strerror(e), syncs_);
      return kExitRunFailed;  // the interface went down or away: nothing more will arrive
    }
    const std::uint64_t now = hal::rt::monotonic_ns();
    while (plant_->poll(now)) ++syncs_;
    if (end != 0 && now >= end) break;
  }
  std::printf("%s: standalone: %llu frames received, %ld SYNCs handled in %.1f s\n", kName, frames_, syncs_,
              static_cast<double>(hal::rt::monotonic_ns() - t0) * 1e-9);
  return kExitOk;
}

// The command line; kExitOk to go on, else the exit code (help: kExitOk through `done`).
int parse_options(int argc, char** argv, StandaloneOptions& o, bool& done) {
  CLI::App app{"freefloat-sim --standalone: the CiA 402 drive and navigation emulators on wall time, "
               "for any CANopen master on a SocketCAN interface"};
  app.name(kName);
  bool standalone = false;
  app.add_flag("--standalone", standalone, "run the emulators for any master (this mode)")->required();
  app.add_option("scenario", o.scenario_path, "scenario YAML file: the robot whose joints are emulated")->required();
  app.add_option("--bus", o.interface_name, "SocketCAN interface (vcan0, can0, ...)")->required();
  CLI::Option* nodes = app.add_option("--nodes", o.nodes, "the nodes that run, comma-separated: joint numbers (1-based, node-id = joint) "
                                     "and 'nav'; default: every joint and nav");
  app.add_option("--duration", o.duration_s, "stop after S seconds of wall time (default: at SIGINT/SIGTERM)")
      ->check(CLI::Range(0.0, 1e6));
  const std::string sync_default = std::to_string(sim::Cia402DriveConfig{}.sync_timeout_ms);
  app.add_option("--sync-timeout", o.sync_timeout_ms, "the drives' SYNC-loss timeout in ms, 0: off (default " + sync_default + ")")
      ->check(CLI::Range(0, 60000));
  app.add_option("--drive", o.drive, "velocity drive model")->check(CLI::IsMember({"ideal", "pi"}));
  app.add_option("--ready-fd", o.ready_fd, "file descriptor to write 'ready' to once the nodes have booted");
  done = false;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    done = true;
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;
  }
  o.nodes_given = nodes->count() > 0;
  if (std::string_view(o.interface_name).substr(0, 6) == "slcan:") {
    std::fprintf(stderr, "%s: error: --bus %s: the standalone mode runs on a SocketCAN interface only\n", kName,
                 o.interface_name.c_str());
    done = true;
    return kExitBadInput;
  }
  return kExitOk;
}

}  // namespace

int run_standalone_simulator(int argc, char** argv) {
  StandaloneOptions o;
  bool done = false;
  if (const int rc = parse_options(argc, argv, o, done); done) return rc;
  description::Scenario scenario;
  std::string error;
  if (!description::load_scenario(o.scenario_path, scenario, error)) {
    std::fprintf(stderr, "%s: error: %s\n", kName, error.c_str());
    return kExitBadInput;
  }
  if (scenario.bus_jitter_s > 0.0) {
    std::fprintf(stderr, "%s: error: %s: bus_jitter_us: frame jitter is the in-process virtual bus's; on SocketCAN the "
                         "kernel and the interface time the frames\n", kName, scenario.source_file.c_str());
    return kExitBadInput;
  }
  NodeSelection nodes;
  if (!select_nodes(o, static_cast<int>(scenario.robot.joints.size()), nodes, error)) {
    std::fprintf(stderr, "%s: error: %s\n", kName, error.c_str());
    return kExitBadInput;
  }
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  StandaloneSimulator sim(scenario, o, std::move(nodes));
  if (const int rc = sim.open(); rc != kExitOk) return rc;
  return sim.run();
}

}  // namespace ff::tools
