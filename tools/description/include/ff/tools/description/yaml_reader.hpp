#pragma once
// The YAML reading helpers the description loaders share (scenario, bus file, and the campaign
// file of tools/campaign): typed access to fields with errors that name the file, the field and
// the line. Host tools only. yaml-cpp throws; a loader catches LoadError and yaml-cpp's exceptions
// at its entry point.
#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <filesystem>

#include "ff/sim/faults/fault_spec.hpp"
#include "ff/tools/description/bus_layout.hpp"
#include "ff/tools/description/robot_description.hpp"

namespace ff::description::detail {

inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Thrown inside a loader only; its entry point turns it into the error message.
struct LoadError {
  std::string message;
};

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw LoadError{file_ + ": " + what};
  }

  static std::string join(const std::string& prefix, const std::string& key) {
    return prefix.empty() ? key : prefix + "." + key;
  }

  static std::string line_of(const YAML::Node& n) {
    const YAML::Mark m = n.Mark();
    return m.line >= 0 ? " (line " + std::to_string(m.line + 1) + ")" : std::string();
  }

  // A mapping with only the allowed keys.
  void expect_map(const YAML::Node& n, const std::string& field,
                  std::initializer_list<const char*> allowed) const {
    if (!n.IsMap()) fail("field '" + field + "' must be a mapping" + line_of(n));
    const std::set<std::string> ok(allowed.begin(), allowed.end());
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      if (ok.count(key) == 0) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail("unknown field '" + join(field, key) + "'" + line_of(kv.first) +
             " (expected one of: " + list + ")");
      }
    }
  }

  static bool present(const YAML::Node& n) { return n.IsDefined() && !n.IsNull(); }

  // A missing key gives an undefined node (never yaml-cpp's throwing "invalid" node).
  static YAML::Node child(const YAML::Node& n, const std::string& key) {
    if (!present(n) || !n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    return n[key];
  }

  YAML::Node need(const YAML::Node& parent, const std::string& prefix,
                  const std::string& key) const {
    YAML::Node n = child(parent, key);
    if (!present(n)) fail("missing field '" + join(prefix, key) + "'");
    return n;
  }

  double number(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail("field '" + field + "' must be a number" + line_of(n));
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail("field '" + field + "' must be a number, got '" + n.Scalar() + "'" + line_of(n));
    }
    if (!std::isfinite(v)) fail("field '" + field + "' must be finite" + line_of(n));
    return v;
  }

  std::string text(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) fail("field '" + field + "' must be a string" + line_of(n));
    return n.Scalar();
  }

  std::vector<double> list(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence()) fail("field '" + field + "' must be a list of numbers" + line_of(n));
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) {
      v.push_back(number(n[i], field + "[" + std::to_string(i) + "]"));
    }
    return v;
  }

  template <std::size_t K>
  std::array<double, K> fixed(const YAML::Node& n, const std::string& field) const {
    const std::vector<double> v = list(n, field);
    if (v.size() != K) {
      fail("field '" + field + "' has " + std::to_string(v.size()) + " values, expected " +
           std::to_string(K) + line_of(n));
    }
    std::array<double, K> a{};
    for (std::size_t i = 0; i < K; ++i) a[i] = v[i];
    return a;
  }

  // A list of K numbers, or one number meaning all K.
  template <std::size_t K>
  std::array<double, K> fixed_or_scalar(const YAML::Node& n, const std::string& field) const {
    if (n.IsScalar()) {
      std::array<double, K> a{};
      a.fill(number(n, field));
      return a;
    }
    return fixed<K>(n, field);
  }

  // One value per joint (a single number is used for every joint).
  std::vector<double> per_joint(const YAML::Node& n, const std::string& field,
                                const RobotDescription& robot) const {
    const std::size_t nj = robot.joints.size();
    if (n.IsScalar()) return std::vector<double>(nj, number(n, field));
    std::vector<double> v = list(n, field);
    if (v.size() != nj) {
      fail(field + " has " + std::to_string(v.size()) + " values but robot '" + robot.name +
           "' has " + std::to_string(nj) + " joints" + line_of(n));
    }
    return v;
  }

  // The one of two alternative keys of `n` that is given ("" for neither); both is an error.
  std::string either(const YAML::Node& n, const std::string& prefix, const std::string& a,
                     const std::string& b) const {
    const bool has_a = present(child(n, a));
    const bool has_b = present(child(n, b));
    if (has_a && has_b) {
      fail(prefix + ": give either '" + join(prefix, a) + "' or '" + join(prefix, b) + "', not both");
    }
    return has_a ? a : has_b ? b : std::string();
  }

  // The same, one of the two required.
  std::string need_either(const YAML::Node& n, const std::string& prefix, const std::string& a,
                          const std::string& b) const {
    const std::string key = either(n, prefix, a, b);
    if (key.empty()) fail("missing field '" + join(prefix, a) + "' (or '" + join(prefix, b) + "')");
    return key;
  }

  // `v` scaled to unit length; `zero` is the problem reported for a zero vector.
  template <std::size_t K>
  void normalize(std::array<double, K>& v, const std::string& zero) const {
    double squares = 0.0;
    for (const double c : v) squares += c * c;
    const double norm = std::sqrt(squares);
    if (!(norm > 1e-12)) fail(zero);
    for (double& c : v) c /= norm;
  }

  void positive(double v, const std::string& field) const {
    if (!(v > 0.0)) fail("field '" + field + "' is " + fmt(v) + ", must be > 0");
  }
  void non_negative(double v, const std::string& field) const {
    if (!(v >= 0.0)) fail("field '" + field + "' is " + fmt(v) + ", must be >= 0");
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

// One fault of a `faults:` list (`item` names it in errors, e.g. "faults[2]"), checked as the
// scenario loader checks it, except for its time against the run's duration. Defined in
// scenario_loader.cpp; throws LoadError.
sim::FaultSpec parse_fault_item(const Reader& rd, const YAML::Node& n, const std::string& item,
                                const RobotDescription& robot);

// Reads the YAML file at `path` into `doc`; false with `error` set ("<path>: cannot open the file",
// "<path>: is not valid YAML: ... (line N)") if it cannot.
inline bool load_yaml_file(const std::string& path, YAML::Node& doc, std::string& error) {
  try {
    doc = YAML::LoadFile(path);
    return true;
  } catch (const YAML::BadFile&) {
    error = path + ": cannot open the file";
  } catch (const YAML::ParserException& e) {
    error = path + ": is not valid YAML: " + e.msg + " (line " + std::to_string(e.mark.line + 1) + ")";
  }
  return false;
}

// A scenario's `bus:`: a mapping (the layout inline) or a string (a bus file's path, relative to
// `dir`). Fails through `rd`.
void load_bus_layout_node(const Reader& rd, const YAML::Node& n, int joints, const std::filesystem::path& dir,
                          BusLayout& out);

}  // namespace ff::description::detail
