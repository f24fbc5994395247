// The CiA 306 EDS reader of tools/description (parse_eds, the text of load_eds): arbitrary bytes as
// an EDS file.
// Properties: parse_eds() returns true with a dictionary that satisfies every rule it documents
// (entries sorted and unique by index and sub-index, each of a known data type with that type's
// size, a known object type, every ARRAY or RECORD with its sub-index 0, every parsed value inside
// its data type's range, 0x1000, 0x1001 and 0x1018 present), or false with an error that names the
// source ("<name>: ..."); it never crashes, hangs or throws.
#include <cstdint>
#include <limits>
#include <string>

#include "ff/tools/description/eds.hpp"
#include "fuzz_common.hpp"

namespace d = ff::description;

namespace {

bool fits(const d::EdsValue& v, const d::EdsObject& o) {
  if (o.size == 0 || o.size > 8) return false;
  const bool is_signed = o.data_type == 0x2 || o.data_type == 0x3 || o.data_type == 0x4 || o.data_type == 0x10 ||
                         (o.data_type >= 0x12 && o.data_type <= 0x15);
  const unsigned bits = o.data_type == 0x1 ? 1u : 8u * o.size;
  const std::int64_t lo = is_signed ? (bits >= 64 ? std::numeric_limits<std::int64_t>::min() : -(std::int64_t{1} << (bits - 1))) : 0;
  const std::int64_t hi = bits >= 64 ? std::numeric_limits<std::int64_t>::max()
                                     : (std::int64_t{1} << (is_signed ? bits - 1 : bits)) - 1;
  return v.for_node(1) >= lo && v.for_node(127) <= hi;
}

void check(const d::Eds& eds) {
  FF_PROPERTY(eds.find(0x1000, 0) != nullptr && eds.find(0x1001, 0) != nullptr, "0x1000 or 0x1001 missing");
  FF_PROPERTY(eds.has_index(0x1018), "0x1018 missing");
  for (std::size_t i = 0; i < eds.objects.size(); ++i) {
    const d::EdsObject& o = eds.objects[i];
    const std::string what = ff::fuzz::hex(o.index) + ":" + std::to_string(o.sub);
    if (i > 0) {
      const d::EdsObject& p = eds.objects[i - 1];
      FF_PROPERTY(p.index < o.index || (p.index == o.index && p.sub < o.sub), "not sorted or not unique at " + what);
    }
    FF_PROPERTY(eds.find(o.index, o.sub) == &o, "find() does not return " + what);
    const auto size = d::eds_type_size(o.data_type);
    FF_PROPERTY(size.has_value() && *size == o.size, "size of " + what);
    FF_PROPERTY(o.object_type == 0x7 || o.object_type == 0x8 || o.object_type == 0x9, "object type of " + what);
    FF_PROPERTY(o.object_type != 0x7 || o.sub == 0, "a VAR at a sub-index: " + what);
    FF_PROPERTY(o.object_type == 0x7 || eds.find(o.index, 0) != nullptr, "no sub-index 0 for " + what);
    for (const auto* v : {&o.default_value, &o.low_limit, &o.high_limit})
      if (v->has_value()) FF_PROPERTY(fits(**v, o), "a value out of its type's range at " + what);
    FF_PROPERTY(!o.default_value || !o.default_text.empty(), "a default without its text at " + what);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  d::Eds eds;
  std::string error;
  if (d::parse_eds(text, "fuzz.eds", eds, error)) {
    FF_PROPERTY(eds.source == "fuzz.eds", "source '" + eds.source + "'");
    check(eds);
  } else {
    FF_PROPERTY(error.rfind("fuzz.eds: ", 0) == 0 && error.size() > 11, "the error does not name the file: '" + error + "'");
  }
  return 0;
}
