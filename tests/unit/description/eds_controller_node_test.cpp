// sim/eds/freefloat_controller.eds against the controller's own CANopen node (ff::app::BusNode),
// as eds_emulator_test.cpp does for the emulators: every object of the EDS goes through the node's
// SDO server as real SDO frames (handed to on_frame(), served by next_command(), with a controller
// that accepts every command it knows): it exists, its upload has the size of its DataType and the
// EDS default, writes to read-only and const objects abort with 0x06010002 and reads of write-only
// ones with 0x06010001, writable objects take a value of their size and refuse one of another
// size, take their LowLimit/HighLimit and refuse a value beyond. The reverse: the node answers no
// object and no sub-index that the EDS does not list. The fixed PDO mappings: every entry is an
// object the EDS marks mappable in that direction, of the entry's length, each mapping fills 8
// bytes, every mappable object is in a mapping; and the frames the node sends and takes are laid
// out as the mappings say.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <initializer_list>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "ff/firmware/app/bus_node.hpp"
#include "ff/hal/canopen/protocol.hpp"
#include "ff/tools/description/eds.hpp"
#include "eds_walk.hpp"
#include "loopback_port.hpp"

namespace ff::test {
namespace {

namespace co = hal::canopen;
namespace fd = description;
using sim::test::LoopbackPort;

const std::string kEdsPath = std::string(FF_EDS_DIR) + "/freefloat_controller.eds";
constexpr std::uint8_t kNodeId = 40;  // not 1: the $NODEID defaults must follow the node-id
constexpr std::uint32_t kNoAnswer = 0xFFFFFFFFu;

// The node on a loopback port, booted (pre-operational), and the part of the controller that
// answers its commands: every command of FF_COMMANDS is accepted, any other id refused as unknown,
// as Controller<N> would refuse it.
struct ControllerNode {
  LoopbackPort port;
  app::BusNode node;
  std::vector<app::Command> commands;  // every command the node handed over

  void serve(std::uint64_t now_ns = 0) {
    app::Command c;
    while (node.next_command(now_ns, c)) {
      commands.push_back(c);
      const auto id = static_cast<int>(c.id);
      const app::Refusal reason = id >= 1 && id <= app::kCommandIdMax ? app::Refusal::kAccepted : app::Refusal::kUnknownCommand;
      node.command_result(app::CommandResult{reason, c.sequence}, c);
    }
  }
  // Sends one SDO request and returns the node's SDO reply (len 0 if none); other frames stay in
  // port.tx.
  hal::CanFrame raw(const hal::CanFrame& request) {
    node.on_frame(request, 0);
    serve();
    hal::CanFrame reply;
    for (auto it = port.tx.begin(); it != port.tx.end(); ++it) {
      if (it->can_id() == co::sdo_tx_id(kNodeId)) {
        reply = *it;
        port.tx.erase(it);
        break;
      }
    }
    return reply;
  }
  // 0 or the abort code (kNoAnswer: no reply; 0xFFFFFFFE: a reply that is neither).
  std::uint32_t write(std::uint16_t index, std::uint8_t sub, std::uint32_t value, std::uint8_t size) {
    const hal::CanFrame reply = raw(co::encode_sdo_download(kNodeId, index, sub, value, size));
    if (reply.len == 0) return kNoAnswer;
    const co::SdoMessage m = co::decode_sdo(reply);
    if (m.kind == co::SdoKind::kAbort) return m.value;
    return m.kind == co::SdoKind::kDownloadReply && m.index == index && m.sub == sub ? 0u : 0xFFFFFFFEu;
  }
};

std::unique_ptr<ControllerNode> make_node() {
  auto n = std::make_unique<ControllerNode>();
  app::BusNodeConfig c;
  c.node_id = kNodeId;
  EXPECT_TRUE(n->node.init(c, &n->port));
  n->node.boot(0);
  n->port.tx.clear();
  return n;
}

using eds_walk::masked;
using eds_walk::name;
using eds_walk::Upload;

Upload upload(ControllerNode& n, std::uint16_t index, std::uint8_t sub) {
  return eds_walk::upload_outcome(n.raw(co::encode_sdo_upload_request(kNodeId, index, sub)), index, sub);
}

// The value a write of `o` is tried with: its LowLimit if it has one, else its default.
std::uint32_t good_value(const fd::EdsObject& o) {
  if (o.low_limit) return masked(o.low_limit->for_node(kNodeId), o.size);
  return o.default_value ? masked(o.default_value->for_node(kNodeId), o.size) : 0u;
}

bool is_rpdo_mapping(std::uint16_t index) { return index >= 0x1600 && index < 0x1800; }

struct Entry {
  std::uint16_t index;
  std::uint8_t sub;
  std::uint8_t bits;
};

class ControllerNodeEds : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(fd::load_eds(kEdsPath, eds_, error)) << error;
    ASSERT_FALSE(eds_.objects.empty());
  }
  // The entries of the mapping object `index`, from the EDS defaults.
  [[nodiscard]] std::vector<Entry> mapping(std::uint16_t index) const {
    std::vector<Entry> out;
    const fd::EdsObject* count = eds_.find(index, 0);
    if (count == nullptr || !count->default_value) {
      ADD_FAILURE() << name(index, 0) << " missing or without a default";
      return out;
    }
    for (std::int64_t s = 1; s <= count->default_value->value; ++s) {
      const fd::EdsObject* e = eds_.find(index, static_cast<std::uint8_t>(s));
      if (e == nullptr || !e->default_value) {
        ADD_FAILURE() << name(index, static_cast<std::uint8_t>(s)) << " missing or without a default";
        return out;
      }
      const auto v = static_cast<std::uint32_t>(e->default_value->value);
      out.push_back({static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>((v >> 8) & 0xFF),
                     static_cast<std::uint8_t>(v & 0xFF)});
    }
    return out;
  }
  fd::Eds eds_;
};

TEST_F(ControllerNodeEds, IsTheNodesIdentity) {
  EXPECT_EQ(eds_.vendor_number, app::kNodeVendorId);
  EXPECT_EQ(eds_.product_number, app::kNodeProductCode);
  const fd::EdsObject* revision = eds_.find(0x1018, 3);
  ASSERT_NE(revision, nullptr);
  ASSERT_TRUE(revision->default_value.has_value());
  EXPECT_EQ(revision->default_value->value, app::kNodeRevision);
  for (int k = 0; k < app::kNodeTpdos; ++k) {
    const fd::EdsObject* start = eds_.find(static_cast<std::uint16_t>(0x1800 + k), 6);
    ASSERT_NE(start, nullptr) << "TPDO" << k + 1;
    ASSERT_TRUE(start->default_value.has_value());
    EXPECT_EQ(start->default_value->value, app::kNodeTpdoSyncStart[k]) << "TPDO" << k + 1;
  }
}

TEST_F(ControllerNodeEds, EveryObjectExistsWithTheSizeOfItsDataTypeAndItsDefault) {
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name);
    auto n = make_node();
    const Upload u = upload(*n, o.index, o.sub);
    if (!fd::eds_readable(o.access)) {
      EXPECT_EQ(u.code, co::sdo::kAbortWriteOnly);
      continue;
    }
    ASSERT_EQ(u.code, 0u) << std::hex << "the node does not answer it: 0x" << u.code;
    ASSERT_NE(o.size, 0u) << "every object of the node has a fixed size";
    EXPECT_EQ(u.size, o.size) << fd::eds_type_name(o.data_type);
    ASSERT_TRUE(o.default_value.has_value()) << "every readable object has a DefaultValue";
    EXPECT_EQ(u.value, masked(o.default_value->for_node(kNodeId), o.size)) << o.default_text;
  }
}

TEST_F(ControllerNodeEds, AccessIsHonoured) {
  int writable = 0;
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name + " " + fd::to_string(o.access));
    auto n = make_node();
    if (!fd::eds_writable(o.access)) {
      EXPECT_EQ(n->write(o.index, o.sub, good_value(o), o.size), co::sdo::kAbortReadOnly);
      continue;
    }
    const std::uint8_t wrong = o.size == 1 ? 2 : 1;
    EXPECT_EQ(n->write(o.index, o.sub, good_value(o), wrong), co::sdo::kAbortLengthMismatch);
    EXPECT_EQ(n->write(o.index, o.sub, good_value(o), o.size), 0u);
    ++writable;
  }
  // 0x1017, the four TPDOs' COB-ID and transmission type, 0x2000:01..02, 0x2001:01..03, 0x2002,
  // 0x2003:01..0A.
  EXPECT_EQ(writable, 1 + 8 + 2 + 3 + 1 + 10);
}

TEST_F(ControllerNodeEds, WritingTheExecuteObjectSubmitsTheCommand) {
  auto n = make_node();
  ASSERT_EQ(n->write(0x2000, 1, 7, 2), 0u);
  ASSERT_EQ(n->write(0x2000, 2, static_cast<std::uint32_t>(app::CommandId::kStop), 1), 0u);
  ASSERT_EQ(n->commands.size(), 1u);
  EXPECT_EQ(n->commands[0].id, app::CommandId::kStop);
  EXPECT_EQ(n->commands[0].source, app::CommandSource::kBus);
  EXPECT_EQ(n->commands[0].sequence & 0xFFFFu, 7u);
  EXPECT_EQ(upload(*n, 0x2004, 1).value, 7u);
  EXPECT_EQ(upload(*n, 0x2004, 2).value, 0u);
  EXPECT_EQ(upload(*n, 0x2004, 3).value, static_cast<std::uint32_t>(app::CommandId::kStop));
  EXPECT_EQ(upload(*n, 0x2005, 1).value, 1u);
}

TEST_F(ControllerNodeEds, TheLimitsAreTakenAndValuesBeyondThemRefused) {
  int limits = 0;
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name);
    const bool is_signed = o.data_type <= fd::eds_type::kInteger32;
    const std::int64_t type_max = (std::int64_t{1} << (8 * o.size - (is_signed ? 1 : 0))) - 1;
    const std::int64_t type_min = is_signed ? -type_max - 1 : 0;
    for (const auto& [limit, step] : {std::pair{o.low_limit, -1}, std::pair{o.high_limit, 1}}) {
      if (!limit) continue;
      auto n = make_node();
      // The limit itself is taken (a limit tighter than the node's is as wrong as a looser one).
      EXPECT_EQ(n->write(o.index, o.sub, masked(limit->for_node(kNodeId), o.size), o.size), 0u) << "the limit " << limit->value;
      const std::int64_t beyond = limit->for_node(kNodeId) + step;
      if (beyond < type_min || beyond > type_max) continue;
      EXPECT_NE(n->write(o.index, o.sub, masked(beyond, o.size), o.size), 0u) << beyond;
      // The node hands every execute to the controller, which refuses an id outside FF_COMMANDS.
      if (o.index == 0x2000 && o.sub == 2) {
        EXPECT_EQ(upload(*n, 0x2004, 2).value, static_cast<std::uint32_t>(app::Refusal::kUnknownCommand));
      }
      ++limits;
    }
  }
  // The four transmission types both ways, 0x2000:02 both ways, 0x2002 below 1, 0x2003:01..02
  // above 1.
  EXPECT_EQ(limits, 13);
}

TEST_F(ControllerNodeEds, TheFixedMappingsCarryMappableObjectsAndFillEightBytes) {
  std::set<std::pair<std::uint16_t, std::uint8_t>> mapped;
  int mappings = 0;
  for (const std::uint16_t index : std::initializer_list<std::uint16_t>{0x1600, 0x1601, 0x1A00, 0x1A01, 0x1A02, 0x1A03}) {
    SCOPED_TRACE(name(index, 0));
    ASSERT_TRUE(eds_.has_index(index));
    for (const fd::EdsObject& o : eds_.objects) {
      if (o.index == index) {
        EXPECT_EQ(o.access, fd::EdsAccess::kConst) << name(o) << ": the mappings are fixed";
      }
    }
    int bits = 0;
    for (const Entry& e : mapping(index)) {
      const fd::EdsObject* o = eds_.find(e.index, e.sub);
      ASSERT_NE(o, nullptr) << "maps " << name(e.index, e.sub) << ", which the EDS does not list";
      EXPECT_TRUE(o->pdo_mapping) << "maps " << name(*o) << ", which has PDOMapping=0";
      EXPECT_EQ(e.bits, 8 * o->size) << name(*o) << ": the entry's length is not the object's";
      if (is_rpdo_mapping(index)) {
        EXPECT_TRUE(fd::eds_rpdo_mappable(*o)) << name(*o) << " is " << fd::to_string(o->access) << " in an RPDO";
      } else {
        EXPECT_TRUE(fd::eds_tpdo_mappable(*o)) << name(*o) << " is " << fd::to_string(o->access) << " in a TPDO";
      }
      EXPECT_TRUE(mapped.insert({e.index, e.sub}).second) << name(*o) << " is mapped twice";
      bits += e.bits;
    }
    EXPECT_EQ(bits, 64) << "the mapping does not fill the 8 bytes of a classic frame";
    ++mappings;
  }
  EXPECT_EQ(mappings, 6);
  // PDOMapping=1 exactly on the objects a mapping carries.
  for (const fd::EdsObject& o : eds_.objects)
    EXPECT_EQ(o.pdo_mapping, mapped.count({o.index, o.sub}) == 1) << name(o) << " PDOMapping=" << o.pdo_mapping;
}

// The TPDOs the node sends are the mappings' objects, in the mappings' order, with the values an
// SDO upload of those objects gives.
TEST_F(ControllerNodeEds, TheTpdosAreLaidOutAsTheirMappings) {
  auto n = make_node();
  n->node.master_operational();
  n->node.begin_cycle(1, 0);
  ASSERT_EQ(n->node.nmt_state(), co::NmtState::kOperational) << "the node did not start with its master";
  n->port.tx.clear();
  app::NodeSample s;
  s.mode = 1;
  s.faults = 0x00000005u;
  s.queued = 2;
  s.active_source = 2;
  s.active_sequence = 9;
  s.ee_position = {1.234567, -0.5, 0.25};
  const double h = std::sqrt(0.5);
  s.ee_quaternion = {h, 0.0, 0.0, h};
  s.position_error = 0.0123;
  s.orientation_error = 0.0456;
  std::map<std::uint32_t, hal::CanFrame> first;  // the first frame of each TPDO COB-ID
  std::uint64_t now = 0;
  for (int cycle = 1; cycle < 40 && first.size() < 4; ++cycle) {
    n->node.begin_cycle(static_cast<std::uint8_t>(cycle % 10 + 1), now);
    n->node.publish(s);
    for (const hal::CanFrame& f : n->port.take())
      for (int k = 0; k < 4; ++k)
        if (f.can_id() == co::tpdo_id(k + 1, kNodeId)) first.emplace(f.can_id(), f);
    now += 1'000'000;
  }
  ASSERT_EQ(first.size(), 4u) << "not every TPDO was sent within 40 SYNCs";
  for (int k = 0; k < 4; ++k) {
    SCOPED_TRACE("TPDO" + std::to_string(k + 1));
    const hal::CanFrame& f = first.at(co::tpdo_id(k + 1, kNodeId));
    ASSERT_EQ(f.len, 8u);
    int at = 0;
    for (const Entry& e : mapping(static_cast<std::uint16_t>(0x1A00 + k))) {
      const Upload u = upload(*n, e.index, e.sub);
      ASSERT_EQ(u.code, 0u) << name(e.index, e.sub);
      std::uint32_t carried = 0;
      for (int b = 0; b < e.bits / 8; ++b) carried |= std::uint32_t{f.data[static_cast<std::size_t>(at + b)]} << (8 * b);
      EXPECT_EQ(carried, u.value) << name(e.index, e.sub) << " at byte " << at;
      at += e.bits / 8;
    }
  }
  // The values themselves, in the units of the EDS.
  const auto i32 = [](std::uint32_t v) { return static_cast<std::int32_t>(v); };
  const auto i16 = [](std::uint32_t v) { return static_cast<std::int16_t>(static_cast<std::uint16_t>(v)); };
  EXPECT_EQ(upload(*n, 0x2100, 1).value, 1u);
  EXPECT_EQ(upload(*n, 0x2100, 2).value, 2u);
  EXPECT_EQ(upload(*n, 0x2100, 3).value, 5u);
  EXPECT_EQ(upload(*n, 0x2100, 4).value, 2u);
  EXPECT_EQ(upload(*n, 0x2100, 5).value, 9u);
  EXPECT_NEAR(i32(upload(*n, 0x2101, 1).value), 1234567, 1);
  EXPECT_NEAR(i32(upload(*n, 0x2101, 2).value), -500000, 1);
  EXPECT_NEAR(i32(upload(*n, 0x2101, 3).value), 250000, 1);
  EXPECT_NEAR(upload(*n, 0x2102, 1).value, 1230, 1);
  EXPECT_NEAR(upload(*n, 0x2102, 2).value, 456, 1);
  EXPECT_NEAR(i16(upload(*n, 0x2103, 1).value), 0, 1);
  EXPECT_NEAR(i16(upload(*n, 0x2103, 2).value), 0, 1);
  EXPECT_NEAR(i16(upload(*n, 0x2103, 3).value), std::lround(h * 32768.0), 1);
}

// RPDO1 and RPDO2 write the objects of their mappings; RPDO2 submits the goto.
TEST_F(ControllerNodeEds, TheRpdosWriteTheObjectsOfTheirMappings) {
  auto n = make_node();
  n->node.master_operational();
  n->node.begin_cycle(1, 0);
  ASSERT_EQ(n->node.nmt_state(), co::NmtState::kOperational) << "the node did not start with its master";
  n->port.tx.clear();
  const std::int32_t x = -1500000, y = 2250000, z = 125000;
  const std::uint16_t duration = 350, sequence = 41;
  hal::CanFrame r1, r2;
  r1.id = co::rpdo_id(1, kNodeId);
  r1.len = 8;
  std::memcpy(&r1.data[0], &x, 4);
  std::memcpy(&r1.data[4], &y, 4);
  r2.id = co::rpdo_id(2, kNodeId);
  r2.len = 8;
  std::memcpy(&r2.data[0], &z, 4);
  std::memcpy(&r2.data[4], &duration, 2);
  std::memcpy(&r2.data[6], &sequence, 2);
  n->node.on_frame(r1, 0);
  n->node.on_frame(r2, 0);
  n->serve();
  ASSERT_EQ(n->commands.size(), 1u) << "RPDO2 did not submit a goto";
  const app::Command& c = n->commands[0];
  EXPECT_EQ(c.id, app::CommandId::kGoto);
  EXPECT_EQ(c.source, app::CommandSource::kBus);
  EXPECT_EQ(c.sequence & 0xFFFFu, sequence);
  EXPECT_NEAR(c.go.position[0], -1.5, 1e-9);
  EXPECT_NEAR(c.go.position[1], 2.25, 1e-9);
  EXPECT_NEAR(c.go.position[2], 0.125, 1e-9);
  EXPECT_NEAR(c.go.duration_s, 3.5, 1e-9);
  EXPECT_EQ(c.go.frame, app::GotoFrame::kAbsolute);
  EXPECT_TRUE(c.go.keep_orientation);
  // Each mapped object holds what the RPDOs carried, in the mappings' order.
  std::vector<std::uint32_t> carried = {static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y),
                                        static_cast<std::uint32_t>(z), duration, sequence};
  std::size_t i = 0;
  for (const std::uint16_t map : std::initializer_list<std::uint16_t>{0x1600, 0x1601}) {
    for (const Entry& e : mapping(map)) {
      ASSERT_LT(i, carried.size());
      const Upload u = upload(*n, e.index, e.sub);
      ASSERT_EQ(u.code, 0u) << name(e.index, e.sub);
      EXPECT_EQ(u.value, carried[i]) << name(e.index, e.sub);
      ++i;
    }
  }
  EXPECT_EQ(i, carried.size());
  EXPECT_EQ(upload(*n, 0x2004, 1).value, sequence);
  EXPECT_EQ(upload(*n, 0x2004, 2).value, 0u);
  EXPECT_EQ(upload(*n, 0x2004, 3).value, static_cast<std::uint32_t>(app::CommandId::kGoto));
}

// Every index 0x0000..0xFFFF at sub-index 0, and every sub-index of the communication profile area
// (0x1000..0x1FFF) and of the manufacturer area the node uses (0x2000..0x2FFF).
TEST_F(ControllerNodeEds, TheNodeAnswersNoObjectTheEdsDoesNotList) {
  auto n = make_node();
  int probed = 0;
  const auto probe = [&](std::uint16_t index, std::uint8_t sub) {
    if (eds_.find(index, sub) != nullptr || HasFailure()) return;
    const std::uint32_t expected = eds_.has_index(index) ? co::sdo::kAbortNoSubindex : co::sdo::kAbortNoObject;
    const Upload u = upload(*n, index, sub);
    ASSERT_EQ(u.code, expected) << std::hex << "read of 0x" << index << ":" << unsigned{sub};
    ASSERT_EQ(n->write(index, sub, 0, 1), expected) << std::hex << "write of 0x" << index << ":" << unsigned{sub};
    ++probed;
  };
  for (unsigned index = 0; index <= 0xFFFF; ++index) probe(static_cast<std::uint16_t>(index), 0);
  for (const unsigned base : {0x1000u, 0x2000u}) {
    for (unsigned index = base; index < base + 0x1000; ++index)
      for (unsigned sub = 1; sub <= 0xFF; ++sub) probe(static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub));
  }
  EXPECT_GT(probed, 65536);
  EXPECT_TRUE(n->commands.empty());
}

}  // namespace
}  // namespace ff::test
