// load_scenario(): a YAML scenario file to a validated Scenario. yaml-cpp throws; everything is
// caught here and turned into "<file>: <field>: <problem>".
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <exception>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "ff/tools/description/scenario.hpp"
#include "ff/tools/description/yaml_reader.hpp"

namespace ff::description {
namespace {

using detail::fmt;
using detail::LoadError;
using detail::Reader;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr double kNoTorqueLimit = 1e9;

// Is a / b a whole number (to a relative 1e-9)? Gives the ratio.
bool whole_multiple(double a, double b, long& ratio) {
  const double r = a / b;
  const double n = std::round(r);
  // Beyond 2^53 a double has no fractional part to check (and past 9.2e18, or inf, `long` cannot
  // hold the ratio: the conversion would be undefined).
  if (!(n >= 1.0 && n <= 9007199254740992.0)) return false;
  ratio = static_cast<long>(n);
  return std::abs(r - n) <= 1e-9 * n;
}

// ---- faults: ----

// The keys each type uses beyond type, node, at, duration.
std::vector<std::string> fault_keys(sim::FaultType t) {
  using T = sim::FaultType;
  switch (t) {
    case T::kDropFrames: return {"rate", "burst", "seed"};
    case T::kCorruptPayload: return {"rate", "mask", "seed"};
    case T::kDelayFrames: return {"delay_cycles"};
    case T::kBabblingNode: return {"can_id", "frames_per_cycle"};
    case T::kDriveFault: return {"emcy_code"};
    default: return {};
  }
}

const std::vector<std::string> kAllFaultKeys = {"type", "node", "at", "duration", "rate", "burst",
                                                "delay_cycles", "mask", "can_id", "frames_per_cycle",
                                                "emcy_code", "seed"};

// A whole number (decimal, or hex with 0x), in [lo, hi].
long long fault_integer(const Reader& rd, const YAML::Node& n, const std::string& field, long long lo,
                        long long hi) {
  if (!n.IsScalar()) rd.fail(field + ": must be a whole number" + Reader::line_of(n));
  const std::string t = n.Scalar();
  const char* b = t.data();
  const char* e = t.data() + t.size();
  bool negative = false;
  if (b != e && (*b == '-' || *b == '+')) {
    negative = *b == '-';
    ++b;
  }
  int base = 10;
  if (e - b > 2 && b[0] == '0' && (b[1] == 'x' || b[1] == 'X')) {
    base = 16;
    b += 2;
  }
  unsigned long long v = 0;
  const auto [end, ec] = std::from_chars(b, e, v, base);
  if (b == e || ec != std::errc() || end != e)
    rd.fail(field + ": must be a whole number, got '" + t + "'" + Reader::line_of(n));
  const long long value = negative ? -static_cast<long long>(v) : static_cast<long long>(v);
  if ((!negative && v > static_cast<unsigned long long>(hi)) || value < lo || value > hi)
    rd.fail(field + ": is " + t + ", must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]" +
            Reader::line_of(n));
  return value;
}

double fault_number(const Reader& rd, const YAML::Node& n, const std::string& field) {
  double v = 0.0;
  bool ok = n.IsScalar();
  if (ok) {
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) rd.fail(field + ": must be a number" + (n.IsScalar() ? ", got '" + n.Scalar() + "'" : "") + Reader::line_of(n));
  if (!std::isfinite(v)) rd.fail(field + ": must be finite" + Reader::line_of(n));
  return v;
}

// The fault's type, from its `type` key: it says which other keys belong.
sim::FaultType fault_type(const Reader& rd, const YAML::Node& n, const std::string& item) {
  const YAML::Node tn = Reader::child(n, "type");
  if (!Reader::present(tn)) rd.fail(item + ".type: missing (one of: " + std::string(sim::fault_type_list()) + ")");
  if (!tn.IsScalar()) rd.fail(item + ".type: must be a string" + Reader::line_of(tn));
  sim::FaultType type{};
  if (!sim::parse_fault_type(tn.Scalar(), type))
    rd.fail(item + ".type: unknown fault type '" + tn.Scalar() + "' (one of: " + sim::fault_type_list() + ")" +
            Reader::line_of(tn));
  return type;
}

// Every key of the fault is a fault key, and one that this type uses.
void check_fault_keys(const Reader& rd, const YAML::Node& n, const std::string& item, sim::FaultType type) {
  const std::vector<std::string> own = fault_keys(type);
  for (const auto& kv : n) {
    const std::string key = kv.first.as<std::string>();
    const bool known = std::find(kAllFaultKeys.begin(), kAllFaultKeys.end(), key) != kAllFaultKeys.end();
    if (!known) {
      std::string keys;
      for (const std::string& k : kAllFaultKeys) keys += (keys.empty() ? "" : ", ") + k;
      rd.fail(item + "." + key + ": unknown key" + Reader::line_of(kv.first) + " (expected one of: " + keys + ")");
    }
    const bool common = key == "type" || key == "node" || key == "at" || key == "duration";
    if (!common && std::find(own.begin(), own.end(), key) == own.end())
      rd.fail(item + "." + key + ": not used by " + sim::to_string(type) + Reader::line_of(kv.first));
  }
}

// The fault's `node`: joint1..jointN, navigation or firmware.
void parse_fault_node(const Reader& rd, const YAML::Node& n, const std::string& item, const RobotDescription& robot,
                      sim::FaultSpec& f) {
  const std::size_t nj = robot.joints.size();
  const YAML::Node nn = Reader::child(n, "node");
  if (!Reader::present(nn))
    rd.fail(item + ".node: missing (joint1..joint" + std::to_string(nj) + ", navigation or firmware)");
  if (!nn.IsScalar()) rd.fail(item + ".node: must be a string" + Reader::line_of(nn));
  const std::string node = nn.Scalar();
  if (node == "navigation") {
    f.target = sim::FaultTarget::kNavigation;
  } else if (node == "firmware") {
    f.target = sim::FaultTarget::kFirmware;
  } else if (node.rfind("joint", 0) == 0 && node.size() > 5 &&
             node.find_first_not_of("0123456789", 5) == std::string::npos && node[5] != '0') {
    const unsigned long j = node.size() > 9 ? 0ul : std::stoul(node.substr(5));
    if (j < 1 || j > nj)
      rd.fail(item + ".node: '" + node + "' does not exist: robot '" + robot.name + "' has " + std::to_string(nj) +
              " joints (joint1..joint" + std::to_string(nj) + ")" + Reader::line_of(nn));
    f.target = sim::FaultTarget::kJoint;
    f.joint = static_cast<int>(j) - 1;
  } else {
    rd.fail(item + ".node: is '" + node + "', must be joint1..joint" + std::to_string(nj) +
            ", navigation or firmware" + Reader::line_of(nn));
  }
}

// An optional number of the fault: `out` is left as it is when the key is absent.
void fault_number_if(const Reader& rd, const YAML::Node& n, const std::string& item, const char* key, double& out) {
  const YAML::Node v = Reader::child(n, key);
  if (Reader::present(v)) out = fault_number(rd, v, item + "." + key);
}

// An optional whole number of the fault, in [lo, hi].
template <typename T>
void fault_integer_if(const Reader& rd, const YAML::Node& n, const std::string& item, const char* key, long long lo,
                      long long hi, T& out) {
  const YAML::Node v = Reader::child(n, key);
  if (Reader::present(v)) out = static_cast<T>(fault_integer(rd, v, item + "." + key, lo, hi));
}

// The fault's timing and its type's parameters.
void parse_fault_values(const Reader& rd, const YAML::Node& n, const std::string& item, sim::FaultSpec& f) {
  fault_number_if(rd, n, item, "at", f.at_s);
  fault_number_if(rd, n, item, "duration", f.duration_s);
  fault_number_if(rd, n, item, "rate", f.rate);
  fault_integer_if(rd, n, item, "burst", 0, 1000000, f.burst);
  fault_integer_if(rd, n, item, "delay_cycles", 1, 1000, f.delay_cycles);
  fault_integer_if(rd, n, item, "mask", 1, 0xFF, f.mask);
  fault_integer_if(rd, n, item, "can_id", 0, 0x7FF, f.can_id);
  fault_integer_if(rd, n, item, "frames_per_cycle", 1, 32, f.frames_per_cycle);
  fault_integer_if(rd, n, item, "emcy_code", 1, 0xFFFF, f.emcy_code);
  fault_integer_if(rd, n, item, "seed", 0, 0x7FFFFFFFFFFFFFFFll, f.seed);
}

}  // namespace

sim::FaultSpec detail::parse_fault_item(const Reader& rd, const YAML::Node& n, const std::string& item,
                                const RobotDescription& robot) {
  if (!n.IsMap()) rd.fail(item + ": must be a mapping (type, node, at, ...)" + Reader::line_of(n));
  sim::FaultSpec f;
  f.type = fault_type(rd, n, item);
  check_fault_keys(rd, n, item, f.type);
  parse_fault_node(rd, n, item, robot, f);
  parse_fault_values(rd, n, item, f);
  std::string key, problem;
  if (!sim::validate_fault(f, key, problem)) {
    const YAML::Node at = Reader::child(n, key);
    rd.fail(item + "." + key + ": " + problem + (Reader::present(at) ? Reader::line_of(at) : std::string()));
  }
  return f;
}

namespace {

void parse_faults(const Reader& rd, const YAML::Node& list, Scenario& s) {
  s.faults.clear();
  if (!Reader::present(list)) return;
  if (!list.IsSequence()) rd.fail("faults: must be a list of faults" + Reader::line_of(list));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item = "faults[" + std::to_string(i) + "]";
    const YAML::Node n = list[i];
    const sim::FaultSpec f = parse_fault_item(rd, n, item, s.robot);
    if (f.at_s >= s.duration)
      rd.fail(item + ".at: " + fmt(f.at_s) + " s is not before the end of the run (duration " + fmt(s.duration) +
              " s)" + Reader::line_of(n["at"]));
    s.faults.push_back(f);
  }
}

// ---- the other sections ----

// The robot's URDF, relative to the YAML file, with the end effector the scenario names.
void parse_robot(const Reader& rd, const YAML::Node& doc, const std::filesystem::path& yaml_path, Scenario& s) {
  const std::string robot_rel = rd.text(rd.need(doc, "", "robot"), "robot");
  std::string ee;
  if (Reader::present(doc["end_effector"])) ee = rd.text(doc["end_effector"], "end_effector");
  std::filesystem::path urdf = robot_rel;
  if (urdf.is_relative()) urdf = yaml_path.parent_path() / urdf;
  urdf = urdf.lexically_normal();
  std::string urdf_error;
  if (!load_urdf(urdf.string(), ee, s.robot, urdf_error)) {
    rd.fail("field 'robot': " + urdf_error);
  }
}

void degrees_to_radians(std::vector<double>& v) {
  for (double& x : v) x *= kDeg;
}

// initial: the base's pose and twist, the joint angles (q_deg or q_rad) and rates (dq or dq_deg).
void parse_initial(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  const YAML::Node n = rd.need(doc, "", "initial");
  rd.expect_map(n, "initial",
                {"base_position", "base_attitude_wxyz", "q_deg", "q_rad", "dq", "dq_deg",
                 "base_velocity", "base_angular_velocity"});
  InitialState& in = s.initial;
  if (Reader::present(n["base_position"])) {
    in.base_position = rd.fixed<3>(n["base_position"], "initial.base_position");
  }
  if (Reader::present(n["base_attitude_wxyz"])) {
    auto q = rd.fixed<4>(n["base_attitude_wxyz"], "initial.base_attitude_wxyz");
    rd.normalize(q, "field 'initial.base_attitude_wxyz' is a zero quaternion");
    in.base_attitude_wxyz = q;
  }
  const std::string q_key = rd.need_either(n, "initial", "q_deg", "q_rad");
  const std::string qf = "initial." + q_key;
  const YAML::Node qn = n[q_key];
  if (!qn.IsSequence())
    rd.fail("field '" + qf + "' must be a list of numbers" + Reader::line_of(qn));
  in.q = rd.per_joint(qn, qf, s.robot);
  if (q_key == "q_deg") degrees_to_radians(in.q);
  const std::string dq_key = rd.either(n, "initial", "dq", "dq_deg");
  if (dq_key.empty()) {
    in.dq.assign(s.robot.joints.size(), 0.0);
  } else {
    in.dq = rd.per_joint(n[dq_key], "initial." + dq_key, s.robot);
    if (dq_key == "dq_deg") degrees_to_radians(in.dq);
  }
  if (Reader::present(n["base_velocity"])) {
    in.base_velocity = rd.fixed<3>(n["base_velocity"], "initial.base_velocity");
  }
  if (Reader::present(n["base_angular_velocity"])) {
    in.base_angular_velocity =
        rd.fixed<3>(n["base_angular_velocity"], "initial.base_angular_velocity");
  }
}

// path.orientation slerp: a unit rotation axis and an angle (rotation_angle_deg or _rad).
void parse_path_rotation(const Reader& rd, const YAML::Node& n, PathSpec& p) {
  const YAML::Node axis = rd.need(n, "path", "rotation_axis");
  p.rotation_axis = rd.fixed<3>(axis, "path.rotation_axis");
  rd.normalize(p.rotation_axis, "field 'path.rotation_axis' is a zero vector");
  const std::string angle_key = rd.need_either(n, "path", "rotation_angle_deg", "rotation_angle_rad");
  p.rotation_angle = angle_key == "rotation_angle_deg"
                         ? rd.number(n["rotation_angle_deg"], "path.rotation_angle_deg") * kDeg
                         : rd.number(n["rotation_angle_rad"], "path.rotation_angle_rad");
}

void parse_path(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  if (!Reader::present(doc["path"]) && Reader::present(doc["commands"])) {
    // No path: command 0 holds the initial pose (a zero displacement) and ends at once (t_f = 1 ms),
    // so that a goto at 0 starts with the first frame it can be checked in.
    s.path = PathSpec{};
    s.path.duration = 1e-3;
    return;
  }
  const YAML::Node n = rd.need(doc, "", "path");
  rd.expect_map(n, "path",
                {"displacement", "duration", "orientation", "rotation_axis", "rotation_angle_deg",
                 "rotation_angle_rad"});
  PathSpec& p = s.path;
  p.displacement = rd.fixed<3>(rd.need(n, "path", "displacement"), "path.displacement");
  p.duration = rd.number(rd.need(n, "path", "duration"), "path.duration");
  rd.positive(p.duration, "path.duration");
  p.orientation = "hold";
  if (Reader::present(n["orientation"]))
    p.orientation = rd.text(n["orientation"], "path.orientation");
  if (p.orientation == "hold") {
    p.rotation_angle = 0.0;
  } else if (p.orientation == "slerp") {
    parse_path_rotation(rd, n, p);
  } else {
    rd.fail("field 'path.orientation' is '" + p.orientation + "', must be 'hold' or 'slerp'" +
            Reader::line_of(n["orientation"]));
  }
}

// gains.task_rows: a list of distinct row names, optional (default all six).
std::uint8_t parse_task_rows(const Reader& rd, const YAML::Node& n) {
  static constexpr std::array<const char*, 6> kRows{"vx", "vy", "vz", "wx", "wy", "wz"};
  if (!n.IsSequence() || n.size() == 0)
    rd.fail("field 'gains.task_rows' must be a non-empty list of vx, vy, vz, wx, wy, wz" + Reader::line_of(n));
  std::uint8_t rows = 0;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string name = rd.text(n[i], "gains.task_rows[" + std::to_string(i) + "]");
    std::size_t r = 0;
    while (r < kRows.size() && name != kRows[r]) ++r;
    if (r == kRows.size())
      rd.fail("field 'gains.task_rows[" + std::to_string(i) + "]' is '" + name +
              "', must be one of vx, vy, vz, wx, wy, wz" + Reader::line_of(n[i]));
    const auto bit = static_cast<std::uint8_t>(1U << r);
    if ((rows & bit) != 0)
      rd.fail("field 'gains.task_rows' names '" + name + "' twice" + Reader::line_of(n[i]));
    rows = static_cast<std::uint8_t>(rows | bit);
  }
  return rows;
}

// gains.null_space: optional. form and damping required; reaction only with the projected form.
void parse_null_space(const Reader& rd, const YAML::Node& n, Scenario& s) {
  rd.expect_map(n, "gains.null_space", {"form", "damping", "singular_eigenvalue", "reaction"});
  NullSpaceSpec& ns = s.gains.null_space;
  ns.form = rd.text(rd.need(n, "gains.null_space", "form"), "gains.null_space.form");
  if (ns.form != "joint_damping" && ns.form != "projected")
    rd.fail("field 'gains.null_space.form' is '" + ns.form + "', must be 'joint_damping' or 'projected'" +
            Reader::line_of(n["form"]));
  ns.damping = rd.per_joint(rd.need(n, "gains.null_space", "damping"), "gains.null_space.damping", s.robot);
  for (std::size_t i = 0; i < ns.damping.size(); ++i)
    rd.non_negative(ns.damping[i], "gains.null_space.damping[" + std::to_string(i) + "]");
  if (Reader::present(n["singular_eigenvalue"])) {
    ns.singular_eigenvalue = rd.number(n["singular_eigenvalue"], "gains.null_space.singular_eigenvalue");
    rd.positive(ns.singular_eigenvalue, "gains.null_space.singular_eigenvalue");
  }
  const YAML::Node r = n["reaction"];
  if (!Reader::present(r)) return;
  if (ns.form != "projected")
    rd.fail("field 'gains.null_space.reaction' needs form 'projected', not '" + ns.form + "'" + Reader::line_of(r));
  rd.expect_map(r, "gains.null_space.reaction", {"attitude_gain", "damping"});
  ns.reaction = true;
  if (Reader::present(r["attitude_gain"])) {
    ns.attitude_gain = rd.number(r["attitude_gain"], "gains.null_space.reaction.attitude_gain");
    rd.non_negative(ns.attitude_gain, "gains.null_space.reaction.attitude_gain");
  }
  if (Reader::present(r["damping"])) {
    ns.reaction_damping = rd.number(r["damping"], "gains.null_space.reaction.damping");
    rd.positive(ns.reaction_damping, "gains.null_space.reaction.damping");
  }
}

// gains: all required but task_rows and null_space
void parse_gains(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  const YAML::Node n = rd.need(doc, "", "gains");
  rd.expect_map(n, "gains",
                {"kp", "ko", "k_lv", "k_av", "alpha_l", "alpha_a", "beta_l", "beta_a", "task_rows", "null_space"});
  GainSpec& g = s.gains;
  g.kp = rd.number(rd.need(n, "gains", "kp"), "gains.kp");
  g.ko = rd.number(rd.need(n, "gains", "ko"), "gains.ko");
  rd.positive(g.kp, "gains.kp");
  rd.positive(g.ko, "gains.ko");
  g.k_lv = rd.fixed_or_scalar<3>(rd.need(n, "gains", "k_lv"), "gains.k_lv");
  g.k_av = rd.fixed_or_scalar<3>(rd.need(n, "gains", "k_av"), "gains.k_av");
  for (std::size_t i = 0; i < 3; ++i) {
    rd.positive(g.k_lv[i], "gains.k_lv[" + std::to_string(i) + "]");
    rd.positive(g.k_av[i], "gains.k_av[" + std::to_string(i) + "]");
  }
  g.alpha_l = rd.number(rd.need(n, "gains", "alpha_l"), "gains.alpha_l");
  g.alpha_a = rd.number(rd.need(n, "gains", "alpha_a"), "gains.alpha_a");
  rd.non_negative(g.alpha_l, "gains.alpha_l");
  rd.non_negative(g.alpha_a, "gains.alpha_a");
  g.beta_l = rd.number(rd.need(n, "gains", "beta_l"), "gains.beta_l");
  g.beta_a = rd.number(rd.need(n, "gains", "beta_a"), "gains.beta_a");
  for (const auto& [v, f] :
       {std::pair{g.beta_l, "gains.beta_l"}, std::pair{g.beta_a, "gains.beta_a"}}) {
    if (!(v >= 0.0 && v <= 1.0))
      rd.fail("field '" + std::string(f) + "' is " + fmt(v) + ", must be in [0, 1]");
  }
  if (Reader::present(n["task_rows"])) g.task_rows = parse_task_rows(rd, n["task_rows"]);
  if (Reader::present(n["null_space"])) parse_null_space(rd, n["null_space"], s);
}

// rates: optional, defaults T = 0.01, T1 = 0.001, physics_dt = 1e-4
void parse_rates(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  RateSpec& r = s.rates;
  r = RateSpec{};
  const YAML::Node n = doc["rates"];
  if (Reader::present(n)) {
    rd.expect_map(n, "rates", {"outer_period", "inner_period", "physics_dt"});
    if (Reader::present(n["outer_period"]))
      r.outer_period = rd.number(n["outer_period"], "rates.outer_period");
    if (Reader::present(n["inner_period"]))
      r.inner_period = rd.number(n["inner_period"], "rates.inner_period");
    if (Reader::present(n["physics_dt"]))
      r.physics_dt = rd.number(n["physics_dt"], "rates.physics_dt");
  }
  rd.positive(r.outer_period, "rates.outer_period");
  rd.positive(r.inner_period, "rates.inner_period");
  rd.positive(r.physics_dt, "rates.physics_dt");
  long ratio = 0;
  if (!whole_multiple(r.outer_period, r.inner_period, ratio)) {
    rd.fail("field 'rates.outer_period' (" + fmt(r.outer_period) +
            " s) must be a whole multiple of 'rates.inner_period' (" + fmt(r.inner_period) +
            " s)");
  }
  if (!whole_multiple(r.inner_period, r.physics_dt, ratio)) {
    rd.fail("field 'rates.inner_period' (" + fmt(r.inner_period) +
            " s) must be a whole multiple of 'rates.physics_dt' (" + fmt(r.physics_dt) + " s)");
  }
}

// drives.pi_kp and drives.pi_ki: required with the PI velocity drive.
void parse_drive_pi_gains(const Reader& rd, const YAML::Node& n, const RobotDescription& robot,
                          DriveSpec& d) {
  const YAML::Node kp = Reader::child(n, "pi_kp");
  const YAML::Node ki = Reader::child(n, "pi_ki");
  const bool need_pi = d.velocity_drive == VelocityDrive::kPi;
  if (Reader::present(kp)) {
    d.pi_kp = rd.per_joint(kp, "drives.pi_kp", robot);
  } else if (need_pi) {
    rd.fail("missing field 'drives.pi_kp' (required with drives.velocity_drive: pi)");
  }
  if (Reader::present(ki)) {
    d.pi_ki = rd.per_joint(ki, "drives.pi_ki", robot);
  } else if (need_pi) {
    rd.fail("missing field 'drives.pi_ki' (required with drives.velocity_drive: pi)");
  }
  for (std::size_t i = 0; i < d.pi_kp.size(); ++i)
    rd.positive(d.pi_kp[i], "drives.pi_kp[" + std::to_string(i) + "]");
  for (std::size_t i = 0; i < d.pi_ki.size(); ++i)
    rd.non_negative(d.pi_ki[i], "drives.pi_ki[" + std::to_string(i) + "]");
}

// drives.friction_viscous, drives.friction_coulomb (per joint, >= 0) and
// drives.friction_velocity_scale (> 0): optional.
void parse_drive_friction(const Reader& rd, const YAML::Node& n, const RobotDescription& robot, DriveSpec& d) {
  for (const auto& [key, out] : {std::pair{"friction_viscous", &d.friction_viscous},
                                 std::pair{"friction_coulomb", &d.friction_coulomb}}) {
    const YAML::Node v = Reader::child(n, key);
    if (!Reader::present(v)) continue;
    const std::string field = std::string("drives.") + key;
    *out = rd.per_joint(v, field, robot);
    for (std::size_t i = 0; i < out->size(); ++i) rd.non_negative((*out)[i], field + "[" + std::to_string(i) + "]");
  }
  const YAML::Node vs = Reader::child(n, "friction_velocity_scale");
  if (Reader::present(vs)) {
    d.friction_velocity_scale = rd.number(vs, "drives.friction_velocity_scale");
    rd.positive(d.friction_velocity_scale, "drives.friction_velocity_scale");
  }
}

// drives: optional
void parse_drives(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  DriveSpec& d = s.drives;
  d = DriveSpec{};
  const YAML::Node n = doc["drives"];
  if (Reader::present(n)) {
    rd.expect_map(n, "drives",
                  {"velocity_drive", "torque_limit", "pi_kp", "pi_ki", "friction_viscous", "friction_coulomb",
                   "friction_velocity_scale"});
  }
  const YAML::Node vd = Reader::child(n, "velocity_drive");
  if (Reader::present(vd)) {
    const std::string v = rd.text(vd, "drives.velocity_drive");
    if (!parse_velocity_drive(v, d.velocity_drive)) {
      rd.fail("field 'drives.velocity_drive' is '" + v + "', must be 'ideal' or 'pi'" +
              Reader::line_of(vd));
    }
  }
  const YAML::Node tl = Reader::child(n, "torque_limit");
  if (Reader::present(tl)) {
    d.torque_limit = rd.per_joint(tl, "drives.torque_limit", s.robot);
  } else {  // the URDF's effort limits where given, else no limit
    d.torque_limit.clear();
    for (const Joint& j : s.robot.joints) {
      d.torque_limit.push_back(j.effort_limit > 0.0 ? j.effort_limit : kNoTorqueLimit);
    }
  }
  for (std::size_t i = 0; i < d.torque_limit.size(); ++i) {
    rd.positive(d.torque_limit[i], "drives.torque_limit[" + std::to_string(i) + "]");
  }
  parse_drive_pi_gains(rd, n, s.robot, d);
  parse_drive_friction(rd, n, s.robot, d);
}

// The integer seeds of the dispersions: 0 .. 2^63 - 1 (decimal or hex).
std::uint64_t seed_value(const Reader& rd, const YAML::Node& n, const std::string& field) {
  return static_cast<std::uint64_t>(fault_integer(rd, n, field, 0, 0x7FFFFFFFFFFFFFFFll));
}

// navigation: optional, the navigation node's error model.
void parse_navigation(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  NavigationErrorSpec& e = s.navigation;
  e = NavigationErrorSpec{};
  const YAML::Node n = Reader::child(doc, "navigation");
  if (!Reader::present(n)) return;
  rd.expect_map(n, "navigation",
                {"position_bias", "attitude_bias", "velocity_bias", "angular_velocity_bias", "position_noise_density",
                 "attitude_noise_density", "velocity_noise_density", "angular_velocity_noise_density", "seed"});
  for (const auto& [key, out] :
       {std::pair{"position_bias", &e.position_bias}, std::pair{"attitude_bias", &e.attitude_bias},
        std::pair{"velocity_bias", &e.velocity_bias}, std::pair{"angular_velocity_bias", &e.angular_velocity_bias}}) {
    const YAML::Node v = Reader::child(n, key);
    if (Reader::present(v)) *out = rd.fixed<3>(v, std::string("navigation.") + key);
  }
  for (const auto& [key, out] :
       {std::pair{"position_noise_density", &e.position_noise_density},
        std::pair{"attitude_noise_density", &e.attitude_noise_density},
        std::pair{"velocity_noise_density", &e.velocity_noise_density},
        std::pair{"angular_velocity_noise_density", &e.angular_velocity_noise_density}}) {
    const YAML::Node v = Reader::child(n, key);
    if (!Reader::present(v)) continue;
    const std::string field = std::string("navigation.") + key;
    *out = rd.number(v, field);
    rd.non_negative(*out, field);
  }
  const YAML::Node seed = Reader::child(n, "seed");
  if (Reader::present(seed)) e.seed = seed_value(rd, seed, "navigation.seed");
}

// bus_jitter_us, bus_jitter_seed: optional, the virtual buses' frame jitter.
void parse_bus_jitter(const Reader& rd, const YAML::Node& doc, Scenario& s) {
  s.bus_jitter_s = 0.0;
  s.bus_jitter_seed = 0;
  const YAML::Node j = Reader::child(doc, "bus_jitter_us");
  if (Reader::present(j)) {
    const double us = rd.number(j, "bus_jitter_us");
    const double max_us = s.rates.inner_period * 1e6;
    if (!(us >= 0.0 && us <= max_us))
      rd.fail("field 'bus_jitter_us' is " + fmt(us) + ", must be in [0, " + fmt(max_us) + "] (rates.inner_period)" +
              Reader::line_of(j));
    s.bus_jitter_s = us * 1e-6;
  }
  const YAML::Node seed = Reader::child(doc, "bus_jitter_seed");
  if (Reader::present(seed)) s.bus_jitter_seed = seed_value(rd, seed, "bus_jitter_seed");
}

// `bus:`, or the default layout; its SYNC period and outer ratio must be the scenario's rates.
void parse_bus(const Reader& rd, const YAML::Node& doc, const std::filesystem::path& yaml_path, Scenario& s) {
  const int joints = static_cast<int>(s.robot.joints.size());
  long ratio = 0;
  whole_multiple(s.rates.outer_period, s.rates.inner_period, ratio);
  const YAML::Node n = Reader::child(doc, "bus");
  if (!Reader::present(n)) {
    s.bus = default_bus_layout(joints, s.rates.inner_period, static_cast<int>(ratio));
    s.bus.source = rd.file() + " (no bus: the default layout, one classic 1 Mbit/s bus)";
    return;
  }
  detail::load_bus_layout_node(rd, n, joints, yaml_path.parent_path(), s.bus);
  if (std::abs(s.bus.sync_period_s - s.rates.inner_period) > 1e-12)
    rd.fail("bus: the layout's sync_period " + fmt(s.bus.sync_period_s) + " s differs from rates.inner_period " +
            fmt(s.rates.inner_period) + " s");
  if (s.bus.outer_ratio != ratio)
    rd.fail("bus: the layout's outer_ratio " + std::to_string(s.bus.outer_ratio) +
            " differs from rates.outer_period / rates.inner_period = " + std::to_string(ratio));
}

// goto's orientation: keep, a quaternion (absolute) or an axis and an angle (relative).
void parse_goto_orientation(const Reader& rd, const YAML::Node& n, const std::string& field, TimedCommandSpec& c) {
  c.keep_orientation = true;
  const YAML::Node o = n["orientation"];
  if (!Reader::present(o) || (o.IsScalar() && o.Scalar() == "keep")) return;
  c.keep_orientation = false;
  if (!c.relative) {
    if (!o.IsSequence())
      rd.fail("field '" + field + ".orientation' must be 'keep' or a quaternion [w, x, y, z]" + Reader::line_of(o));
    c.orientation_wxyz = rd.fixed<4>(o, field + ".orientation");
    rd.normalize(c.orientation_wxyz, "field '" + field + ".orientation' is a zero quaternion");
    return;
  }
  if (!o.IsMap())
    rd.fail("field '" + field + ".orientation' must be 'keep' or {axis: [x, y, z], angle_deg: a}" + Reader::line_of(o));
  rd.expect_map(o, field + ".orientation", {"axis", "angle_deg", "angle_rad"});
  c.rotation_axis = rd.fixed<3>(rd.need(o, field + ".orientation", "axis"), field + ".orientation.axis");
  rd.normalize(c.rotation_axis, "field '" + field + ".orientation.axis' is a zero vector");
  const std::string key = rd.need_either(o, field + ".orientation", "angle_deg", "angle_rad");
  c.rotation_angle = key == "angle_deg" ? rd.number(o["angle_deg"], field + ".orientation.angle_deg") * kDeg
                                        : rd.number(o["angle_rad"], field + ".orientation.angle_rad");
}

void parse_commands(const Reader& rd, const YAML::Node& list, Scenario& s) {
  if (!Reader::present(list)) return;
  if (!list.IsSequence()) rd.fail("field 'commands' must be a list" + Reader::line_of(list));
  static const char* const kNames[] = {"goto", "hold", "stop", "acknowledge", "recover", "abort"};
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string field = "commands[" + std::to_string(i) + "]";
    const YAML::Node n = list[i];
    TimedCommandSpec c;
    c.command = rd.text(rd.need(n, field, "command"), field + ".command");
    const bool known = std::any_of(std::begin(kNames), std::end(kNames), [&](const char* k) { return c.command == k; });
    if (!known)
      rd.fail("field '" + field + ".command' is '" + c.command +
              "', must be one of goto, hold, stop, acknowledge, recover, abort" + Reader::line_of(n["command"]));
    if (c.command == "goto")
      rd.expect_map(n, field, {"at", "command", "position", "duration", "frame", "orientation"});
    else
      rd.expect_map(n, field, {"at", "command"});
    c.at = rd.number(rd.need(n, field, "at"), field + ".at");
    if (c.at < 0.0 || c.at >= s.duration)
      rd.fail("field '" + field + ".at' is " + std::to_string(c.at) + ", must be in [0, duration = " +
              std::to_string(s.duration) + ")" + Reader::line_of(n["at"]));
    if (!s.commands.empty() && c.at < s.commands.back().at)
      rd.fail("field '" + field + ".at' is before the item before it: the timeline must be in time order" +
              Reader::line_of(n["at"]));
    if (c.command == "goto") {
      if (Reader::present(n["frame"])) {
        const std::string f = rd.text(n["frame"], field + ".frame");
        if (f != "absolute" && f != "relative")
          rd.fail("field '" + field + ".frame' is '" + f + "', must be 'absolute' or 'relative'" + Reader::line_of(n["frame"]));
        c.relative = f == "relative";
      }
      c.position = rd.fixed<3>(rd.need(n, field, "position"), field + ".position");
      c.duration = rd.number(rd.need(n, field, "duration"), field + ".duration");
      rd.positive(c.duration, field + ".duration");
      parse_goto_orientation(rd, n, field, c);
    }
    s.commands.push_back(c);
  }
}

void parse(const Reader& rd, const YAML::Node& doc, const std::filesystem::path& yaml_path,
           Scenario& s) {
  if (!doc.IsMap()) rd.fail("is not a scenario: the top level must be a YAML mapping");
  rd.expect_map(doc, "",
                {"name", "robot", "end_effector", "initial", "path", "gains", "rates", "mode",
                 "drives", "duration", "faults", "bus", "commands", "navigation", "bus_jitter_us",
                 "bus_jitter_seed"});
  s.name = rd.text(rd.need(doc, "", "name"), "name");
  parse_robot(rd, doc, yaml_path, s);
  parse_initial(rd, doc, s);
  parse_path(rd, doc, s);
  parse_gains(rd, doc, s);
  parse_rates(rd, doc, s);
  const std::string m = rd.text(rd.need(doc, "", "mode"), "mode");
  if (!parse_mode(m, s.mode)) {
    rd.fail("field 'mode' is '" + m + "', must be 'torque' or 'velocity'" +
            Reader::line_of(doc["mode"]));
  }
  parse_drives(rd, doc, s);
  s.duration = rd.number(rd.need(doc, "", "duration"), "duration");
  rd.positive(s.duration, "duration");
  parse_faults(rd, doc["faults"], s);
  parse_commands(rd, doc["commands"], s);
  parse_bus(rd, doc, yaml_path, s);
  parse_navigation(rd, doc, s);
  parse_bus_jitter(rd, doc, s);
}

}  // namespace

bool parse_mode(const std::string& text, Mode& out) {
  if (text == "torque") {
    out = Mode::kTorque;
  } else if (text == "velocity") {
    out = Mode::kVelocity;
  } else {
    return false;
  }
  return true;
}

bool parse_velocity_drive(const std::string& text, VelocityDrive& out) {
  if (text == "ideal") {
    out = VelocityDrive::kIdeal;
  } else if (text == "pi") {
    out = VelocityDrive::kPi;
  } else {
    return false;
  }
  return true;
}

const char* to_string(Mode mode) { return mode == Mode::kTorque ? "torque" : "velocity"; }

const char* to_string(VelocityDrive drive) {
  return drive == VelocityDrive::kIdeal ? "ideal" : "pi";
}

const char* NavigationErrorSpec::first_active_field() const {
  const auto nonzero = [](const std::array<double, 3>& a) { return a[0] != 0.0 || a[1] != 0.0 || a[2] != 0.0; };
  if (nonzero(position_bias)) return "navigation.position_bias";
  if (nonzero(attitude_bias)) return "navigation.attitude_bias";
  if (nonzero(velocity_bias)) return "navigation.velocity_bias";
  if (nonzero(angular_velocity_bias)) return "navigation.angular_velocity_bias";
  if (position_noise_density != 0.0) return "navigation.position_noise_density";
  if (attitude_noise_density != 0.0) return "navigation.attitude_noise_density";
  if (velocity_noise_density != 0.0) return "navigation.velocity_noise_density";
  if (angular_velocity_noise_density != 0.0) return "navigation.angular_velocity_noise_density";
  return nullptr;
}

const RobotDescription& plant_robot_of(const Scenario& s) { return s.plant_robot ? *s.plant_robot : s.robot; }

bool check_plant_robot(const Scenario& s, std::string& error) {
  if (!s.plant_robot) return true;
  const RobotDescription& p = *s.plant_robot;
  const std::string who = s.source_file + ": the plant's robot '" + p.name + "' (" + p.source_file + ")";
  if (p.joints.size() != s.robot.joints.size()) {
    error = who + " has " + std::to_string(p.joints.size()) + " joints, the firmware's robot '" + s.robot.name +
            "' " + std::to_string(s.robot.joints.size()) + ": they must have the same joints";
    return false;
  }
  for (std::size_t i = 0; i < p.joints.size(); ++i) {
    if (p.joints[i].name == s.robot.joints[i].name) continue;
    error = who + ": joint " + std::to_string(i + 1) + " is '" + p.joints[i].name + "', the firmware's robot '" +
            s.robot.name + "' has '" + s.robot.joints[i].name + "' there: they must have the same joints";
    return false;
  }
  return true;
}

bool apply_bus_file(Scenario& s, const std::string& path, std::string& error) {
  BusLayout layout;
  if (!load_bus_layout(path, static_cast<int>(s.robot.joints.size()), layout, error)) return false;
  long ratio = 0;
  whole_multiple(s.rates.outer_period, s.rates.inner_period, ratio);
  if (std::abs(layout.sync_period_s - s.rates.inner_period) > 1e-12 || layout.outer_ratio != ratio) {
    error = path + ": sync_period " + fmt(layout.sync_period_s) + " s and outer_ratio " + std::to_string(layout.outer_ratio) +
            " must be " + s.source_file + "'s rates.inner_period " + fmt(s.rates.inner_period) + " s and outer_period / inner_period " +
            std::to_string(ratio);
    return false;
  }
  s.bus = std::move(layout);
  return true;
}

bool load_scenario(const std::string& path, Scenario& out, std::string& error) {
  const Reader rd(path);
  try {
    if (!std::filesystem::exists(path)) {
      error = path + ": cannot open the file";
      return false;
    }
    YAML::Node doc;
    if (!detail::load_yaml_file(path, doc, error)) return false;
    Scenario s;
    s.source_file = path;
    parse(rd, doc, std::filesystem::path(path), s);
    out = std::move(s);
    return true;
  } catch (const LoadError& e) {
    error = e.message;
  } catch (const YAML::Exception& e) {
    error = path + ": " + e.what();
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
  } catch (...) {
    error = path + ": unexpected error while loading";
  }
  return false;
}

}  // namespace ff::description
