// The start-up plan of every node (what the master sends it before NMT start), its check against the
// node's EDS, the layout's node-id and role rules, and the plan written as a C++ header.
#include "ff/tools/description/bus_check.hpp"

#include <cstdio>
#include <map>
#include <sstream>
#include <string>

#include "ff/hal/canopen/protocol.hpp"

namespace ff::description {
namespace {

namespace co = hal::canopen;
namespace obj = hal::canopen::object;

std::string hex(std::uint32_t v, int digits) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%0*X", digits, static_cast<unsigned>(v));
  return b;
}

std::string object_name(std::uint16_t index, std::uint8_t sub) {
  char b[16];
  std::snprintf(b, sizeof(b), "0x%04X:%02X", index, sub);
  return b;
}

// ---------------------------------------------------------------- the plan

void add(NodePlan& p, std::uint16_t index, std::uint8_t sub, std::uint8_t size, std::uint32_t value, std::uint32_t mask = 0) {
  p.steps.push_back(StartupSdo{p.node.id, index, sub, size, value, mask});
}

// CiA 301 remapping, as the master's add_pdo_steps: invalidate, clear, entries, count, type,
// [SYNC start], validate.
void add_pdo(NodePlan& p, const char* name, bool transmit, int pdo, std::uint8_t type, std::uint8_t sync_start,
             const std::vector<std::uint32_t>& entries) {
  const auto offset = static_cast<std::uint16_t>(pdo - 1);
  const auto comm = static_cast<std::uint16_t>((transmit ? obj::kTpdoCommunication : obj::kRpdoCommunication) + offset);
  const auto map = static_cast<std::uint16_t>((transmit ? obj::kTpdoMapping : obj::kRpdoMapping) + offset);
  const std::uint32_t cob_id = transmit ? co::tpdo_id(pdo, p.node.id) : co::rpdo_id(pdo, p.node.id);
  add(p, comm, co::kPdoCobIdSub, 4, cob_id | co::kPdoInvalidBit);
  add(p, map, 0, 1, 0);
  for (std::size_t i = 0; i < entries.size(); ++i) add(p, map, static_cast<std::uint8_t>(i + 1), 4, entries[i]);
  add(p, map, 0, 1, static_cast<std::uint32_t>(entries.size()));
  add(p, comm, co::kPdoTransmissionTypeSub, 1, type);
  if (sync_start != 0) add(p, comm, co::kPdoSyncStartSub, 1, sync_start);
  add(p, comm, co::kPdoCobIdSub, 4, cob_id);
  p.pdos.push_back(PdoPlan{name, transmit, entries});
}

template <std::size_t K>
std::vector<std::uint32_t> entries(const std::uint32_t (&map)[K]) {
  return {std::begin(map), std::end(map)};
}

std::uint8_t tpdo2_sync_start(int joint, int ratio) {
  if (ratio <= 0) return 0;
  return static_cast<std::uint8_t>((co::kTpdo2FirstCounter - 1 + joint) % ratio + 1);
}

void plan_joint(NodePlan& p, const BusLayout& layout, const StartupOptions& options) {
  const bool velocity = options.mode == hal::CommandMode::kVelocity;
  const int j = p.node.joint;
  add(p, obj::kDeviceType, 0, 0, 0x0192, 0xFFFF);
  add(p, obj::kModesOfOperation, 0, 1,
      static_cast<std::uint32_t>(velocity ? co::OperationMode::kCsv : co::OperationMode::kCst));
  add(p, obj::kRatedTorque, 0, 4, options.rated_torque_mnm);
  add(p, obj::kHeartbeatProducer, 0, 2, layout.timeouts.heartbeat_ms);
  add_pdo(p, "TPDO1", true, 1, 1, 0, entries(co::kTpdo1Map));
  add_pdo(p, "TPDO2", true, 2, static_cast<std::uint8_t>(layout.outer_ratio), tpdo2_sync_start(j, layout.outer_ratio),
          entries(co::kTpdo2Map));
  add_pdo(p, "RPDO1", false, 1, 1, 0, velocity ? entries(co::kRpdoVelocityMap) : entries(co::kRpdoTorqueMap));
  add_pdo(p, "RPDO2", false, 2, 0xFF, 0, entries(co::kRpdo2Map));
  p.walk.push_back(StartupSdo{p.node.id, obj::kStatusword, 0, 0, 0, 0});
  p.walk.push_back(StartupSdo{p.node.id, obj::kControlword, 0, 2, co::controlword::kShutdown, 0});
}

void plan_navigation(NodePlan& p, const BusLayout& layout) {
  add(p, obj::kDeviceType, 0, 0, 0, 0);
  add(p, obj::kHeartbeatProducer, 0, 2, layout.timeouts.heartbeat_ms);
}

// The node of a role and its bus, or nullptr.
const BusNode* find_node(const BusLayout& layout, NodeRole role, int joint, int& bus) {
  for (std::size_t b = 0; b < layout.buses.size(); ++b) {
    for (const BusNode& n : layout.buses[b].nodes) {
      if (n.role == role && (role != NodeRole::kJoint || n.joint == joint)) {
        bus = static_cast<int>(b);
        return &n;
      }
    }
  }
  return nullptr;
}

NodePlan make_plan(const BusLayout& layout, const BusNode& n, int bus) {
  NodePlan p;
  p.node = n;
  p.bus = bus;
  p.bus_name = layout.buses[static_cast<std::size_t>(bus)].name;
  p.fd = layout.buses[static_cast<std::size_t>(bus)].fd;
  return p;
}

// ---------------------------------------------------------------- the check against an EDS

std::string who(const NodePlan& p) {
  return p.bus_name + ": node " + std::to_string(p.node.id) + " (" + role_name(p.node) + ")";
}

// A raw value of `size` bytes as the signed or unsigned integer of the object's data type.
std::int64_t as_integer(std::uint32_t raw, const EdsObject& o) {
  const bool is_signed = o.data_type == eds_type::kInteger8 || o.data_type == eds_type::kInteger16 ||
                         o.data_type == eds_type::kInteger32;
  if (!is_signed || o.size >= 4) return is_signed ? static_cast<std::int32_t>(raw) : static_cast<std::int64_t>(raw);
  const unsigned bits = 8u * o.size;
  const std::uint32_t masked = raw & ((1u << bits) - 1u);
  return (masked & (1u << (bits - 1))) != 0 ? static_cast<std::int64_t>(masked) - (std::int64_t{1} << bits) : masked;
}

void check_download(const NodePlan& p, const StartupSdo& s, const EdsObject& o, const std::string& what,
                    std::vector<std::string>& out) {
  if (!eds_writable(o.access))
    out.push_back(what + " is " + to_string(o.access) + " in the EDS, but the master writes it");
  if (o.size != s.size)
    out.push_back(what + ": the master writes " + std::to_string(s.size) + " byte(s), the EDS DataType is " +
                  eds_type_name(o.data_type) + " (" + std::to_string(o.size) + " bytes)");
  const std::int64_t v = as_integer(s.value, o);
  const std::int64_t lo = o.low_limit ? o.low_limit->for_node(p.node.id) : v;
  const std::int64_t hi = o.high_limit ? o.high_limit->for_node(p.node.id) : v;
  if (v < lo || v > hi)
    out.push_back(what + ": the master writes " + std::to_string(v) + ", outside the EDS limits [" +
                  std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

void check_upload(const NodePlan& p, const StartupSdo& s, const EdsObject& o, const std::string& what,
                  std::vector<std::string>& out) {
  if (!eds_readable(o.access)) out.push_back(what + " is " + to_string(o.access) + " in the EDS, but the master reads it");
  if (s.mask == 0 || !o.default_value) return;
  const auto v = static_cast<std::uint32_t>(o.default_value->for_node(p.node.id));
  if ((v & s.mask) != (s.value & s.mask))
    out.push_back(what + ": the EDS default " + hex(v, 8) + " does not match what the master expects, " +
                  hex(s.value & s.mask, 8) + " under the mask " + hex(s.mask, 8));
}

void check_step(const NodePlan& p, const StartupSdo& s, const Eds& eds, std::vector<std::string>& out) {
  const std::string what = who(p) + ": " + object_name(s.index, s.sub);
  const EdsObject* o = eds.find(s.index, s.sub);
  if (o == nullptr) {
    out.push_back(what + " is not in " + eds.source + ", but the master " + (s.size == 0 ? "reads" : "writes") + " it");
    return;
  }
  if (s.size == 0) check_upload(p, s, *o, what, out);
  else check_download(p, s, *o, what, out);
}

void check_pdo(const NodePlan& p, const PdoPlan& pdo, const Eds& eds, std::vector<std::string>& out) {
  const std::size_t frame = p.fd ? 64 : 8;
  unsigned bits = 0;
  for (const std::uint32_t e : pdo.entries) {
    bits += e & 0xFFu;
    const auto index = static_cast<std::uint16_t>(e >> 16);
    const auto sub = static_cast<std::uint8_t>((e >> 8) & 0xFFu);
    const std::string what = who(p) + ": " + pdo.name + " maps " + object_name(index, sub);
    const EdsObject* o = eds.find(index, sub);
    if (o == nullptr) {
      out.push_back(what + ", which is not in " + eds.source);
      continue;
    }
    if (!o->pdo_mapping) out.push_back(what + ", which the EDS does not allow in a PDO (PDOMapping=0)");
    else if (pdo.transmit && !eds_tpdo_mappable(*o))
      out.push_back(what + ", which is " + to_string(o->access) + ": a TPDO needs a readable object");
    else if (!pdo.transmit && !eds_rpdo_mappable(*o))
      out.push_back(what + ", which is " + to_string(o->access) + ": an RPDO needs a writable object");
    if ((e & 0xFFu) != 8u * o->size)
      out.push_back(what + " with " + std::to_string(e & 0xFFu) + " bits, the EDS DataType is " +
                    eds_type_name(o->data_type) + " (" + std::to_string(8u * o->size) + " bits)");
  }
  if (bits > 8 * frame)
    out.push_back(who(p) + ": " + pdo.name + " maps " + std::to_string((bits + 7) / 8) + " bytes, more than the " +
                  std::to_string(frame) + " bytes of a " + (p.fd ? "CAN FD" : "classic CAN") + " frame");
}

// ---------------------------------------------------------------- the layout

void check_ids(const BusLayout& layout, std::vector<std::string>& out) {
  std::map<int, std::string> used;  // node-id -> who uses it
  const auto claim = [&](int id, const std::string& user) {
    const auto [it, fresh] = used.emplace(id, user);
    if (!fresh) out.push_back("node-id " + std::to_string(id) + " is used twice: by " + it->second + " and by " + user);
  };
  for (const BusSpec& b : layout.buses) {
    for (const BusNode& n : b.nodes) {
      const std::string user = b.name + ": node " + std::to_string(n.id) + " (" + role_name(n) + ")";
      if (n.id < 1 || n.id > 127) out.push_back(user + ": node-id outside 1..127");
      claim(n.id, user);
      if (n.role != NodeRole::kNavigation) continue;
      if (n.id + 1 > 127) out.push_back(user + ": the navigation node also uses node-id + 1 (" + std::to_string(n.id + 1) + "), outside 1..127");
      claim(n.id + 1, user + "'s fifth frame (TPDO1 of node-id + 1)");
    }
  }
}

void check_roles(const BusLayout& layout, int joints, std::vector<std::string>& out) {
  std::map<int, int> seen;
  int navigation = 0;
  int controller = 0;
  for (const BusSpec& b : layout.buses) {
    for (const BusNode& n : b.nodes) {
      if (n.role == NodeRole::kNavigation) {
        ++navigation;
      } else if (n.role == NodeRole::kController) {
        ++controller;
        if (n.telemetry_every < 1 || n.telemetry_every > 240)
          out.push_back(b.name + ": node " + std::to_string(n.id) + " (controller): telemetry_every " +
                        std::to_string(n.telemetry_every) + " cannot be a TPDO transmission type (1..240)");
      } else if (n.joint < 0 || n.joint >= joints) {
        out.push_back(b.name + ": node " + std::to_string(n.id) + " is joint " + std::to_string(n.joint + 1) +
                      ", but the robot has joints 1.." + std::to_string(joints));
      } else {
        ++seen[n.joint];
      }
    }
  }
  for (int j = 0; j < joints; ++j) {
    if (seen[j] != 1)
      out.push_back("joint" + std::to_string(j + 1) + " is on " + std::to_string(seen[j]) + " nodes, must be on exactly one");
  }
  if (navigation > 1) out.push_back("there are " + std::to_string(navigation) + " navigation nodes, at most one is allowed");
  if (controller > 1) out.push_back("there are " + std::to_string(controller) + " controller nodes, at most one is allowed");
  if (layout.outer_ratio < 1 || layout.outer_ratio > 240)
    out.push_back("outer_ratio " + std::to_string(layout.outer_ratio) + " cannot be a TPDO transmission type (1..240)");
  if (layout.timeouts.heartbeat_ms > 0xFFFF)
    out.push_back("timeouts.heartbeat " + std::to_string(layout.timeouts.heartbeat_ms) + " ms does not fit 0x1017 (UNSIGNED16)");
}

// The controller's own node is no node the master configures (it has no start-up plan): its EDS
// must load and declare the four TPDO mappings of bus_node.hpp, 0x1A00..0x1A03, each 8 bytes of
// readable, PDO-mappable objects of the EDS.
void check_controller(const BusLayout& layout, std::vector<std::string>& out) {
  int bus = -1;
  const BusNode* n = find_node(layout, NodeRole::kController, -1, bus);
  if (n == nullptr) return;
  NodePlan p = make_plan(layout, *n, bus);
  p.fd = false;  // the node's PDOs are classic 8-byte frames on every bus
  if (n->eds.empty()) {
    out.push_back(who(p) + ": names no EDS file");
    return;
  }
  Eds eds;
  std::string error;
  if (!load_eds(n->eds, eds, error)) {
    out.push_back(who(p) + ": its EDS does not load: " + error);
    return;
  }
  for (int k = 0; k < 4; ++k) {
    const auto map = static_cast<std::uint16_t>(obj::kTpdoMapping + k);
    const std::string name = "TPDO" + std::to_string(k + 1);
    const EdsObject* count = eds.find(map, 0);
    if (count == nullptr || !count->default_value) {
      out.push_back(who(p) + ": " + name + ": " + object_name(map, 0) + " is not in " + eds.source + " with a DefaultValue");
      continue;
    }
    PdoPlan pdo{name, true, {}};
    const std::int64_t entries = count->default_value->for_node(n->id);
    for (std::int64_t i = 1; i <= entries && i <= 0xFF; ++i) {
      const EdsObject* e = eds.find(map, static_cast<std::uint8_t>(i));
      if (e == nullptr || !e->default_value) {
        out.push_back(who(p) + ": " + name + ": " + object_name(map, static_cast<std::uint8_t>(i)) + " is not in " +
                      eds.source + " with a DefaultValue");
        continue;
      }
      pdo.entries.push_back(static_cast<std::uint32_t>(e->default_value->for_node(n->id)));
    }
    unsigned bits = 0;
    for (const std::uint32_t e : pdo.entries) bits += e & 0xFFu;
    if (bits != 64)
      out.push_back(who(p) + ": " + name + " (" + object_name(map, 0) + ") maps " + std::to_string(bits) +
                    " bits, the controller node's TPDOs are 8 bytes (64 bits)");
    check_pdo(p, pdo, eds, out);
  }
}

}  // namespace

std::string role_name(const BusNode& node) {
  if (node.role == NodeRole::kNavigation) return "navigation";
  if (node.role == NodeRole::kController) return "controller";
  return "joint" + std::to_string(node.joint + 1);
}

std::vector<NodePlan> plan_startup(const BusLayout& layout, int joints, const StartupOptions& options) {
  std::vector<NodePlan> plans;
  for (int j = 0; j < joints; ++j) {
    int bus = -1;
    if (const BusNode* n = find_node(layout, NodeRole::kJoint, j, bus); n != nullptr) {
      plans.push_back(make_plan(layout, *n, bus));
      plan_joint(plans.back(), layout, options);
    }
  }
  int bus = -1;
  if (const BusNode* n = find_node(layout, NodeRole::kNavigation, -1, bus); n != nullptr) {
    plans.push_back(make_plan(layout, *n, bus));
    plan_navigation(plans.back(), layout);
  }
  return plans;
}

void check_node(const NodePlan& plan, const Eds& eds, std::vector<std::string>& problems) {
  for (const StartupSdo& s : plan.steps) check_step(plan, s, eds, problems);
  for (const StartupSdo& s : plan.walk) check_step(plan, s, eds, problems);
  for (const PdoPlan& pdo : plan.pdos) check_pdo(plan, pdo, eds, problems);
}

bool check_bus_layout(const BusLayout& layout, int joints, const StartupOptions& options,
                      std::vector<std::string>& problems) {
  const std::size_t before = problems.size();
  check_ids(layout, problems);
  check_roles(layout, joints, problems);
  for (const NodePlan& p : plan_startup(layout, joints, options)) {
    if (p.node.eds.empty()) {
      problems.push_back(who(p) + ": names no EDS file");
      continue;
    }
    Eds eds;
    std::string error;
    if (!load_eds(p.node.eds, eds, error)) {
      problems.push_back(who(p) + ": its EDS does not load: " + error);
      continue;
    }
    check_node(p, eds, problems);
  }
  check_controller(layout, problems);
  return problems.size() == before;
}

}  // namespace ff::description
