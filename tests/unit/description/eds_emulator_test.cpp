// sim/eds/*.eds against the emulators they describe: every object of each EDS goes through the
// emulator's own SDO server as real SDO frames (a loopback port into the node): it exists, its
// upload has the size of its DataType and the EDS default, writes to read-only objects abort with
// 0x06010002 (and reads of write-only ones with 0x06010001), writable objects take a value of their
// size and refuse one of another size and one beyond LowLimit/HighLimit, and an object is accepted
// into a TPDO / RPDO mapping exactly when the EDS says so. The reverse: the emulator answers no
// object and no sub-index that the EDS does not list.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "ff/hal/canopen/protocol.hpp"
#include "ff/sim/drives/cia402_drive.hpp"
#include "ff/sim/sensors/navigation_sensor.hpp"
#include "ff/tools/description/eds.hpp"
#include "eds_walk.hpp"
#include "loopback_port.hpp"

namespace ff::test {
namespace {

namespace co = hal::canopen;
namespace fd = description;
using sim::test::LoopbackPort;
using sim::test::SdoClient;

const std::string kEdsDir = FF_EDS_DIR;

enum class Kind { kDrive, kNavigation };

// One freshly booted node on its own loopback port, in pre-operational.
struct Node {
  LoopbackPort port;
  std::unique_ptr<sim::CanopenSlave> slave;
  std::unique_ptr<SdoClient> sdo;
  std::uint8_t id = 0;
};

std::unique_ptr<Node> make_node(Kind kind) {
  auto n = std::make_unique<Node>();
  if (kind == Kind::kDrive) {
    sim::Cia402DriveConfig c;
    c.node_id = 5;  // not the default: the $NODEID defaults must follow the node-id
    n->slave = std::make_unique<sim::Cia402Drive>(n->port, c);
  } else {
    sim::NavigationSensorConfig c;
    c.node_id = 40;
    n->slave = std::make_unique<sim::NavigationSensor>(n->port, c);
  }
  n->id = n->slave->node_id();
  n->slave->boot(0);
  n->port.tx.clear();
  n->sdo = std::make_unique<SdoClient>(n->port, *n->slave);
  return n;
}

using eds_walk::masked;
using eds_walk::name;
using eds_walk::Upload;

Upload upload(Node& n, std::uint16_t index, std::uint8_t sub) {
  return eds_walk::upload_outcome(n.sdo->raw(co::encode_sdo_upload_request(n.id, index, sub)), index, sub);
}

struct Case {
  Kind kind;
  const char* eds;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.eds; }

class EdsWalk : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    std::string error;
    ASSERT_TRUE(fd::load_eds(kEdsDir + "/" + GetParam().eds, eds_, error)) << error;
    ASSERT_FALSE(eds_.objects.empty());
  }
  [[nodiscard]] std::unique_ptr<Node> node() const { return make_node(GetParam().kind); }

  // A PDO object can only be written as CiA 301 allows: its PDO invalid and its mapping empty first.
  static void prepare_pdo_write(Node& n, std::uint16_t index) {
    if (index < 0x1400 || index >= 0x1C00) return;
    const auto pdo = static_cast<std::uint16_t>(index & 0x01FFu);
    const auto comm = static_cast<std::uint16_t>((index >= 0x1800 ? 0x1800 : 0x1400) + pdo);
    const auto map = static_cast<std::uint16_t>(comm + 0x200);
    const Upload cob = upload(n, comm, co::kPdoCobIdSub);
    ASSERT_EQ(cob.code, 0u);
    ASSERT_EQ(n.sdo->write(comm, co::kPdoCobIdSub, cob.value | co::kPdoInvalidBit, 4), 0u);
    ASSERT_EQ(n.sdo->write(map, 0, 0, 1), 0u);
  }

  // The value a write of `o` is tried with: its LowLimit if it has one, else its default.
  [[nodiscard]] std::uint32_t good_value(const fd::EdsObject& o, std::uint8_t id) const {
    if (o.low_limit) return masked(o.low_limit->for_node(id), o.size);
    return o.default_value ? masked(o.default_value->for_node(id), o.size) : 0u;
  }

  fd::Eds eds_;
};

TEST_P(EdsWalk, EveryObjectExistsWithTheSizeOfItsDataTypeAndItsDefault) {
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name);
    auto n = node();
    const Upload u = upload(*n, o.index, o.sub);
    if (!fd::eds_readable(o.access)) {
      EXPECT_EQ(u.code, co::sdo::kAbortWriteOnly);
      continue;
    }
    ASSERT_EQ(u.code, 0u) << "the emulator does not answer it";
    ASSERT_NE(o.size, 0u) << "every emulated object has a fixed size";
    EXPECT_EQ(u.size, o.size) << fd::eds_type_name(o.data_type);
    ASSERT_TRUE(o.default_value.has_value()) << "every emulated object has a DefaultValue";
    EXPECT_EQ(u.value, masked(o.default_value->for_node(n->id), o.size)) << o.default_text;
  }
}

TEST_P(EdsWalk, AccessIsHonoured) {
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name + " " + fd::to_string(o.access));
    auto n = node();
    if (!fd::eds_writable(o.access)) {
      EXPECT_EQ(n->sdo->write(o.index, o.sub, good_value(o, n->id), o.size), co::sdo::kAbortReadOnly);
      continue;
    }
    prepare_pdo_write(*n, o.index);
    const std::uint8_t wrong = o.size == 1 ? 2 : 1;
    EXPECT_EQ(n->sdo->write(o.index, o.sub, good_value(o, n->id), wrong), co::sdo::kAbortLengthMismatch);
    EXPECT_EQ(n->sdo->write(o.index, o.sub, good_value(o, n->id), o.size), 0u);
  }
}

TEST_P(EdsWalk, ValuesBeyondTheLimitsAreRefused) {
  int limits = 0;
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name);
    const std::int64_t type_max = (std::int64_t{1} << (8 * o.size - (o.data_type <= fd::eds_type::kInteger32 ? 1 : 0))) - 1;
    const std::int64_t type_min = o.data_type <= fd::eds_type::kInteger32 ? -type_max - 1 : 0;
    for (const auto& [limit, step] : {std::pair{o.low_limit, -1}, std::pair{o.high_limit, 1}}) {
      if (!limit) continue;
      auto n = node();
      const std::int64_t beyond = limit->for_node(n->id) + step;
      if (beyond < type_min || beyond > type_max) continue;
      prepare_pdo_write(*n, o.index);
      EXPECT_NE(n->sdo->write(o.index, o.sub, masked(beyond, o.size), o.size), 0u) << beyond;
      ++limits;
    }
  }
  if (GetParam().kind == Kind::kDrive) {
    EXPECT_EQ(limits, 9);  // 0x6060 both ways, 0x6076, the four mapping counts, the two SYNC start values
  }
}

TEST_P(EdsWalk, PdoMappabilityIsTheEmulatorsMappingCheck) {
  if (!eds_.has_index(0x1600) || !eds_.has_index(0x1A00)) {
    // A node without PDO parameters: nothing may claim to be mappable.
    for (const fd::EdsObject& o : eds_.objects) {
      EXPECT_FALSE(o.pdo_mapping) << name(o);
    }
    return;
  }
  for (const fd::EdsObject& o : eds_.objects) {
    SCOPED_TRACE(name(o) + " " + o.name);
    const std::uint32_t entry = co::mapping_entry(o.index, o.sub, static_cast<std::uint8_t>(8 * o.size));
    for (const bool transmit : {true, false}) {
      auto n = node();
      const auto map = static_cast<std::uint16_t>(transmit ? 0x1A00 : 0x1600);
      prepare_pdo_write(*n, map);
      const std::uint32_t code = n->sdo->write(map, 1, entry, 4);
      const bool mappable = transmit ? fd::eds_tpdo_mappable(o) : fd::eds_rpdo_mappable(o);
      EXPECT_EQ(code == 0, mappable) << (transmit ? "TPDO" : "RPDO") << " abort " << std::hex << code;
    }
  }
}

// Every index 0x0000..0xFFFF at sub-index 0, and every sub-index of the communication profile
// (0x1000..0x1FFF) and the device profile (0x6000..0x6FFF) areas, which the emulators implement.
TEST_P(EdsWalk, TheEmulatorAnswersNoObjectTheEdsDoesNotList) {
  auto n = node();
  int probed = 0;
  const auto probe = [&](std::uint16_t index, std::uint8_t sub) {
    if (eds_.find(index, sub) != nullptr || HasFailure()) return;
    const std::uint32_t expected = eds_.has_index(index) ? co::sdo::kAbortNoSubindex : co::sdo::kAbortNoObject;
    const Upload u = upload(*n, index, sub);
    ASSERT_EQ(u.code, expected) << std::hex << "read of 0x" << index << ":" << unsigned{sub};
    ASSERT_EQ(n->sdo->write(index, sub, 0, 1), expected) << std::hex << "write of 0x" << index << ":" << unsigned{sub};
    ++probed;
  };
  for (unsigned index = 0; index <= 0xFFFF; ++index) probe(static_cast<std::uint16_t>(index), 0);
  for (const unsigned base : {0x1000u, 0x6000u}) {
    for (unsigned index = base; index < base + 0x1000; ++index)
      for (unsigned sub = 1; sub <= 0xFF; ++sub) probe(static_cast<std::uint16_t>(index), static_cast<std::uint8_t>(sub));
  }
  EXPECT_GT(probed, 65536);
}

INSTANTIATE_TEST_SUITE_P(Emulators, EdsWalk,
                         ::testing::Values(Case{Kind::kDrive, "cia402_drive.eds"},
                                           Case{Kind::kNavigation, "navigation_node.eds"}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return i.param.kind == Kind::kDrive ? "Cia402Drive" : "NavigationNode";
                         });

}  // namespace
}  // namespace ff::test
