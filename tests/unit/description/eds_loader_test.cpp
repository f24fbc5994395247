// load_eds() / parse_eds(): the EDS files of sim/eds, the number forms, and bad input: a small
// fixture EDS with one fault at a time, whose message must name the file, the section, the key and
// the line.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "ff/tools/description/eds.hpp"

namespace fd = ff::description;

namespace {

const std::string kEdsDir = FF_EDS_DIR;

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "'" << (part) << "' not in: " << (text)

const std::string kFixture = R"([FileInfo]
FileName=fixture.eds
[DeviceInfo]
ProductName=fixture
VendorNumber=0x00000F1F
ProductNumber=7
[MandatoryObjects]
SupportedObjects=3
1=0x1000
2=0x1001
3=0x1018
[OptionalObjects]
SupportedObjects=2
1=0x1800
2=0x6040
; a comment
[1000]
ParameterName=Device type
DataType=0x0007
AccessType=ro
DefaultValue=0x00020192
[1001]
ParameterName=Error register
DataType=0x0005
AccessType=ro
DefaultValue=0
[1018]
ParameterName=Identity
ObjectType=0x9
SubNumber=2
[1018sub0]
ParameterName=Highest sub-index supported
DataType=0x0005
AccessType=ro
DefaultValue=1
[1018sub1]
ParameterName=Vendor-ID
DataType=0x0007
AccessType=ro
DefaultValue=0x00000F1F
[1800]
ParameterName=TPDO1 communication parameter
ObjectType=0x9
SubNumber=2
[1800sub0]
ParameterName=Highest sub-index supported
DataType=0x0005
AccessType=ro
DefaultValue=1
[1800sub1]
ParameterName=COB-ID
DataType=0x0007
AccessType=rw
DefaultValue=$NODEID+0x180
[6040]
ParameterName=Controlword
ObjectType=0x7
DataType=0x0006
AccessType=rw
DefaultValue=0
PDOMapping=1
)";

// The fixture with the first occurrence of `from` replaced by `to`.
std::string with(const std::string& from, const std::string& to, const std::string& text = kFixture) {
  std::string s = text;
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// 1-based line of the first line of `text` that starts with `needle` after the line `after`.
int line_of(const std::string& text, const std::string& needle, const std::string& after = "") {
  std::size_t from = after.empty() ? 0 : text.find(after);
  const std::size_t at = text.find(needle, from);
  int line = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) line += text[i] == '\n' ? 1 : 0;
  return line;
}

std::string error_of(const std::string& text) {
  fd::Eds eds;
  std::string error;
  EXPECT_FALSE(fd::parse_eds(text, "fixture.eds", eds, error));
  EXPECT_EQ(error.rfind("fixture.eds: ", 0), 0u) << error;
  return error;
}

TEST(EdsLoader, ReadsTheFixture) {
  fd::Eds eds;
  std::string error;
  ASSERT_TRUE(fd::parse_eds(kFixture, "fixture.eds", eds, error)) << error;
  EXPECT_EQ(eds.source, "fixture.eds");
  EXPECT_EQ(eds.product_name, "fixture");
  EXPECT_EQ(eds.vendor_number, 0xF1Fu);
  EXPECT_EQ(eds.product_number, 7u);
  ASSERT_EQ(eds.objects.size(), 7u);
  const fd::EdsObject* cob = eds.find(0x1800, 1);
  ASSERT_NE(cob, nullptr);
  EXPECT_EQ(cob->object_type, 0x9);
  EXPECT_EQ(cob->size, 4);
  EXPECT_EQ(cob->access, fd::EdsAccess::kRw);
  ASSERT_TRUE(cob->default_value);
  EXPECT_TRUE(cob->default_value->plus_node_id);
  EXPECT_EQ(cob->default_value->for_node(5), 0x185);
  const fd::EdsObject* cw = eds.find(0x6040, 0);
  ASSERT_NE(cw, nullptr);
  EXPECT_TRUE(cw->pdo_mapping);
  EXPECT_TRUE(fd::eds_tpdo_mappable(*cw));
  EXPECT_TRUE(fd::eds_rpdo_mappable(*cw));
  EXPECT_EQ(eds.find(0x6040, 1), nullptr);
  EXPECT_TRUE(eds.has_index(0x1018));
  EXPECT_FALSE(eds.has_index(0x1017));
}

TEST(EdsLoader, ReadsTheEmulatorsFiles) {
  fd::Eds drive;
  fd::Eds nav;
  std::string error;
  ASSERT_TRUE(fd::load_eds(kEdsDir + "/cia402_drive.eds", drive, error)) << error;
  ASSERT_TRUE(fd::load_eds(kEdsDir + "/navigation_node.eds", nav, error)) << error;
  EXPECT_EQ(drive.objects.size(), 74u);
  EXPECT_EQ(nav.objects.size(), 8u);
  EXPECT_EQ(drive.product_number, 0x402u);
  EXPECT_EQ(nav.product_number, 0xA001u);
  const fd::EdsObject* mode = drive.find(0x6060, 0);
  ASSERT_NE(mode, nullptr);
  EXPECT_EQ(mode->access, fd::EdsAccess::kRww);
  EXPECT_FALSE(fd::eds_tpdo_mappable(*mode));
  EXPECT_TRUE(fd::eds_rpdo_mappable(*mode));
  ASSERT_TRUE(mode->low_limit && mode->high_limit);
  EXPECT_EQ(mode->low_limit->value, 9);
  EXPECT_EQ(mode->high_limit->value, 10);
  EXPECT_EQ(drive.find(0x1800, 4), nullptr);  // the TPDO has no sub-index 4
  EXPECT_NE(drive.find(0x1800, 6), nullptr);
}

TEST(EdsLoader, ReadsTheControllerNodesFile) {
  fd::Eds node;
  std::string error;
  ASSERT_TRUE(fd::load_eds(kEdsDir + "/freefloat_controller.eds", node, error)) << error;
  EXPECT_EQ(node.objects.size(), 100u);
  EXPECT_EQ(node.product_number, 0xC001u);
  const fd::EdsObject* execute = node.find(0x2000, 2);
  ASSERT_NE(execute, nullptr);
  EXPECT_EQ(execute->access, fd::EdsAccess::kWo);
  EXPECT_FALSE(fd::eds_readable(execute->access));
  ASSERT_TRUE(execute->low_limit && execute->high_limit);
  EXPECT_EQ(execute->low_limit->value, 1);
  EXPECT_EQ(execute->high_limit->value, 6);
  const fd::EdsObject* cob = node.find(0x1803, 1);
  ASSERT_NE(cob, nullptr);
  ASSERT_TRUE(cob->default_value.has_value());
  EXPECT_TRUE(cob->default_value->plus_node_id);
  EXPECT_EQ(cob->default_value->for_node(40), 0x480 + 40);
  const fd::EdsObject* entry = node.find(0x1A00, 1);
  ASSERT_NE(entry, nullptr);
  EXPECT_EQ(entry->access, fd::EdsAccess::kConst);
  EXPECT_EQ(node.find(0x1800, 3), nullptr);  // the TPDOs have no inhibit time or event timer
  EXPECT_NE(node.find(0x1800, 6), nullptr);
}

TEST(EdsLoader, NumberForms) {
  const auto value = [](const std::string& v, std::uint16_t type = 0x0007) {
    fd::Eds eds;
    std::string error;
    const std::string t = with("DataType=0x0006\nAccessType=rw\nDefaultValue=0",
                               "DataType=" + std::to_string(type) + "\nAccessType=rw\nDefaultValue=" + v);
    EXPECT_TRUE(fd::parse_eds(t, "fixture.eds", eds, error)) << error;
    const fd::EdsObject* o = eds.find(0x6040, 0);
    return o != nullptr && o->default_value ? o->default_value->for_node(3) : -999999;
  };
  EXPECT_EQ(value("0x1F"), 31);
  EXPECT_EQ(value("31"), 31);
  EXPECT_EQ(value("037"), 31);  // octal, as CiA 306 says
  EXPECT_EQ(value("$NODEID"), 3);
  EXPECT_EQ(value("$NODEID+0x200"), 0x203);
  EXPECT_EQ(value("0x200+$NODEID"), 0x203);
  EXPECT_EQ(value(" $nodeid + 0x200 "), 0x203);
  EXPECT_EQ(value("-128", 0x0002), -128);
  EXPECT_CONTAINS(error_of(with("DefaultValue=0\nPDOMapping=1", "DefaultValue=-129\nPDOMapping=1")),
                  "[6040] DefaultValue: '-129' does not fit UNSIGNED16");
  EXPECT_CONTAINS(error_of(with("DefaultValue=0\nPDOMapping=1", "DefaultValue=0x10000\nPDOMapping=1")),
                  "does not fit UNSIGNED16 [0, 65535]");
  EXPECT_CONTAINS(error_of(with("DefaultValue=0\nPDOMapping=1", "DefaultValue=089\nPDOMapping=1")), "not a number: '089'");
  EXPECT_CONTAINS(error_of(with("DefaultValue=0\nPDOMapping=1", "DefaultValue=$NODEID+$NODEID\nPDOMapping=1")),
                  "[6040] DefaultValue: not a number");
  EXPECT_CONTAINS(error_of(with("DefaultValue=0\nPDOMapping=1", "DefaultValue=99999999999999999999\nPDOMapping=1")),
                  "not a number");
}

TEST(EdsLoader, UnknownDataTypeNamesFileSectionKeyAndLine) {
  const std::string t = with("DataType=0x0006", "DataType=0x0099");
  EXPECT_EQ(error_of(t), "fixture.eds: [6040] DataType: unknown data type 0x0099 (line " +
                             std::to_string(line_of(t, "DataType=0x0099")) + ")");
}

TEST(EdsLoader, MalformedLines) {
  const std::string garbage = with("[6040]\n", "[6040]\ngarbage line\n");
  EXPECT_EQ(error_of(garbage), "fixture.eds: [6040]: expected key=value, got 'garbage line' (line " +
                                   std::to_string(line_of(garbage, "garbage")) + ")");
  const std::string header = with("[6040]\n", "[6040\n");
  EXPECT_EQ(error_of(header), "fixture.eds: line " + std::to_string(line_of(header, "[6040")) +
                                  ": malformed section header '[6040'");
  EXPECT_EQ(error_of("SupportedObjects=1\n" + kFixture), "fixture.eds: line 1: a key=value line before the first section: 'SupportedObjects=1'");
  EXPECT_CONTAINS(error_of(with("[6040]\n", "[6040]\n=5\n")), "[6040]: a key=value line without a key");
  EXPECT_CONTAINS(error_of(with("[6040]", "[Tools]\nA=1\n[6040]")), "fixture.eds: [Tools]: unknown section");
  EXPECT_CONTAINS(error_of(with("PDOMapping=1", "PDOMapping=1\nCompactSubObj=3")), "[6040] CompactSubObj: unknown key for a VAR");
}

TEST(EdsLoader, DuplicateSectionsAndKeys) {
  const std::string section = kFixture + "[1000]\nParameterName=again\n";
  EXPECT_CONTAINS(error_of(section), "duplicate section [1000] (first at line " + std::to_string(line_of(section, "[1000]")) + ")");
  const std::string key = with("AccessType=rw\nDefaultValue=0", "AccessType=rw\nAccessType=ro\nDefaultValue=0");
  EXPECT_EQ(error_of(key), "fixture.eds: [6040] AccessType: duplicate key (first at line " +
                               std::to_string(line_of(key, "AccessType=rw", "[6040]")) + ") (line " +
                               std::to_string(line_of(key, "AccessType=ro", "[6040]")) + ")");
  EXPECT_CONTAINS(error_of(with("[6040]", "[6040sub0]\nParameterName=x\n[6040]")), "[6040sub0]: a sub-object of [6040], which is a VAR");
}

TEST(EdsLoader, SubObjectsThatSubNumberCountsMustExist) {
  const std::string t = with("SubNumber=2\n[1018sub0]", "SubNumber=3\n[1018sub0]");
  EXPECT_EQ(error_of(t), "fixture.eds: [1018] SubNumber: SubNumber is 3 but 2 sub-object sections exist: [1018sub0], "
                         "[1018sub1] (line " + std::to_string(line_of(t, "SubNumber=3")) + ")");
  EXPECT_CONTAINS(error_of(with("[1018sub0]", "[1018sub2]")), "[1018] SubNumber: sub-object [1018sub0] (highest sub-index) is missing");
  EXPECT_CONTAINS(error_of(with("SubNumber=2\n[1018sub0]", "SubNumber=0\n[1018sub0]")), "[1018] SubNumber: 0 is out of range [1, 255]");
  EXPECT_CONTAINS(error_of(with("DefaultValue=1\n[1018sub1]", "DefaultValue=0\n[1018sub1]")),
                  "[1018sub0] DefaultValue: is 0 but the highest sub-index present is 1");
  EXPECT_CONTAINS(error_of(kFixture + "[2000sub1]\nParameterName=x\n"), "[2000sub1]: no object section [2000]");
  EXPECT_CONTAINS(error_of(with("ObjectType=0x9\nSubNumber=2\n[1800sub0]", "ObjectType=0x9\n[1800sub0]")),
                  "[1800] SubNumber: missing");
}

TEST(EdsLoader, ObjectLists) {
  EXPECT_CONTAINS(error_of(with("2=0x6040", "2=0x6041")), "[OptionalObjects] 2: object 0x6041 has no section [6041]");
  EXPECT_CONTAINS(error_of(with("SupportedObjects=2\n1=0x1800\n2=0x6040", "SupportedObjects=1\n1=0x1800")),
                  "[6040]: not listed in [MandatoryObjects], [OptionalObjects] or [ManufacturerObjects]");
  EXPECT_CONTAINS(error_of(with("SupportedObjects=2\n1=0x1800", "SupportedObjects=3\n1=0x1800")),
                  "[OptionalObjects] 3: missing (SupportedObjects is 3)");
  EXPECT_CONTAINS(error_of(with("; a comment\n[1000]", "[2000]\nParameterName=x\nDataType=7\nAccessType=ro\n[1000]")),
                  "[2000]: not listed in [MandatoryObjects], [OptionalObjects] or [ManufacturerObjects]");
  EXPECT_CONTAINS(error_of(with("2=0x6040", "2=0x6040\n7=0x1000")), "[OptionalObjects] 7: unexpected key (SupportedObjects is 2)");
  EXPECT_CONTAINS(error_of(with("2=0x6040", "2=0x1000")), "[OptionalObjects] 2: object 0x1000 is listed twice (also [MandatoryObjects] 1)");
  EXPECT_CONTAINS(error_of(with("SupportedObjects=3\n1=0x1000\n2=0x1001\n3=0x1018", "SupportedObjects=2\n1=0x1000\n2=0x1001")),
                  "[MandatoryObjects]: object 0x1018 is mandatory (CiA 306) but not listed here (line 7)");
  EXPECT_CONTAINS(error_of(with("[MandatoryObjects]\nSupportedObjects=3", "[Mandatory]\nSupportedObjects=3")), "[Mandatory]: unknown section");
}

TEST(EdsLoader, BadValuesNameTheirKey) {
  EXPECT_CONTAINS(error_of(with("AccessType=rw\nDefaultValue=0", "AccessType=rx\nDefaultValue=0")),
                  "[6040] AccessType: unknown access type 'rx' (ro, wo, rw, rwr, rww, const)");
  EXPECT_CONTAINS(error_of(with("ObjectType=0x7\nDataType", "ObjectType=0x2\nDataType")), "[6040] ObjectType: unsupported object type 0x2");
  EXPECT_CONTAINS(error_of(with("PDOMapping=1", "PDOMapping=2")), "[6040] PDOMapping: 2 is out of range [0, 1]");
  EXPECT_CONTAINS(error_of(with("ParameterName=Controlword\n", "")), "[6040] ParameterName: missing");
  EXPECT_CONTAINS(error_of(with("DataType=0x0006\n", "DataType=\n")), "[6040] DataType: empty value");
  EXPECT_CONTAINS(error_of(with("PDOMapping=1", "PDOMapping=1\nLowLimit=5\nHighLimit=4")), "[6040] HighLimit: below LowLimit");
  EXPECT_CONTAINS(error_of(with("VendorNumber=0x00000F1F", "VendorNumber=0x100000000")), "[DeviceInfo] VendorNumber: 4294967296 is out of range");
}

TEST(EdsLoader, FilesNameTheirPath) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("ff-eds-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "broken.eds").string();
  std::ofstream(path) << with("DataType=0x0006", "DataType=0x0099");
  fd::Eds eds;
  std::string error;
  EXPECT_FALSE(fd::load_eds(path, eds, error));
  EXPECT_CONTAINS(error, path + ": [6040] DataType: unknown data type 0x0099");
  EXPECT_FALSE(fd::load_eds((dir / "missing.eds").string(), eds, error));
  EXPECT_EQ(error, (dir / "missing.eds").string() + ": cannot open the file");
  std::filesystem::remove_all(dir);
}

}  // namespace
