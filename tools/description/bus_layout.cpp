// The bus layout: its loader (a bus file or a scenario's inline `bus:`), its validation, and the
// default layout. Errors name the file and the field: "three_buses.yaml: buses[1].nodes[0].id: ...".
#include "ff/tools/description/bus_layout.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "ff/hal/canopen/profile.hpp"
#include "ff/tools/description/yaml_reader.hpp"

namespace ff::description {

namespace co = hal::canopen;
using detail::LoadError;
using detail::Reader;

namespace {

// The bus index and the node of the first node of `role` (and, for a joint, of joint `joint`).
const BusNode* find_role(const BusLayout& l, NodeRole role, int joint, int& bus) {
  for (std::size_t b = 0; b < l.buses.size(); ++b)
    for (const BusNode& n : l.buses[b].nodes)
      if (n.role == role && (role != NodeRole::kJoint || n.joint == joint)) {
        bus = static_cast<int>(b);
        return &n;
      }
  bus = -1;
  return nullptr;
}

}  // namespace

int BusLayout::bus_of_joint(int joint) const {
  int bus = -1;
  find_role(*this, NodeRole::kJoint, joint, bus);
  return bus;
}

int BusLayout::bus_of_navigation() const {
  int bus = -1;
  find_role(*this, NodeRole::kNavigation, -1, bus);
  return bus;
}

int BusLayout::bus_of_controller() const {
  int bus = -1;
  find_role(*this, NodeRole::kController, -1, bus);
  return bus;
}

const BusNode* BusLayout::joint_node(int joint) const {
  int bus = -1;
  return find_role(*this, NodeRole::kJoint, joint, bus);
}

const BusNode* BusLayout::navigation_node() const {
  int bus = -1;
  return find_role(*this, NodeRole::kNavigation, -1, bus);
}

const BusNode* BusLayout::controller_node() const {
  int bus = -1;
  return find_role(*this, NodeRole::kController, -1, bus);
}

BusLayout default_bus_layout(int joints, double sync_period_s, int outer_ratio) {
  BusLayout l;
  l.source = "default";
  l.sync_period_s = sync_period_s;
  l.outer_ratio = outer_ratio;
  BusSpec bus;
  bus.name = "can0";
  for (int j = 0; j < joints; ++j)
    bus.nodes.push_back(BusNode{static_cast<std::uint8_t>(co::kFirstJointNode + j), NodeRole::kJoint, j, {}, kDefaultTelemetryEvery});
  bus.nodes.push_back(BusNode{co::kNavNode, NodeRole::kNavigation, -1, {}, kDefaultTelemetryEvery});
  l.buses.push_back(std::move(bus));
  return l;
}

namespace {

long long integer(const Reader& rd, const YAML::Node& n, const std::string& field, long long lo, long long hi) {
  const double v = rd.number(n, field);
  if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi))
    rd.fail("field '" + field + "' is " + n.Scalar() + ", must be an integer in [" + std::to_string(lo) + ", " +
            std::to_string(hi) + "]" + Reader::line_of(n));
  return static_cast<long long>(v);
}

bool boolean(const Reader& rd, const YAML::Node& n, const std::string& field) {
  const std::string t = rd.text(n, field);
  if (t == "true") return true;
  if (t == "false") return false;
  rd.fail("field '" + field + "' is '" + t + "', must be true or false" + Reader::line_of(n));
}

void parse_timeouts(const Reader& rd, const YAML::Node& n, BusTimeouts& t) {
  if (!Reader::present(n)) return;
  rd.expect_map(n, "timeouts", {"boot", "sdo", "enable", "heartbeat", "heartbeat_consumer"});
  const auto ms = [&](const char* key, std::uint32_t& out) {
    const YAML::Node v = Reader::child(n, key);
    if (Reader::present(v))
      out = static_cast<std::uint32_t>(integer(rd, v, std::string("timeouts.") + key, 1, 60000));
  };
  ms("boot", t.boot_ms);
  ms("sdo", t.sdo_ms);
  ms("enable", t.enable_ms);
  ms("heartbeat", t.heartbeat_ms);
  ms("heartbeat_consumer", t.heartbeat_consumer_ms);
  if (t.heartbeat_consumer_ms <= t.heartbeat_ms)
    rd.fail("field 'timeouts.heartbeat_consumer' (" + std::to_string(t.heartbeat_consumer_ms) +
            " ms) must be longer than 'timeouts.heartbeat' (" + std::to_string(t.heartbeat_ms) + " ms)");
}

// "joint3" → joint 2 (0-based), "navigation" → navigation, "controller" → the controller's node.
void parse_role(const Reader& rd, const YAML::Node& n, const std::string& field, int joints, BusNode& node) {
  const std::string role = rd.text(n, field);
  if (role == "navigation") {
    node.role = NodeRole::kNavigation;
    return;
  }
  if (role == "controller") {
    node.role = NodeRole::kController;
    return;
  }
  const std::string digits = role.rfind("joint", 0) == 0 ? role.substr(5) : std::string();
  const bool number = !digits.empty() && digits.size() <= 3 &&
                      std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
  const int k = number ? std::stoi(digits) : 0;
  if (k < 1 || k > joints)
    rd.fail("field '" + field + "' is '" + role + "', must be joint1..joint" + std::to_string(joints) +
            ", navigation or controller" + Reader::line_of(n));
  node.role = NodeRole::kJoint;
  node.joint = k - 1;
}

BusNode parse_node(const Reader& rd, const YAML::Node& n, const std::string& item, int joints,
                   const std::filesystem::path& dir) {
  rd.expect_map(n, item, {"id", "role", "eds", "telemetry_every"});
  BusNode node;
  node.id = static_cast<std::uint8_t>(integer(rd, rd.need(n, item, "id"), item + ".id", 1, co::kMaxNodeId));
  parse_role(rd, rd.need(n, item, "role"), item + ".role", joints, node);
  // The controller node's TPDO transmission type (CiA 301: 1..240 SYNCs); no other node has one
  // the layout sets.
  if (const YAML::Node every = Reader::child(n, "telemetry_every"); Reader::present(every)) {
    if (node.role != NodeRole::kController)
      rd.fail("field '" + item + ".telemetry_every' is only allowed on the controller role" + Reader::line_of(every));
    node.telemetry_every = static_cast<int>(integer(rd, every, item + ".telemetry_every", 1, 240));
  }
  const YAML::Node eds = rd.need(n, item, "eds");
  const std::filesystem::path path = dir / rd.text(eds, item + ".eds");
  if (!std::filesystem::is_regular_file(path))
    rd.fail("field '" + item + ".eds': no such file " + path.string() + Reader::line_of(eds));
  node.eds = path.lexically_normal().string();
  return node;
}

void parse_rates(const Reader& rd, const YAML::Node& n, const std::string& item, BusSpec& b) {
  const YAML::Node rate = Reader::child(n, "bit_rate");
  if (Reader::present(rate)) b.bit_rate = static_cast<std::uint32_t>(integer(rd, rate, item + ".bit_rate", 10000, 1000000));
  const YAML::Node fd = Reader::child(n, "fd");
  if (Reader::present(fd)) b.fd = boolean(rd, fd, item + ".fd");
  const YAML::Node data = Reader::child(n, "data_bit_rate");
  if (b.fd && !Reader::present(data)) rd.fail("missing field '" + item + ".data_bit_rate' (required with fd: true)");
  if (!b.fd && Reader::present(data))
    rd.fail("field '" + item + ".data_bit_rate' is given but the bus is classic (fd: false)" + Reader::line_of(data));
  if (b.fd)
    b.data_bit_rate = static_cast<std::uint32_t>(integer(rd, data, item + ".data_bit_rate", b.bit_rate, 12000000));
}

BusSpec parse_bus(const Reader& rd, const YAML::Node& n, const std::string& item, int joints,
                  const std::filesystem::path& dir) {
  rd.expect_map(n, item, {"name", "interface", "bit_rate", "fd", "data_bit_rate", "nodes"});
  BusSpec b;
  b.name = rd.text(rd.need(n, item, "name"), item + ".name");
  if (b.name.empty()) rd.fail("field '" + item + ".name' is empty");
  const YAML::Node itf = Reader::child(n, "interface");
  if (Reader::present(itf)) b.interface = rd.text(itf, item + ".interface");
  if (b.interface.empty() || b.interface.size() > 15)
    rd.fail("field '" + item + ".interface' must be 'virtual' or an interface name of 1..15 characters");
  parse_rates(rd, n, item, b);
  const YAML::Node nodes = rd.need(n, item, "nodes");
  if (!nodes.IsSequence() || nodes.size() == 0)
    rd.fail("field '" + item + ".nodes' must be a non-empty list" + Reader::line_of(nodes));
  for (std::size_t i = 0; i < nodes.size(); ++i)
    b.nodes.push_back(parse_node(rd, nodes[i], item + ".nodes[" + std::to_string(i) + "]", joints, dir));
  return b;
}

// Over all buses: names unique, node-ids unique (the navigation node also takes id + 1), every
// joint exactly once, the navigation node and the controller node at most once each.
void check_nodes(const Reader& rd, const BusLayout& l, int joints) {
  std::set<std::string> names;
  std::map<int, std::string> ids;  // node-id → who takes it
  std::vector<int> seen(static_cast<std::size_t>(joints), 0);
  int navigation = 0;
  int controller = 0;
  for (std::size_t b = 0; b < l.buses.size(); ++b) {
    const BusSpec& bus = l.buses[b];
    if (!names.insert(bus.name).second) rd.fail("buses[" + std::to_string(b) + "]: bus name '" + bus.name + "' is used twice");
    for (const BusNode& n : bus.nodes) {
      const std::string who = n.role == NodeRole::kNavigation   ? std::string("navigation")
                              : n.role == NodeRole::kController ? std::string("controller")
                                                                : "joint" + std::to_string(n.joint + 1);
      const auto take = [&](int id) {
        const auto [it, fresh] = ids.emplace(id, who);
        if (!fresh) rd.fail("bus '" + bus.name + "': node-id " + std::to_string(id) + " of " + who + " is already taken by " + it->second);
      };
      take(n.id);
      if (n.role == NodeRole::kNavigation) {
        if (n.id + 1 > co::kMaxNodeId) rd.fail("bus '" + bus.name + "': the navigation node needs node-ids " + std::to_string(n.id) + " and " + std::to_string(n.id + 1) + " (at most 127)");
        take(n.id + 1);
        ++navigation;
      } else if (n.role == NodeRole::kController) {
        if (++controller > 1) rd.fail("bus '" + bus.name + "': the controller node appears more than once in the layout");
      } else if (++seen[static_cast<std::size_t>(n.joint)] > 1) {
        rd.fail("bus '" + bus.name + "': " + who + " appears more than once in the layout");
      }
    }
  }
  for (int j = 0; j < joints; ++j)
    if (seen[static_cast<std::size_t>(j)] == 0) rd.fail("joint" + std::to_string(j + 1) + " is on no bus");
  if (navigation > 1) rd.fail("the navigation node appears more than once in the layout");
}

void parse_layout(const Reader& rd, const YAML::Node& doc, int joints, const std::filesystem::path& dir, BusLayout& l) {
  if (!doc.IsMap()) rd.fail("is not a bus layout: the top level must be a YAML mapping");
  rd.expect_map(doc, "", {"sync_period", "outer_ratio", "timeouts", "buses"});
  l.sync_period_s = rd.number(rd.need(doc, "", "sync_period"), "sync_period");
  rd.positive(l.sync_period_s, "sync_period");
  l.outer_ratio = static_cast<int>(integer(rd, rd.need(doc, "", "outer_ratio"), "outer_ratio", 1, 240));
  parse_timeouts(rd, Reader::child(doc, "timeouts"), l.timeouts);
  const YAML::Node buses = rd.need(doc, "", "buses");
  if (!buses.IsSequence() || buses.size() == 0 || buses.size() > static_cast<std::size_t>(co::kMaxBuses))
    rd.fail("field 'buses' must be a list of 1.." + std::to_string(co::kMaxBuses) + " buses" + Reader::line_of(buses));
  for (std::size_t i = 0; i < buses.size(); ++i)
    l.buses.push_back(parse_bus(rd, buses[i], "buses[" + std::to_string(i) + "]", joints, dir));
  check_nodes(rd, l, joints);
}

}  // namespace

namespace detail {

// A layout given inline (a mapping) or by path (a string, relative to `dir`).
void load_bus_layout_node(const Reader& rd, const YAML::Node& n, int joints, const std::filesystem::path& dir,
                          BusLayout& out) {
  if (n.IsScalar()) {
    const std::filesystem::path path = dir / n.Scalar();
    std::string error;
    if (!load_bus_layout(path.lexically_normal().string(), joints, out, error)) rd.fail("bus: " + error);
    return;
  }
  BusLayout l;
  l.source = rd.file() + ": bus";
  const Reader inline_reader(rd.file() + ": bus");
  parse_layout(inline_reader, n, joints, dir, l);
  out = std::move(l);
}

}  // namespace detail

bool load_bus_layout(const std::string& path, int joints, BusLayout& out, std::string& error) {
  const Reader rd(path);
  try {
    YAML::Node doc;
    if (!detail::load_yaml_file(path, doc, error)) return false;
    BusLayout l;
    l.source = path;
    parse_layout(rd, doc, joints, std::filesystem::path(path).parent_path(), l);
    out = std::move(l);
    return true;
  } catch (const LoadError& e) {
    error = e.message;
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
  }
  return false;
}

}  // namespace ff::description
