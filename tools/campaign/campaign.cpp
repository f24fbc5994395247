#include "ff/tools/campaign/campaign.hpp"

#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <map>

#include "ff/tools/description/yaml_reader.hpp"

namespace ff::campaign {
namespace {

using description::detail::fmt;
using description::detail::LoadError;
using description::detail::Reader;

const std::map<std::string, Target>& link_fields() {
  static const std::map<std::string, Target> m = {
      {"mass_factor", Target::kLinkMassFactor}, {"inertia_factor", Target::kLinkInertiaFactor},
      {"ixx_factor", Target::kLinkIxxFactor},   {"iyy_factor", Target::kLinkIyyFactor},
      {"izz_factor", Target::kLinkIzzFactor},   {"com_x", Target::kLinkComX},
      {"com_y", Target::kLinkComY},             {"com_z", Target::kLinkComZ}};
  return m;
}
const std::map<std::string, Target>& joint_fields() {
  static const std::map<std::string, Target> m = {{"pi_kp_factor", Target::kPiKpFactor},
                                                  {"pi_ki_factor", Target::kPiKiFactor},
                                                  {"friction_viscous", Target::kFrictionViscous},
                                                  {"friction_coulomb", Target::kFrictionCoulomb}};
  return m;
}
const std::map<std::string, Target>& nav_fields() {
  static const std::map<std::string, Target> m = {
      {"position_noise", Target::kNavPositionNoise}, {"attitude_noise", Target::kNavAttitudeNoise},
      {"velocity_noise", Target::kNavVelocityNoise}, {"angular_velocity_noise", Target::kNavAngularVelocityNoise},
      {"position_bias", Target::kNavPositionBias},   {"attitude_bias", Target::kNavAttitudeBias},
      {"velocity_bias", Target::kNavVelocityBias},   {"angular_velocity_bias", Target::kNavAngularVelocityBias}};
  return m;
}
const std::map<std::string, Target>& single_fields() {
  static const std::map<std::string, Target> m = {
      {"initial.base_rx_deg", Target::kBaseRotXDeg}, {"initial.base_ry_deg", Target::kBaseRotYDeg},
      {"initial.base_rz_deg", Target::kBaseRotZDeg}, {"fault.kind", Target::kFaultKind},
      {"fault.at", Target::kFaultAt},                {"bus.jitter_us", Target::kBusJitterUs}};
  return m;
}

int axis_of(const std::string& suffix) { return suffix == "x" ? 0 : suffix == "y" ? 1 : suffix == "z" ? 2 : -1; }

// The joints a joint field names: "*" every joint, else one number 1..n.
std::vector<int> joints_named(const Reader& rd, const std::string& j, const std::string& name, std::size_t n) {
  std::vector<int> out;
  if (j == "*") {
    for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<int>(i));
    return out;
  }
  char* end = nullptr;
  const long v = std::strtol(j.c_str(), &end, 10);
  if (j.empty() || *end != '\0' || v < 1 || static_cast<std::size_t>(v) > n)
    rd.fail("parameters." + name + ": joint '" + j + "' is not one of 1.." + std::to_string(n) + " or *");
  out.push_back(static_cast<int>(v - 1));
  return out;
}

// The parameters `name` stands for (several with a joint's *), with their target set; the
// distribution is filled in by the caller.
std::vector<Parameter> targets_of(const Reader& rd, const std::string& name, const description::RobotDescription& robot) {
  Parameter p;
  p.name = name;
  std::vector<Parameter> out;
  const auto field = [&](const std::map<std::string, Target>& m, const std::string& key) {
    const auto it = m.find(key);
    if (it == m.end()) rd.fail("parameters." + name + ": unknown parameter (see `freefloat campaign --help`)");
    return it->second;
  };
  const std::size_t dot = name.find('.');
  const std::string head = name.substr(0, dot);
  if (single_fields().count(name) != 0) {
    p.target = single_fields().at(name);
    out.push_back(p);
  } else if (head == "link" && name.rfind('.') > dot) {
    const std::size_t last = name.rfind('.');
    p.link = name.substr(dot + 1, last - dot - 1);
    p.target = field(link_fields(), name.substr(last + 1));
    p.axis = std::max(0, axis_of(name.substr(name.size() - 1)));
    out.push_back(p);
  } else if (name.rfind("initial.q", 0) == 0 && name.size() > 13 && name.substr(name.size() - 4) == "_deg") {
    p.target = Target::kInitialQDeg;
    for (int j : joints_named(rd, name.substr(9, name.size() - 13), name, robot.joints.size())) {
      p.joint = j;
      p.name = "initial.q" + std::to_string(j + 1) + "_deg";
      out.push_back(p);
    }
  } else if (name.rfind("drive.joint", 0) == 0 && name.find('.', 11) != std::string::npos) {
    const std::size_t last = name.find('.', 11);
    p.target = field(joint_fields(), name.substr(last + 1));
    for (int j : joints_named(rd, name.substr(11, last - 11), name, robot.joints.size())) {
      p.joint = j;
      p.name = "drive.joint" + std::to_string(j + 1) + "." + name.substr(last + 1);
      out.push_back(p);
    }
  } else if (head == "nav" && dot != std::string::npos) {
    std::string key = name.substr(dot + 1);
    const int axis = key.size() > 2 && key[key.size() - 2] == '_' ? axis_of(key.substr(key.size() - 1)) : -1;
    if (axis >= 0) key.resize(key.size() - 2);
    p.target = field(nav_fields(), key);
    const bool bias = key.find("_bias") != std::string::npos;
    if (bias != (axis >= 0)) rd.fail("parameters." + name + ": a bias names its axis (nav." + key + (bias ? "_x" : "") + "), a noise density does not");
    p.axis = std::max(axis, 0);
    out.push_back(p);
  } else {
    rd.fail("parameters." + name + ": unknown parameter (see `freefloat campaign --help`)");
  }
  return out;
}

// The distribution of one parameter; fault.kind's choices are fault kind names.
void parse_distribution(const Reader& rd, const YAML::Node& n, const std::string& field, Parameter& p,
                        const std::vector<FaultKind>& kinds) {
  rd.expect_map(n, field, {"dist", "mean", "sd", "min", "max", "values"});
  const std::string dist = Reader::present(Reader::child(n, "dist")) ? rd.text(n["dist"], field + ".dist") : "choice";
  const auto get = [&](const char* key, double& out) {
    if (Reader::present(Reader::child(n, key))) out = rd.number(n[key], field + "." + key);
  };
  const auto unused = [&](std::initializer_list<const char*> keys) {
    for (const char* k : keys)
      if (Reader::present(Reader::child(n, k))) rd.fail(field + "." + k + ": not a key of a " + dist + " distribution");
  };
  if (dist == "normal") {
    p.dist = Distribution::kNormal;
    rd.need(n, field, "mean");
    rd.need(n, field, "sd");
    get("mean", p.mean);
    get("sd", p.sd);
    get("min", p.min);
    get("max", p.max);
    unused({"values"});
    rd.positive(p.sd, field + ".sd");
    if (!(p.min < p.max)) rd.fail(field + ": min " + fmt(p.min) + " must be below max " + fmt(p.max));
    if (p.mean + 8 * p.sd < p.min || p.mean - 8 * p.sd > p.max)
      rd.fail(field + ": the truncation [" + fmt(p.min) + ", " + fmt(p.max) + "] leaves almost nothing of the normal");
  } else if (dist == "uniform") {
    p.dist = Distribution::kUniform;
    rd.need(n, field, "min");
    rd.need(n, field, "max");
    get("min", p.min);
    get("max", p.max);
    unused({"mean", "sd", "values"});
    if (!(p.min < p.max)) rd.fail(field + ": min " + fmt(p.min) + " must be below max " + fmt(p.max));
  } else if (dist == "choice") {
    p.dist = Distribution::kChoice;
    unused({"mean", "sd", "min", "max"});
    const YAML::Node v = Reader::child(n, "values");
    if (p.target == Target::kFaultKind) {
      if (kinds.empty()) rd.fail(field + ": fault.kind needs a fault_kinds list to choose from");
      if (!Reader::present(v)) {
        for (const FaultKind& k : kinds) p.labels.push_back(k.name);
      } else {
        if (!v.IsSequence() || v.size() == 0) rd.fail(field + ".values: must be a list of fault kind names");
        for (std::size_t i = 0; i < v.size(); ++i) {
          const std::string name = rd.text(v[i], field + ".values[" + std::to_string(i) + "]");
          bool known = false;
          for (const FaultKind& k : kinds) known = known || k.name == name;
          if (!known) rd.fail(field + ".values[" + std::to_string(i) + "]: '" + name + "' is not in fault_kinds");
          p.labels.push_back(name);
        }
      }
    } else {
      if (!Reader::present(v)) rd.fail("missing field '" + field + ".values'");
      p.values = rd.list(v, field + ".values");
      if (p.values.empty()) rd.fail(field + ".values: must not be empty");
    }
  } else {
    rd.fail(field + ".dist: '" + dist + "' is not a distribution (normal, uniform, choice)");
  }
  if (p.target == Target::kFaultKind && p.dist != Distribution::kChoice)
    rd.fail(field + ": fault.kind is a choice of fault kinds (dist: choice)");
}

std::vector<FaultKind> parse_fault_kinds(const Reader& rd, const YAML::Node& list, const description::RobotDescription& robot) {
  std::vector<FaultKind> out;
  if (!Reader::present(list)) return out;
  if (!list.IsSequence()) rd.fail("fault_kinds: must be a list" + Reader::line_of(list));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string item = "fault_kinds[" + std::to_string(i) + "]";
    const YAML::Node n = list[i];
    rd.expect_map(n, item, {"name", "fault", "detect", "within_ms", "final_mode"});
    FaultKind k;
    k.name = rd.text(rd.need(n, item, "name"), item + ".name");
    for (const FaultKind& other : out)
      if (other.name == k.name) rd.fail(item + ".name: '" + k.name + "' is given twice");
    k.fault = description::detail::parse_fault_item(rd, rd.need(n, item, "fault"), item + ".fault", robot);
    if (Reader::present(Reader::child(n, "detect"))) k.detect = rd.text(n["detect"], item + ".detect");
    if (Reader::present(Reader::child(n, "within_ms"))) {
      k.within_ms = rd.number(n["within_ms"], item + ".within_ms");
      rd.non_negative(k.within_ms, item + ".within_ms");
      if (k.detect.empty()) rd.fail(item + ".within_ms: needs the fault to detect (detect:)");
    }
    if (Reader::present(Reader::child(n, "final_mode"))) k.final_mode = rd.text(n["final_mode"], item + ".final_mode");
    out.push_back(k);
  }
  return out;
}

void check_mode_name(const Reader& rd, const std::string& mode, const std::string& field) {
  static const char* const kModes[] = {"nominal", "degraded", "safe_hold", "disabled"};
  for (const char* m : kModes)
    if (mode == m) return;
  rd.fail(field + ": '" + mode + "' is not a mode (nominal, degraded, safe_hold, disabled)");
}

Requirements parse_requirements(const Reader& rd, const YAML::Node& n) {
  Requirements r;
  if (!Reader::present(n)) return r;
  rd.expect_map(n, "requirements", {"max_position_error_m", "position_error_at_tf_m", "position_error_at_end_m",
                                    "torque_within_limits", "velocity_within_limits", "final_mode"});
  const auto bound = [&](const char* key, std::optional<double>& out) {
    if (!Reader::present(Reader::child(n, key))) return;
    out = rd.number(n[key], std::string("requirements.") + key);
    rd.positive(*out, std::string("requirements.") + key);
  };
  bound("max_position_error_m", r.max_position_error_m);
  bound("position_error_at_tf_m", r.position_error_at_tf_m);
  bound("position_error_at_end_m", r.position_error_at_end_m);
  const auto flag = [&](const char* key, bool& out) {
    if (!Reader::present(Reader::child(n, key))) return;
    if (!YAML::convert<bool>::decode(n[key], out)) rd.fail(std::string("requirements.") + key + ": must be true or false");
  };
  flag("torque_within_limits", r.torque_within_limits);
  flag("velocity_within_limits", r.velocity_within_limits);
  if (Reader::present(Reader::child(n, "final_mode"))) {
    r.final_mode = rd.text(n["final_mode"], "requirements.final_mode");
    check_mode_name(rd, r.final_mode, "requirements.final_mode");
  }
  return r;
}

void parse_run_options(const Reader& rd, const YAML::Node& doc, CampaignSpec& c) {
  const YAML::Node modes = Reader::child(doc, "modes");
  if (Reader::present(modes)) {
    if (!modes.IsSequence() || modes.size() == 0) rd.fail("modes: must be a list of torque | velocity");
    for (std::size_t i = 0; i < modes.size(); ++i) {
      description::Mode m{};
      const std::string text = rd.text(modes[i], "modes[" + std::to_string(i) + "]");
      if (!description::parse_mode(text, m)) rd.fail("modes[" + std::to_string(i) + "]: '" + text + "' is not torque or velocity");
      for (description::Mode other : c.modes)
        if (other == m) rd.fail("modes[" + std::to_string(i) + "]: '" + text + "' is given twice");
      c.modes.push_back(m);
    }
  }
  if (Reader::present(Reader::child(doc, "drive"))) {
    description::VelocityDrive d{};
    const std::string text = rd.text(doc["drive"], "drive");
    if (!description::parse_velocity_drive(text, d)) rd.fail("drive: '" + text + "' is not ideal or pi");
    c.drive = d;
  }
  if (Reader::present(Reader::child(doc, "bus"))) {
    const std::string bus = rd.text(doc["bus"], "bus");
    if (bus != "virtual" && bus != "direct") rd.fail("bus: '" + bus + "' is not virtual or direct");
    c.bus = bus == "direct" ? tools::Bus::kDirect : tools::Bus::kVirtual;
  }
  if (Reader::present(Reader::child(doc, "duration"))) {
    c.duration = rd.number(doc["duration"], "duration");
    rd.positive(*c.duration, "duration");
  }
  if (Reader::present(Reader::child(doc, "sampling"))) {
    const std::string s = rd.text(doc["sampling"], "sampling");
    if (s != "random" && s != "latin_hypercube") rd.fail("sampling: '" + s + "' is not random or latin_hypercube");
    c.latin_hypercube = s == "latin_hypercube";
  }
}

void load_base(const Reader& rd, const YAML::Node& doc, const std::string& dir, CampaignSpec& c) {
  const std::string rel = rd.text(rd.need(doc, "", "scenario"), "scenario");
  const std::filesystem::path p = std::filesystem::path(rel).is_absolute() ? std::filesystem::path(rel)
                                                                           : std::filesystem::path(dir) / rel;
  c.scenario_file = std::filesystem::absolute(p).lexically_normal().string();
  std::string error;
  if (!description::load_scenario(c.scenario_file, c.base, error)) rd.fail("scenario: " + error);
  if (c.duration) {
    c.base.duration = *c.duration;
    for (const sim::FaultSpec& f : c.base.faults)
      if (f.at_s >= c.base.duration) rd.fail("duration: the base scenario's faults start after it");
  }
  if (c.modes.empty()) c.modes.push_back(c.base.mode);
}

void parse_parameters(const Reader& rd, const YAML::Node& list, CampaignSpec& c) {
  if (!Reader::present(list)) return;
  if (!list.IsMap()) rd.fail("parameters: must be a mapping of parameter: distribution" + Reader::line_of(list));
  for (const auto& kv : list) {
    const std::string name = kv.first.as<std::string>();
    for (Parameter p : targets_of(rd, name, c.base.robot)) {
      parse_distribution(rd, kv.second, "parameters." + name, p, c.fault_kinds);
      for (const Parameter& other : c.parameters)
        if (other.name == p.name) rd.fail("parameters." + name + ": " + p.name + " is dispersed twice");
      c.parameters.push_back(p);
    }
  }
}

void check_faults(const Reader& rd, CampaignSpec& c) {
  bool kind = false, at = false;
  for (const Parameter& p : c.parameters) {
    kind = kind || p.target == Target::kFaultKind;
    at = at || p.target == Target::kFaultAt;
    if (p.target == Target::kFaultAt && !(p.min >= 0.0 && p.max < c.base.duration))
      rd.fail("parameters.fault.at: must be truncated to [0, duration) = [0, " + fmt(c.base.duration) + ") s");
  }
  if (at && !kind) rd.fail("parameters.fault.at: needs parameters.fault.kind (which fault starts then)");
  if (!c.fault_kinds.empty() && !kind) rd.fail("fault_kinds: given but no parameter draws one (parameters.fault.kind)");
  if (kind && c.bus == tools::Bus::kDirect) rd.fail("bus: direct: injected faults need the virtual bus");
  for (std::size_t i = 0; i < c.fault_kinds.size(); ++i)
    if (!c.fault_kinds[i].final_mode.empty())
      check_mode_name(rd, c.fault_kinds[i].final_mode, "fault_kinds[" + std::to_string(i) + "].final_mode");
}

}  // namespace

bool load_campaign(const std::string& path, CampaignSpec& out, std::string& error, const std::string& scenario_dir) {
  YAML::Node doc;
  if (!description::detail::load_yaml_file(path, doc, error)) return false;
  const Reader rd(path);
  try {
    out = CampaignSpec{};
    out.file = path;
    rd.expect_map(doc, "", {"name", "scenario", "modes", "drive", "bus", "duration", "sampling", "parameters",
                            "fault_kinds", "requirements"});
    out.name = rd.text(rd.need(doc, "", "name"), "name");
    parse_run_options(rd, doc, out);
    const std::string dir = scenario_dir.empty() ? std::filesystem::path(path).parent_path().string() : scenario_dir;
    load_base(rd, doc, dir.empty() ? "." : dir, out);
    out.fault_kinds = parse_fault_kinds(rd, Reader::child(doc, "fault_kinds"), out.base.robot);
    parse_parameters(rd, Reader::child(doc, "parameters"), out);
    check_faults(rd, out);
    out.requirements = parse_requirements(rd, Reader::child(doc, "requirements"));
    return true;
  } catch (const LoadError& e) {
    error = e.message;
  } catch (const YAML::Exception& e) {
    error = path + ": " + e.what();
  }
  return false;
}

const char* parameter_help() {
  return "  link.<URDF link>.mass_factor | inertia_factor | ixx_factor | iyy_factor | izz_factor   x nominal (plant only)\n"
         "  link.<URDF link>.com_x | com_y | com_z        centre of mass moved, m, link frame (plant only)\n"
         "  initial.q<j>_deg, initial.q*_deg              joint j's start offset, deg\n"
         "  initial.base_rx_deg | base_ry_deg | base_rz_deg   the base's start attitude turned about Sigma_I's axis, deg\n"
         "  drive.joint<j|*>.pi_kp_factor | pi_ki_factor  the PI velocity loop's gains x nominal\n"
         "  drive.joint<j|*>.friction_viscous             N m s/rad (plant only)\n"
         "  drive.joint<j|*>.friction_coulomb             N m (plant only)\n"
         "  nav.position_noise | attitude_noise | velocity_noise | angular_velocity_noise   white-noise densities /sqrt(Hz)\n"
         "  nav.position_bias_<x|y|z> | attitude_bias_<..> | velocity_bias_<..> | angular_velocity_bias_<..>\n"
         "  fault.kind                                    one of fault_kinds (dist: choice)\n"
         "  fault.at                                      its start, s after frame 0\n"
         "  bus.jitter_us                                 frame timing jitter on the virtual bus, us\n";
}

}  // namespace ff::campaign
