#pragma once
// CiA 306 electronic data sheets (EDS): the object dictionary a CANopen node declares, read from its
// INI-like text. Host code; the firmware never reads an EDS (the bus checker turns what it needs
// into C++ tables, bus_check.hpp).
//
// What is read:
//   [FileInfo], [DeviceInfo], [DummyUsage], [Comments]: free key=value lines (kept, not checked);
//   [MandatoryObjects], [OptionalObjects], [ManufacturerObjects]: SupportedObjects=n and the keys
//     1..n, each the index of an object; every object section must be listed exactly once, every
//     listed object must have its section, 0x1000, 0x1001 and 0x1018 must be mandatory;
//   [XXXX] (XXXX the index in hex): ParameterName, ObjectType (0x7 VAR, the default; 0x8 ARRAY;
//     0x9 RECORD). A VAR has DataType, AccessType and optionally DefaultValue, PDOMapping (0/1),
//     LowLimit, HighLimit. An ARRAY or RECORD has SubNumber, the number of its [XXXXsubY]
//     sections (Y the sub-index in hex), each a VAR; sub-index 0 must exist, be UNSIGNED8, and
//     (except in a PDO mapping, where it counts the mapped entries) its default must be at least
//     the highest sub-index present.
// Numbers are decimal, hexadecimal (0x...) or octal (a leading 0), optionally with a sign;
// DefaultValue, LowLimit and HighLimit may add the node-id: "$NODEID+0x180" or "0x180+$NODEID".
// Values must fit the object's data type. Keys and section names are case-insensitive. Lines
// starting with ';' are comments. CompactSubObj and the other compact forms are not supported.
//
// Errors name the file, the section and the key, and the line:
//   "cia402_drive.eds: [6060] DataType: unknown data type 0x0099 (line 679)"
// Malformed lines, duplicate sections or keys, a sub-object that SubNumber counts but that has no
// section, bad numbers, values out of the data type's range: each is an error; the first one found
// is reported.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace ff::description {

enum class EdsAccess : std::uint8_t { kRo, kWo, kRw, kRwr, kRww, kConst };

// CiA 301 data types that the reader knows (DataType=0x....).
namespace eds_type {
inline constexpr std::uint16_t kBoolean = 0x0001;
inline constexpr std::uint16_t kInteger8 = 0x0002;
inline constexpr std::uint16_t kInteger16 = 0x0003;
inline constexpr std::uint16_t kInteger32 = 0x0004;
inline constexpr std::uint16_t kUnsigned8 = 0x0005;
inline constexpr std::uint16_t kUnsigned16 = 0x0006;
inline constexpr std::uint16_t kUnsigned32 = 0x0007;
inline constexpr std::uint16_t kReal32 = 0x0008;
inline constexpr std::uint16_t kVisibleString = 0x0009;
inline constexpr std::uint16_t kOctetString = 0x000A;
inline constexpr std::uint16_t kDomain = 0x000F;
inline constexpr std::uint16_t kInteger64 = 0x0015;
inline constexpr std::uint16_t kUnsigned64 = 0x001B;
}  // namespace eds_type

// A value as the EDS writes it: `value`, plus the node-id if `plus_node_id` ("$NODEID+...").
struct EdsValue {
  std::int64_t value = 0;
  bool plus_node_id = false;
  [[nodiscard]] std::int64_t for_node(std::uint8_t node_id) const { return value + (plus_node_id ? node_id : 0); }
};

// One addressable entry of the dictionary: a VAR at sub-index 0, or one sub-object of an ARRAY or
// RECORD.
struct EdsObject {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  std::string name;                // ParameterName (of the sub-object for a sub-object)
  std::uint8_t object_type = 0x7;  // of the object that holds the entry: 0x7, 0x8 or 0x9
  std::uint16_t data_type = 0;
  std::uint8_t size = 0;           // bytes; 0 for the variable-length types (strings, domain)
  EdsAccess access = EdsAccess::kRo;
  std::string default_text;        // DefaultValue as written (empty if absent)
  std::optional<EdsValue> default_value;  // parsed, for the integer and boolean types
  std::optional<EdsValue> low_limit;
  std::optional<EdsValue> high_limit;
  bool pdo_mapping = false;        // PDOMapping=1
  int line = 0;                    // of its section header
};

struct Eds {
  std::string source;  // the file (or the name given to parse_eds)
  std::string product_name;
  std::uint32_t vendor_number = 0;
  std::uint32_t product_number = 0;
  std::vector<EdsObject> objects;  // sorted by (index, sub)

  [[nodiscard]] const EdsObject* find(std::uint16_t index, std::uint8_t sub) const;
  // True if some entry has this index.
  [[nodiscard]] bool has_index(std::uint16_t index) const;
};

// SDO access: ro, const, rwr and rw can be read; wo, rww and rw (and rwr) can be written.
[[nodiscard]] bool eds_readable(EdsAccess a);
[[nodiscard]] bool eds_writable(EdsAccess a);
// PDOMapping=1 and the direction the access allows: a TPDO carries ro, const, rw and rwr entries,
// an RPDO wo, rw and rww entries.
[[nodiscard]] bool eds_tpdo_mappable(const EdsObject& o);
[[nodiscard]] bool eds_rpdo_mappable(const EdsObject& o);
// Size in bytes of a data type, 0 for the variable-length ones; nullopt if the reader does not
// know it.
[[nodiscard]] std::optional<std::uint8_t> eds_type_size(std::uint16_t data_type);
[[nodiscard]] const char* eds_type_name(std::uint16_t data_type);
[[nodiscard]] const char* to_string(EdsAccess a);

// Reads an EDS file. On failure returns false and `error` says what and where ("<path>: ...").
bool load_eds(const std::string& path, Eds& out, std::string& error);
// The same on text in memory; `source_name` stands for the file in the messages and in out.source.
bool parse_eds(const std::string& text, const std::string& source_name, Eds& out, std::string& error);

}  // namespace ff::description
