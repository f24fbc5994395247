// The CiA 306 EDS reader (eds.hpp): the text is cut into sections of key=value entries first
// (malformed lines, duplicates), then the object lists and the object sections are read from them.
// Every error is thrown as EdsError inside and returned as a message by parse_eds().
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "ff/tools/description/eds.hpp"

namespace ff::description {
namespace {

struct EdsError {
  std::string message;
};

struct Entry {
  std::string key;  // as written
  std::string value;
  int line = 0;
};

struct Section {
  std::string name;  // as written, without the brackets
  int line = 0;
  std::vector<Entry> entries;
  std::map<std::string, std::size_t> by_key;  // lower-case key -> entries[i]
};

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; };
  while (!s.empty() && space(s.front())) s.remove_prefix(1);
  while (!s.empty() && space(s.back())) s.remove_suffix(1);
  return s;
}

// Text from the file, made safe to print: non-printable bytes become '?', long text is cut.
std::string quoted(std::string_view s) {
  std::string out = "'";
  for (std::size_t i = 0; i < s.size() && i < 40; ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7F) ? static_cast<char>(c) : '?';
  }
  return out + (s.size() > 40 ? "...'" : "'");
}

std::string hex(std::uint32_t v, int digits) {
  std::ostringstream o;
  o << "0x" << std::uppercase << std::hex;
  o.width(digits);
  o.fill('0');
  o << v;
  return o.str();
}

std::string section_name(std::uint16_t index) { return hex(index, 4).substr(2); }
std::string sub_section_name(std::uint16_t index, std::uint8_t sub) {
  std::ostringstream o;
  o << section_name(index) << "sub" << std::uppercase << std::hex << static_cast<unsigned>(sub);
  return o.str();
}

// Every error: "<source>: [section] key: what (line n)", the parts that apply.
class Failer {
 public:
  explicit Failer(std::string source) : source_(std::move(source)) {}
  [[noreturn]] void at(const std::string& section, const std::string& key, const std::string& what, int line) const {
    std::string m = source_ + ": ";
    if (!section.empty()) m += "[" + section + "]" + (key.empty() ? std::string(": ") : " " + key + ": ");
    else if (line > 0 && key.empty()) m += "line " + std::to_string(line) + ": ";
    m += what;
    if (line > 0 && !section.empty()) m += " (line " + std::to_string(line) + ")";
    throw EdsError{m};
  }
  [[noreturn]] void at(const Section& s, const std::string& what) const { at(s.name, "", what, s.line); }
  [[noreturn]] void at(const Section& s, const Entry& e, const std::string& what) const { at(s.name, e.key, what, e.line); }
  [[nodiscard]] const std::string& source() const { return source_; }

 private:
  std::string source_;
};

// ---------------------------------------------------------------- numbers

// Decimal, 0x hexadecimal or 0 octal, with an optional sign; false if it is none of them or does not
// fit an int64.
bool parse_integer(std::string_view s, std::int64_t& out) {
  s = trim(s);
  bool negative = false;
  if (!s.empty() && (s.front() == '+' || s.front() == '-')) {
    negative = s.front() == '-';
    s.remove_prefix(1);
  }
  unsigned base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  } else if (s.size() > 1 && s[0] == '0') {
    base = 8;
    s.remove_prefix(1);
  }
  if (s.empty()) return false;
  constexpr std::uint64_t kMax = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  std::uint64_t v = 0;
  for (const char c : s) {
    const int d = std::isdigit(static_cast<unsigned char>(c)) ? c - '0'
                  : std::isxdigit(static_cast<unsigned char>(c)) ? std::tolower(static_cast<unsigned char>(c)) - 'a' + 10
                                                                 : 99;
    if (d >= static_cast<int>(base)) return false;
    if (v > (kMax - static_cast<unsigned>(d)) / base) return false;
    v = v * base + static_cast<unsigned>(d);
  }
  out = negative ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
  return true;
}

// "n", "$NODEID", "$NODEID+n", "n+$NODEID" (spaces allowed around the parts).
bool parse_value(std::string_view text, EdsValue& out) {
  const std::string l = lower(text);
  const std::size_t at = l.find("$nodeid");
  if (at == std::string::npos) {
    out.plus_node_id = false;
    return parse_integer(text, out.value);
  }
  out.plus_node_id = true;
  std::string_view before = trim(std::string_view(text).substr(0, at));
  std::string_view after = trim(std::string_view(text).substr(at + 7));
  if (before.empty() && after.empty()) {
    out.value = 0;
    return true;
  }
  if (!before.empty() && !after.empty()) return false;
  if (before.empty()) {  // $NODEID+n
    if (after.front() != '+') return false;
    after.remove_prefix(1);
    return !trim(after).empty() && trim(after).front() != '+' && trim(after).front() != '-' &&
           parse_integer(after, out.value);
  }
  if (before.back() != '+') return false;  // n+$NODEID
  before.remove_suffix(1);
  return parse_integer(before, out.value);
}

struct TypeInfo {
  std::uint16_t code;
  const char* name;
  std::uint8_t size;  // bytes, 0: variable length
  char kind;          // 'i' signed, 'u' unsigned (and boolean), 'o' other (no integer value)
};

constexpr TypeInfo kTypes[] = {
    {0x0001, "BOOLEAN", 1, 'u'},         {0x0002, "INTEGER8", 1, 'i'},        {0x0003, "INTEGER16", 2, 'i'},
    {0x0004, "INTEGER32", 4, 'i'},       {0x0005, "UNSIGNED8", 1, 'u'},       {0x0006, "UNSIGNED16", 2, 'u'},
    {0x0007, "UNSIGNED32", 4, 'u'},      {0x0008, "REAL32", 4, 'o'},          {0x0009, "VISIBLE_STRING", 0, 'o'},
    {0x000A, "OCTET_STRING", 0, 'o'},    {0x000B, "UNICODE_STRING", 0, 'o'},  {0x000C, "TIME_OF_DAY", 6, 'o'},
    {0x000D, "TIME_DIFFERENCE", 6, 'o'}, {0x000F, "DOMAIN", 0, 'o'},          {0x0010, "INTEGER24", 3, 'i'},
    {0x0011, "REAL64", 8, 'o'},          {0x0012, "INTEGER40", 5, 'i'},       {0x0013, "INTEGER48", 6, 'i'},
    {0x0014, "INTEGER56", 7, 'i'},       {0x0015, "INTEGER64", 8, 'i'},       {0x0016, "UNSIGNED24", 3, 'u'},
    {0x0018, "UNSIGNED40", 5, 'u'},      {0x0019, "UNSIGNED48", 6, 'u'},      {0x001A, "UNSIGNED56", 7, 'u'},
    {0x001B, "UNSIGNED64", 8, 'u'},
};

const TypeInfo* type_info(std::uint16_t code) {
  for (const TypeInfo& t : kTypes)
    if (t.code == code) return &t;
  return nullptr;
}

// The range of an integer type (UNSIGNED64 is limited to what an int64 holds).
void type_range(const TypeInfo& t, std::int64_t& lo, std::int64_t& hi) {
  if (t.code == 0x0001) {
    lo = 0;
    hi = 1;
    return;
  }
  const unsigned bits = 8u * t.size;
  if (t.kind == 'i') {
    lo = bits >= 64 ? std::numeric_limits<std::int64_t>::min() : -(std::int64_t{1} << (bits - 1));
    hi = bits >= 64 ? std::numeric_limits<std::int64_t>::max() : (std::int64_t{1} << (bits - 1)) - 1;
  } else {
    lo = 0;
    hi = bits >= 64 ? std::numeric_limits<std::int64_t>::max() : (std::int64_t{1} << bits) - 1;
  }
}

// ---------------------------------------------------------------- sections

std::vector<Section> split_sections(const std::string& text, const Failer& fail) {
  std::vector<Section> sections;
  std::map<std::string, int> seen;  // lower-case name -> line
  std::istringstream in(text);
  std::string raw;
  for (int line = 1; std::getline(in, raw); ++line) {
    const std::string_view t = trim(raw);
    if (t.empty() || t.front() == ';') continue;
    if (t.front() == '[') {
      if (t.back() != ']' || t.size() < 3) fail.at("", "", "malformed section header " + quoted(t), line);
      const std::string name(trim(t.substr(1, t.size() - 2)));
      const auto [it, fresh] = seen.emplace(lower(name), line);
      if (!fresh)
        fail.at("", "", "duplicate section [" + name + "] (first at line " + std::to_string(it->second) + ")", line);
      sections.push_back(Section{name, line, {}, {}});
      continue;
    }
    if (sections.empty()) fail.at("", "", "a key=value line before the first section: " + quoted(t), line);
    Section& s = sections.back();
    const std::size_t eq = t.find('=');
    if (eq == std::string_view::npos) fail.at(s.name, "", "expected key=value, got " + quoted(t), line);
    const std::string key(trim(t.substr(0, eq)));
    if (key.empty()) fail.at(s.name, "", "a key=value line without a key: " + quoted(t), line);
    const auto [it, fresh] = s.by_key.emplace(lower(key), s.entries.size());
    if (!fresh)
      fail.at(s.name, key, "duplicate key (first at line " + std::to_string(s.entries[it->second].line) + ")", line);
    s.entries.push_back(Entry{key, std::string(trim(t.substr(eq + 1))), line});
  }
  return sections;
}

const Entry* find_key(const Section& s, const std::string& key_lower) {
  const auto it = s.by_key.find(key_lower);
  return it == s.by_key.end() ? nullptr : &s.entries[it->second];
}

const Entry& need_key(const Section& s, const std::string& key, const Failer& fail) {
  const Entry* e = find_key(s, lower(key));
  if (e == nullptr) fail.at(s.name, key, "missing", s.line);
  if (e->value.empty()) fail.at(s, *e, "empty value");
  return *e;
}

std::int64_t integer_key(const Section& s, const Entry& e, const Failer& fail, std::int64_t lo, std::int64_t hi) {
  std::int64_t v = 0;
  if (!parse_integer(e.value, v)) fail.at(s, e, "not a number: " + quoted(e.value));
  if (v < lo || v > hi)
    fail.at(s, e, std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

// A section that names an object: "XXXX" (sub = -1) or "XXXXsubY"; false for any other name.
bool object_section(const std::string& name, std::uint16_t& index, int& sub) {
  const auto all_hex = [](std::string_view s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
  };
  if (name.size() < 4 || !all_hex(std::string_view(name).substr(0, 4))) return false;
  index = static_cast<std::uint16_t>(std::stoul(name.substr(0, 4), nullptr, 16));
  if (name.size() == 4) {
    sub = -1;
    return true;
  }
  const std::string rest = lower(name.substr(4));
  if (rest.size() < 4 || rest.size() > 5 || rest.compare(0, 3, "sub") != 0 || !all_hex(rest.substr(3))) return false;
  sub = static_cast<int>(std::stoul(rest.substr(3), nullptr, 16));
  return true;
}


// ---------------------------------------------------------------- the object lists

constexpr const char* kLists[] = {"MandatoryObjects", "OptionalObjects", "ManufacturerObjects"};
constexpr const char* kInfoSections[] = {"fileinfo", "deviceinfo", "dummyusage", "comments"};

struct Sorted {
  std::map<std::uint16_t, const Section*> objects;                          // [XXXX]
  std::map<std::uint16_t, std::map<std::uint8_t, const Section*>> subs;     // [XXXXsubY]
  std::map<std::string, const Section*> named;                              // lower-case name
};

Sorted sort_sections(const std::vector<Section>& sections, const Failer& fail) {
  Sorted so;
  for (const Section& s : sections) {
    const std::string l = lower(s.name);
    const bool info = std::any_of(std::begin(kInfoSections), std::end(kInfoSections), [&](const char* n) { return l == n; });
    const bool list = std::any_of(std::begin(kLists), std::end(kLists), [&](const char* n) { return l == lower(n); });
    std::uint16_t index = 0;
    int sub = 0;
    if (info || list) {
      so.named[l] = &s;
    } else if (object_section(s.name, index, sub)) {
      if (sub < 0) so.objects[index] = &s;
      else so.subs[index][static_cast<std::uint8_t>(sub)] = &s;
    } else {
      fail.at(s, "unknown section (the compact forms CompactSubObj, [XXXXName] and [XXXXValue] are not supported)");
    }
  }
  return so;
}

// Index -> "[List] key" of every listed object, checked against the object sections.
std::map<std::uint16_t, std::string> read_lists(const Sorted& so, const Failer& fail) {
  std::map<std::uint16_t, std::string> listed;
  for (const char* list : kLists) {
    const auto it = so.named.find(lower(list));
    if (it == so.named.end()) {
      if (std::string(list) == "MandatoryObjects") fail.at(list, "", "missing section", 0);
      continue;
    }
    const Section& s = *it->second;
    const std::int64_t count = integer_key(s, need_key(s, "SupportedObjects", fail), fail, 0, 0xFFFF);
    const std::string counted = " (SupportedObjects is " + std::to_string(count) + ")";
    for (const Entry& e : s.entries) {
      if (lower(e.key) == "supportedobjects") continue;
      const bool digits = e.key.size() <= 5 && std::all_of(e.key.begin(), e.key.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
      if (!digits || e.key.front() == '0' || std::stol(e.key) > count) fail.at(s, e, "unexpected key" + counted);
    }
    for (std::int64_t k = 1; k <= count; ++k) {
      const Entry* e = find_key(s, std::to_string(k));
      if (e == nullptr) fail.at(s.name, std::to_string(k), "missing" + counted, s.line);
      const auto index = static_cast<std::uint16_t>(integer_key(s, *e, fail, 1, 0xFFFF));
      if (listed.count(index) != 0) fail.at(s, *e, "object " + hex(index, 4) + " is listed twice (also " + listed[index] + ")");
      if (so.objects.count(index) == 0) fail.at(s, *e, "object " + hex(index, 4) + " has no section [" + section_name(index) + "]");
      listed[index] = "[" + std::string(list) + "] " + e->key;
    }
  }
  for (const std::uint16_t mandatory : {std::uint16_t{0x1000}, std::uint16_t{0x1001}, std::uint16_t{0x1018}}) {
    const auto it = listed.find(mandatory);
    if (it == listed.end() || it->second.rfind("[MandatoryObjects]", 0) != 0)
      fail.at("MandatoryObjects", "", "object " + hex(mandatory, 4) + " is mandatory (CiA 306) but not listed here",
              so.named.count("mandatoryobjects") != 0 ? so.named.at("mandatoryobjects")->line : 0);
  }
  return listed;
}

// ---------------------------------------------------------------- objects

void check_keys(const Section& s, std::initializer_list<const char*> allowed, const char* what, const Failer& fail) {
  for (const Entry& e : s.entries) {
    const std::string l = lower(e.key);
    if (std::none_of(allowed.begin(), allowed.end(), [&](const char* a) { return l == lower(a); }))
      fail.at(s, e, std::string("unknown key for ") + what);
  }
}

void check_fits(const Section& s, const Entry& e, const EdsValue& v, const TypeInfo& t, const Failer& fail) {
  std::int64_t lo = 0;
  std::int64_t hi = 0;
  type_range(t, lo, hi);
  // With $NODEID the value must fit for every node-id 1..127.
  const std::int64_t first = v.plus_node_id ? v.value + 1 : v.value;
  const std::int64_t last = v.plus_node_id ? v.value + 127 : v.value;
  if (first < lo || last > hi)
    fail.at(s, e, quoted(e.value) + " does not fit " + t.name + " [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::optional<EdsValue> value_key(const Section& s, const char* key, const TypeInfo& t, const Failer& fail) {
  const Entry* e = find_key(s, lower(key));
  if (e == nullptr || e->value.empty() || t.kind == 'o') return std::nullopt;
  EdsValue v;
  if (!parse_value(e->value, v)) fail.at(s, *e, "not a number: " + quoted(e->value));
  check_fits(s, *e, v, t, fail);
  return v;
}

EdsAccess parse_access(const Section& s, const Failer& fail) {
  const Entry& e = need_key(s, "AccessType", fail);
  const std::string a = lower(e.value);
  if (a == "ro") return EdsAccess::kRo;
  if (a == "wo") return EdsAccess::kWo;
  if (a == "rw") return EdsAccess::kRw;
  if (a == "rwr") return EdsAccess::kRwr;
  if (a == "rww") return EdsAccess::kRww;
  if (a == "const") return EdsAccess::kConst;
  fail.at(s, e, "unknown access type " + quoted(e.value) + " (ro, wo, rw, rwr, rww, const)");
}

EdsObject read_var(const Section& s, std::uint16_t index, std::uint8_t sub, std::uint8_t object_type, const Failer& fail) {
  check_keys(s, {"ParameterName", "ObjectType", "DataType", "AccessType", "DefaultValue", "PDOMapping", "LowLimit",
                 "HighLimit", "ObjFlags", "Denotation", "ParameterValue"}, "a VAR", fail);
  EdsObject o;
  o.index = index;
  o.sub = sub;
  o.object_type = object_type;
  o.line = s.line;
  o.name = need_key(s, "ParameterName", fail).value;
  if (const Entry* t = find_key(s, "objecttype"); t != nullptr && integer_key(s, *t, fail, 0, 0xFF) != 0x7)
    fail.at(s, *t, "must be 0x7 (VAR) here");
  const Entry& dt = need_key(s, "DataType", fail);
  o.data_type = static_cast<std::uint16_t>(integer_key(s, dt, fail, 0, 0xFFFF));
  const TypeInfo* type = type_info(o.data_type);
  if (type == nullptr) fail.at(s, dt, "unknown data type " + hex(o.data_type, 4));
  o.size = type->size;
  o.access = parse_access(s, fail);
  if (const Entry* d = find_key(s, "defaultvalue"); d != nullptr) o.default_text = d->value;
  o.default_value = value_key(s, "DefaultValue", *type, fail);
  o.low_limit = value_key(s, "LowLimit", *type, fail);
  o.high_limit = value_key(s, "HighLimit", *type, fail);
  if (o.low_limit && o.high_limit && o.low_limit->plus_node_id == o.high_limit->plus_node_id &&
      o.low_limit->value > o.high_limit->value)
    fail.at(s, *find_key(s, "highlimit"), "below LowLimit");
  if (const Entry* p = find_key(s, "pdomapping"); p != nullptr) o.pdo_mapping = integer_key(s, *p, fail, 0, 1) == 1;
  return o;
}

// An ARRAY or RECORD: SubNumber sub-object sections, sub-index 0 among them.
void read_composite(const Section& s, std::uint16_t index, std::uint8_t type,
                    const std::map<std::uint8_t, const Section*>& subs, Eds& out, const Failer& fail) {
  check_keys(s, {"ParameterName", "ObjectType", "SubNumber", "ObjFlags", "Denotation"}, "an ARRAY or RECORD", fail);
  const Entry& n = need_key(s, "SubNumber", fail);
  const std::int64_t count = integer_key(s, n, fail, 1, 255);
  if (static_cast<std::size_t>(count) != subs.size()) {
    std::string present;
    for (const auto& [sub, sec] : subs) present += (present.empty() ? "" : ", ") + ("[" + sec->name + "]");
    fail.at(s, n, "SubNumber is " + std::to_string(count) + " but " + std::to_string(subs.size()) +
                      " sub-object sections exist" + (present.empty() ? std::string() : ": " + present));
  }
  if (subs.count(0) == 0) fail.at(s, n, "sub-object [" + sub_section_name(index, 0) + "] (highest sub-index) is missing");
  for (const auto& [sub, sec] : subs) out.objects.push_back(read_var(*sec, index, sub, type, fail));
  const EdsObject& sub0 = out.objects[out.objects.size() - subs.size()];
  const Section& s0 = *subs.at(0);
  if (sub0.data_type != eds_type::kUnsigned8) fail.at(s0, need_key(s0, "DataType", fail), "sub-index 0 must be UNSIGNED8");
  // Sub-index 0 is the highest sub-index supported, except in a PDO mapping, where it is the
  // number of entries mapped.
  const bool mapping = (index >= 0x1600 && index < 0x1800) || (index >= 0x1A00 && index < 0x1C00);
  const unsigned highest = subs.rbegin()->first;
  if (!mapping && sub0.default_value && !sub0.default_value->plus_node_id && sub0.default_value->value < highest)
    fail.at(s0, *find_key(s0, "defaultvalue"), "is " + std::to_string(sub0.default_value->value) +
                                                   " but the highest sub-index present is " + std::to_string(highest));
}

void read_object(const Section& s, std::uint16_t index, const Sorted& so, Eds& out, const Failer& fail) {
  need_key(s, "ParameterName", fail);
  std::uint8_t type = 0x7;
  if (const Entry* t = find_key(s, "objecttype"); t != nullptr) {
    type = static_cast<std::uint8_t>(integer_key(s, *t, fail, 0, 0xFF));
    if (type != 0x7 && type != 0x8 && type != 0x9)
      fail.at(s, *t, "unsupported object type " + hex(type, 1) + " (0x7 VAR, 0x8 ARRAY, 0x9 RECORD)");
  }
  const auto subs = so.subs.find(index);
  if (type == 0x7) {
    if (subs != so.subs.end())
      fail.at(*subs->second.begin()->second, "a sub-object of [" + s.name + "], which is a VAR (ObjectType 0x7)");
    out.objects.push_back(read_var(s, index, 0, type, fail));
    return;
  }
  static const std::map<std::uint8_t, const Section*> kNone;
  read_composite(s, index, type, subs == so.subs.end() ? kNone : subs->second, out, fail);
}

void read_device_info(const Sorted& so, Eds& out, const Failer& fail) {
  const auto it = so.named.find("deviceinfo");
  if (it == so.named.end()) return;
  const Section& s = *it->second;
  if (const Entry* e = find_key(s, "productname"); e != nullptr) out.product_name = e->value;
  if (const Entry* e = find_key(s, "vendornumber"); e != nullptr)
    out.vendor_number = static_cast<std::uint32_t>(integer_key(s, *e, fail, 0, 0xFFFFFFFF));
  if (const Entry* e = find_key(s, "productnumber"); e != nullptr)
    out.product_number = static_cast<std::uint32_t>(integer_key(s, *e, fail, 0, 0xFFFFFFFF));
}

void parse(const std::string& text, const Failer& fail, Eds& out) {
  const std::vector<Section> sections = split_sections(text, fail);
  const Sorted so = sort_sections(sections, fail);
  const std::map<std::uint16_t, std::string> listed = read_lists(so, fail);
  read_device_info(so, out, fail);
  for (const auto& [index, subs] : so.subs)
    if (so.objects.count(index) == 0)
      fail.at(*subs.begin()->second, "no object section [" + section_name(index) + "]");
  for (const auto& [index, s] : so.objects) {
    if (listed.count(index) == 0)
      fail.at(*s, "not listed in [MandatoryObjects], [OptionalObjects] or [ManufacturerObjects]");
    read_object(*s, index, so, out, fail);
  }
  std::sort(out.objects.begin(), out.objects.end(),
            [](const EdsObject& a, const EdsObject& b) { return a.index != b.index ? a.index < b.index : a.sub < b.sub; });
}

}  // namespace

const EdsObject* Eds::find(std::uint16_t index, std::uint8_t sub) const {
  const auto it = std::lower_bound(objects.begin(), objects.end(), std::pair{index, sub}, [](const EdsObject& o, auto key) {
    return o.index != key.first ? o.index < key.first : o.sub < key.second;
  });
  return it != objects.end() && it->index == index && it->sub == sub ? &*it : nullptr;
}

bool Eds::has_index(std::uint16_t index) const {
  return std::any_of(objects.begin(), objects.end(), [index](const EdsObject& o) { return o.index == index; });
}

bool eds_readable(EdsAccess a) { return a != EdsAccess::kWo; }
bool eds_writable(EdsAccess a) { return a == EdsAccess::kWo || a == EdsAccess::kRw || a == EdsAccess::kRwr || a == EdsAccess::kRww; }
bool eds_tpdo_mappable(const EdsObject& o) {
  return o.pdo_mapping && (o.access == EdsAccess::kRo || o.access == EdsAccess::kConst || o.access == EdsAccess::kRw ||
                           o.access == EdsAccess::kRwr);
}
bool eds_rpdo_mappable(const EdsObject& o) {
  return o.pdo_mapping && (o.access == EdsAccess::kWo || o.access == EdsAccess::kRw || o.access == EdsAccess::kRww);
}

std::optional<std::uint8_t> eds_type_size(std::uint16_t data_type) {
  const TypeInfo* t = type_info(data_type);
  return t == nullptr ? std::nullopt : std::optional<std::uint8_t>(t->size);
}

const char* eds_type_name(std::uint16_t data_type) {
  const TypeInfo* t = type_info(data_type);
  return t == nullptr ? "unknown" : t->name;
}

const char* to_string(EdsAccess a) {
  switch (a) {
    case EdsAccess::kRo: return "ro";
    case EdsAccess::kWo: return "wo";
    case EdsAccess::kRw: return "rw";
    case EdsAccess::kRwr: return "rwr";
    case EdsAccess::kRww: return "rww";
    case EdsAccess::kConst: return "const";
  }
  return "?";
}

bool parse_eds(const std::string& text, const std::string& source_name, Eds& out, std::string& error) {
  const Failer fail(source_name);
  try {
    Eds e;
    e.source = source_name;
    parse(text, fail, e);
    out = std::move(e);
    return true;
  } catch (const EdsError& e) {
    error = e.message;
  } catch (const std::exception& e) {
    error = source_name + ": " + e.what();
  }
  return false;
}

bool load_eds(const std::string& path, Eds& out, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = path + ": cannot open the file";
    return false;
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_eds(text.str(), path, out, error);
}

}  // namespace ff::description
