// load_urdf(): a URDF file to a RobotDescription (a base and a serial chain of revolute joints,
// fixed links merged into their parent body).
#include <console_bridge/console.h>
#include <tinyxml.h>
#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ff/tools/description/robot_description.hpp"

namespace ff::description {
namespace {

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

// Collects what urdfdom reports through console_bridge while it parses, instead of printing it.
class CapturingHandler final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) {
      if (!messages.empty()) messages += "; ";
      messages += text;
    }
  }
  std::string messages;
};

class ScopedCapture {
 public:
  explicit ScopedCapture(CapturingHandler& h) { console_bridge::useOutputHandler(&h); }
  ~ScopedCapture() { console_bridge::restorePreviousOutputHandler(); }
  ScopedCapture(const ScopedCapture&) = delete;
  ScopedCapture& operator=(const ScopedCapture&) = delete;
};

struct Frame {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
};

// TinyXML and urdfdom parse nested elements by recursion, one stack frame per level: a file of
// nothing but nested tags overflows the stack. A URDF is a handful of levels deep; refuse anything
// deeper than this before parsing.
constexpr std::size_t kMaxXmlDepth = 100;

// NUL bytes after the text given to TinyXML: more than its longest UTF-8 step (4 bytes).
constexpr std::size_t kXmlPadding = 8;

// The deepest element nesting of an XML text, from its tags alone (comments, CDATA sections,
// declarations and processing instructions skipped; quoted attribute values may hold '<', '>' and
// '/'). One pass, no recursion.
std::size_t xml_depth(const std::string& t) {
  std::size_t depth = 0, deepest = 0;
  const auto skip_to = [&t](std::size_t from, const char* end) {
    const std::size_t e = t.find(end, from);
    return e == std::string::npos ? t.size() : e + std::char_traits<char>::length(end) - 1;
  };
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (t[i] != '<') continue;
    if (t.compare(i, 4, "<!--") == 0) {
      i = skip_to(i + 4, "-->");
    } else if (t.compare(i, 9, "<![CDATA[") == 0) {
      i = skip_to(i + 9, "]]>");
    } else if (i + 1 < t.size() && (t[i + 1] == '!' || t[i + 1] == '?')) {
      i = skip_to(i + 2, ">");
    } else {
      const bool closing = i + 1 < t.size() && t[i + 1] == '/';
      char quote = 0;
      std::size_t j = i + 1;
      for (; j < t.size(); ++j) {
        if (quote != 0) {
          if (t[j] == quote) quote = 0;
        } else if (t[j] == '"' || t[j] == '\'') {
          quote = t[j];
        } else if (t[j] == '>') {
          break;
        }
      }
      if (j >= t.size()) break;  // an unterminated tag: the parser will say so
      if (closing) {
        if (depth > 0) --depth;
      } else if (t[j - 1] != '/') {
        deepest = std::max(deepest, ++depth);
      }
      i = j;
    }
  }
  return deepest;
}

// urdfdom links each child into its parent's list by shared_ptr before it looks for the root: a
// joint whose child is its own parent, or any loop of joints, is a reference cycle it never frees
// (a leak per rejected file). Checks the joint graph of the <robot> element first, from the XML:
// every joint names a parent and a child link, no link is the child of two joints and no chain of
// joints comes back to where it started. Returns what is wrong, or an empty string.
std::string joint_graph_error(const TiXmlElement& robot) {
  std::map<std::string, std::pair<std::string, std::string>> parent_of;  // child -> (parent, joint)
  for (const TiXmlElement* j = robot.FirstChildElement("joint"); j != nullptr;
       j = j->NextSiblingElement("joint")) {
    const char* name_attr = j->Attribute("name");
    const std::string name = name_attr != nullptr ? name_attr : "";
    const TiXmlElement* pe = j->FirstChildElement("parent");
    const TiXmlElement* ce = j->FirstChildElement("child");
    const char* parent = pe != nullptr ? pe->Attribute("link") : nullptr;
    const char* child = ce != nullptr ? ce->Attribute("link") : nullptr;
    if (parent == nullptr || child == nullptr) continue;  // urdfdom names what is missing
    if (std::string(parent) == child) {
      return "joint '" + name + "' has link '" + child + "' as both its parent and its child";
    }
    const auto [it, fresh] = parent_of.emplace(child, std::make_pair(parent, name));
    if (!fresh) {
      return "link '" + std::string(child) + "' is the child of two joints, '" + it->second.second +
             "' and '" + name + "'";
    }
  }
  // Each link has at most one parent now: walk up from each, at most as many steps as joints.
  for (const auto& [start, first] : parent_of) {
    std::string link = first.first;
    for (std::size_t steps = 0; steps <= parent_of.size(); ++steps) {
      if (link == start) {
        return "the joints form a loop through link '" + start + "' (a URDF is a tree)";
      }
      const auto up = parent_of.find(link);
      if (up == parent_of.end()) break;
      link = up->second.first;
    }
  }
  return {};
}

Frame compose(const Frame& a, const Frame& b) {  // a ∘ b: b expressed in a's parent
  Frame c;
  c.R = a.R * b.R;
  c.p = a.R * b.p + a.p;
  return c;
}

Frame from_pose(const urdf::Pose& pose) {
  Frame f;
  const Eigen::Quaterniond q(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  f.R = q.normalized().toRotationMatrix();
  f.p = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return f;
}

bool is_moving(const urdf::Joint& j) {
  return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS;
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    default:
      return "unknown";
  }
}

// One rigid body after merging: its primary link and every link attached to it through fixed
// joints, each with its placement in the primary link's frame.
struct BodyGroup {
  std::vector<std::pair<urdf::LinkConstSharedPtr, Frame>> links;  // [0] is the primary link
  std::vector<std::pair<urdf::JointConstSharedPtr, Frame>> moving_children;  // joint, placement
                                                                             // of its parent link
};

class Loader {
 public:
  Loader(std::string path, std::string& error, const std::vector<InertialEdit>* edits = nullptr)
      : path_(std::move(path)), error_(error), edits_(edits) {}

  bool fail(const std::string& what) {
    error_ = path_ + ": " + what;
    return false;
  }

  // The link's own inertial, checked, expressed in the body frame given the link's placement.
  bool link_inertial(const urdf::Link& link, const Frame& placement, Inertial& out,
                     bool& has_mass) {
    has_mass = false;
    out = Inertial{};
    if (!link.inertial) return true;
    urdf::Inertial in = *link.inertial;
    if (!apply_edit(link.name, in)) return false;
    if (!std::isfinite(in.mass) || in.mass < 0.0) {
      return fail("link '" + link.name + "' has mass " + fmt(in.mass) + " (must be > 0)");
    }
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz,  //
        in.ixy, in.iyy, in.iyz,   //
        in.ixz, in.iyz, in.izz;
    if (!I.allFinite()) return fail("link '" + link.name + "' has a non-finite inertia");
    const Frame inertial_frame = compose(placement, from_pose(in.origin));
    out.mass = in.mass;
    out.com = inertial_frame.p;
    out.inertia_com = inertial_frame.R * I * inertial_frame.R.transpose();
    if (in.mass > 0.0) {
      has_mass = true;
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
      const double lmin = es.eigenvalues().minCoeff();
      if (!(lmin > 0.0)) {
        return fail("link '" + link.name + "' has an inertia that is not positive definite " +
                    "(smallest eigenvalue " + fmt(lmin) + ")");
      }
    } else if (!I.isZero(0.0)) {
      has_mass = true;  // a massless link with rotational inertia still counts
    }
    return true;
  }

  // The campaign's edit of this link's inertial, if there is one (InertialEdit).
  bool apply_edit(const std::string& link, urdf::Inertial& in) {
    if (edits_ == nullptr) return true;
    for (const InertialEdit& e : *edits_) {
      if (e.link != link) continue;
      in.mass *= e.mass_factor;
      const Eigen::Vector3d& f = e.inertia_factor;
      if (!(f.minCoeff() > 0.0)) return fail("link '" + link + "': inertia factor " + fmt(f.minCoeff()) + " (must be > 0)");
      in.ixx *= f.x();
      in.iyy *= f.y();
      in.izz *= f.z();
      in.ixy *= std::sqrt(f.x() * f.y());
      in.ixz *= std::sqrt(f.x() * f.z());
      in.iyz *= std::sqrt(f.y() * f.z());
      in.origin.position.x += e.com_offset.x();
      in.origin.position.y += e.com_offset.y();
      in.origin.position.z += e.com_offset.z();
      Eigen::Matrix3d I;
      I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
      const Eigen::Vector3d l = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();  // ascending
      if (l(0) + l(1) < l(2) * (1.0 - 1e-12))
        return fail("link '" + link + "': the edited inertia's principal moments " + fmt(l(0)) + ", " + fmt(l(1)) +
                    ", " + fmt(l(2)) + " break the triangle inequality (I1 + I2 >= I3)");
    }
    return true;
  }

  // Every edit names a link with an <inertial>.
  bool check_edits() {
    if (edits_ == nullptr) return true;
    for (const InertialEdit& e : *edits_) {
      const urdf::LinkConstSharedPtr l = model_->getLink(e.link);
      if (!l) return fail("no link '" + e.link + "' to disperse");
      if (!l->inertial) return fail("link '" + e.link + "' has no <inertial> to disperse");
    }
    return true;
  }

  // Merges the group's links into one body (mass sum, CoM, inertia about the CoM in body axes).
  bool merge(const BodyGroup& g, const std::string& what, Inertial& out) {
    std::vector<Inertial> parts;
    for (std::size_t k = 0; k < g.links.size(); ++k) {
      Inertial part;
      bool has_mass = false;
      if (!link_inertial(*g.links[k].first, g.links[k].second, part, has_mass)) {
        return false;
      }
      if (has_mass) parts.push_back(part);
    }
    double m = 0.0;
    Eigen::Vector3d mc = Eigen::Vector3d::Zero();
    for (const auto& p : parts) {
      m += p.mass;
      mc += p.mass * p.com;
    }
    const std::string& primary = g.links[0].first->name;
    if (!(m > 0.0)) {
      return fail(what + " link '" + primary + "' has mass " + fmt(m) +
                  " (must be > 0; fixed children merged)");
    }
    out.mass = m;
    out.com = mc / m;
    out.inertia_com.setZero();
    for (const auto& p : parts) {
      const Eigen::Vector3d d = p.com - out.com;
      out.inertia_com += p.inertia_com + p.mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() -
                                                   d * d.transpose());
    }
    out.inertia_com = 0.5 * (out.inertia_com + out.inertia_com.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(out.inertia_com);
    const double lmin = es.eigenvalues().minCoeff();
    if (!(lmin > 0.0)) {
      return fail(what + " link '" + primary +
                  "': merged inertia is not positive definite (smallest eigenvalue " + fmt(lmin) +
                  ")");
    }
    return true;
  }

  // Collects `root` and everything attached to it through fixed joints; checks joint types.
  bool collect(const urdf::LinkConstSharedPtr& root, BodyGroup& g) {
    g.links.clear();
    g.moving_children.clear();
    std::vector<std::pair<urdf::LinkConstSharedPtr, Frame>> stack{{root, Frame{}}};
    while (!stack.empty()) {  // depth-first, visiting children in document order
      auto [link, placement] = stack.back();
      stack.pop_back();
      g.links.emplace_back(link, placement);
      for (auto it = link->child_joints.rbegin(); it != link->child_joints.rend(); ++it) {
        const urdf::JointConstSharedPtr& j = *it;
        if (j->type == urdf::Joint::FIXED) {
          const urdf::LinkConstSharedPtr child = model_->getLink(j->child_link_name);
          if (!child) return fail("joint '" + j->name + "' has no child link");
          stack.emplace_back(child,
                             compose(placement, from_pose(j->parent_to_joint_origin_transform)));
        } else if (is_moving(*j)) {
          g.moving_children.emplace_back(j, placement);
        } else {
          return fail("joint '" + j->name + "' is " + type_name(j->type) +
                      " (only revolute, continuous and fixed joints are supported)");
        }
      }
    }
    // The moving children were found in reverse order per link; restore document order.
    std::reverse(g.moving_children.begin(), g.moving_children.end());
    return true;
  }

  bool run(const std::string& end_effector, RobotDescription& out) {
    std::string file;
    if (!read_file(file)) return false;
    // TinyXML (2.6.2, Debian's, under urdfdom too) steps over a UTF-8 sequence by the length its
    // first byte announces, also past the end of the text when the file ends inside one (found by
    // fuzz_urdf_loader: a heap read overflow). Both parsers get the text followed by kXmlPadding
    // NUL bytes, where any such step stops; they read it up to the first NUL.
    const std::string text = file + std::string(kXmlPadding, '\0');
    if (!check_robot_xml(file, text)) return false;
    if (!parse_model(text)) return false;
    const urdf::LinkConstSharedPtr root = model_->getRoot();
    if (!root) return fail("is not valid URDF: no root link");
    if (!check_edits()) return false;

    out = RobotDescription{};
    out.name = model_->getName();
    out.source_file = path_;
    out.base_link = root->name;
    LinkBodies link_body;
    std::vector<BodyGroup> groups;
    if (!walk_chain(root, out, link_body, groups)) return false;
    if (out.joints.empty()) return fail("has no revolute or continuous joint");

    std::string ee = end_effector;
    if (ee.empty() && !deepest_leaf(groups.back(), ee)) return false;
    return place_end_effector(ee, link_body, out);
  }

 private:
  using LinkBodies = std::map<std::string, std::pair<int, Frame>>;  // link -> (body index, placement)

  bool not_urdf(const std::string& why) {
    error_ = path_ + " is not URDF: " + why;
    return false;
  }

  bool read_file(std::string& file) {
    std::ifstream in(path_, std::ios::binary);
    if (!in) return fail("cannot open the file");
    std::stringstream ss;
    ss << in.rdbuf();
    file = ss.str();
    return true;
  }

  // Is it XML with a <robot> root at all? (A clearer message than urdfdom's.) `text` is `file`
  // with its padding.
  bool check_robot_xml(const std::string& file, const std::string& text) {
    const std::size_t start = file.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // UTF-8 BOM
    const auto first = file.find_first_not_of(" \t\r\n", start);
    if (first == std::string::npos) return not_urdf("the file is empty");
    if (file[first] != '<') {
      return not_urdf("not an XML document (a URDF file starts with '<')");
    }
    // The parsers would stop at a NUL and read what comes before it as the whole file.
    if (const std::size_t nul = file.find('\0'); nul != std::string::npos) {
      return not_urdf("a NUL byte at offset " + std::to_string(nul) + " (XML text has none)");
    }
    if (const std::size_t depth = xml_depth(file); depth > kMaxXmlDepth) {
      return not_urdf("elements nested " + std::to_string(depth) + " deep (at most " +
                      std::to_string(kMaxXmlDepth) + ")");
    }
    TiXmlDocument doc;
    doc.Parse(text.c_str());
    if (doc.Error()) {
      return not_urdf(std::string("not well-formed XML (") + doc.ErrorDesc() +
                      (doc.ErrorRow() > 0 ? " at line " + std::to_string(doc.ErrorRow()) : "") +
                      ")");
    }
    const TiXmlElement* root = doc.RootElement();
    if (root == nullptr) return not_urdf("no XML element in the file");
    if (std::string(root->Value()) != "robot") {
      return not_urdf(std::string("the root element is <") + root->Value() + ">, not <robot>");
    }
    if (const std::string why = joint_graph_error(*root); !why.empty()) {
      return fail("is not valid URDF: " + why);
    }
    return true;
  }

  // urdfdom's model of the text; what urdfdom reports while it parses is the error.
  bool parse_model(const std::string& text) {
    CapturingHandler handler;
    {
      const ScopedCapture capture(handler);
      try {
        model_ = urdf::parseURDF(text);
      } catch (const std::exception& e) {
        if (!handler.messages.empty()) handler.messages += "; ";
        handler.messages += e.what();
        model_.reset();
      }
    }
    if (!model_) {
      return fail("is not valid URDF: " + (handler.messages.empty()
                                               ? std::string("urdfdom rejected it")
                                               : handler.messages));
    }
    return true;
  }

  // Walks the chain body by body from the root: the base, then each moving joint and its body.
  bool walk_chain(const urdf::LinkConstSharedPtr& root, RobotDescription& out, LinkBodies& link_body,
                  std::vector<BodyGroup>& groups) {
    BodyGroup g;
    if (!collect(root, g)) return false;
    int body = -1;
    for (;;) {
      for (const auto& [l, f] : g.links) link_body[l->name] = {body, f};
      if (body == -1) {
        if (!merge(g, "base", out.base)) return false;
      } else {
        if (!merge(g, "body of joint '" + out.joints.back().name + "':", out.joints.back().body)) {
          return false;
        }
      }
      groups.push_back(g);
      if (g.moving_children.empty()) break;
      if (g.moving_children.size() > 1) return fail_branching(g);
      const auto& [j, parent_placement] = g.moving_children[0];
      Joint joint;
      if (!make_joint(*j, parent_placement, joint)) return false;
      out.joints.push_back(joint);
      const urdf::LinkConstSharedPtr child = model_->getLink(j->child_link_name);
      if (!child) return fail("joint '" + j->name + "' has no child link");
      if (!collect(child, g)) return false;
      ++body;
    }
    return true;
  }

  bool fail_branching(const BodyGroup& g) {
    std::string names;
    for (const auto& mc : g.moving_children)
      names += (names.empty() ? "'" : ", '") + mc.first->name + "'";
    return fail("the kinematic tree branches: link '" + g.links[0].first->name +
                "' (with its fixed children) carries " +
                std::to_string(g.moving_children.size()) + " moving joints " + names +
                "; a single serial chain is required");
  }

  // A moving joint: its frame in the parent body (whose link sits at `parent_placement`), its
  // unit axis and its limits.
  bool make_joint(const urdf::Joint& j, const Frame& parent_placement, Joint& joint) {
    joint.name = j.name;
    joint.child_link = j.child_link_name;
    const Frame jf = compose(parent_placement, from_pose(j.parent_to_joint_origin_transform));
    joint.rotation = jf.R;
    joint.translation = jf.p;
    const Eigen::Vector3d axis(j.axis.x, j.axis.y, j.axis.z);
    const double n = axis.norm();
    if (!(n > 1e-9) || !std::isfinite(n)) {
      return fail("joint '" + j.name + "' has a zero axis");
    }
    joint.axis = axis / n;
    if (j.limits) {
      joint.effort_limit = j.limits->effort;
      joint.velocity_limit = j.limits->velocity;
      // URDF gives lower = upper = 0 when the limits are absent; continuous joints have none.
      if (j.type == urdf::Joint::REVOLUTE && j.limits->lower < j.limits->upper) {
        joint.position_lower = j.limits->lower;
        joint.position_upper = j.limits->upper;
      }
    }
    return true;
  }

  // The end effector when none is named: the deepest leaf of the tip body (depth counted in fixed
  // joints from its primary link).
  bool deepest_leaf(const BodyGroup& tip, std::string& ee) {
    std::map<std::string, int> depth;
    depth[tip.links[0].first->name] = 0;
    int best = -1;
    std::vector<std::string> best_links;
    for (const auto& [l, f] : tip.links) {  // parents come before children
      const int d = depth[l->name];
      for (const auto& cj : l->child_joints) depth[cj->child_link_name] = d + 1;
      if (!l->child_joints.empty()) continue;
      if (d > best) {
        best = d;
        best_links = {l->name};
      } else if (d == best) {
        best_links.push_back(l->name);
      }
    }
    if (best_links.size() != 1) {
      return fail("the end effector is ambiguous: leaf links '" + best_links[0] + "' and '" +
                  best_links[1] + "' are equally deep; name one");
    }
    ee = best_links[0];
    return true;
  }

  bool place_end_effector(const std::string& ee, const LinkBodies& link_body, RobotDescription& out) {
    const auto it = link_body.find(ee);
    if (it == link_body.end()) {
      return fail("end-effector link '" + ee + "' is not a link of the robot");
    }
    out.end_effector_frame = ee;
    out.end_effector_body = it->second.first;
    out.end_effector_rotation = it->second.second.R;
    out.end_effector_translation = it->second.second.p;
    return true;
  }

  std::string path_;
  std::string& error_;
  const std::vector<InertialEdit>* edits_;
  urdf::ModelInterfaceSharedPtr model_;
};

}  // namespace

Eigen::Matrix3d rpy_to_rotation(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

bool load_urdf(const std::string& path, const std::string& end_effector, RobotDescription& out,
               std::string& error) {
  return load_urdf(path, end_effector, {}, out, error);
}

bool load_urdf(const std::string& path, const std::string& end_effector, const std::vector<InertialEdit>& edits,
               RobotDescription& out, std::string& error) {
  try {
    Loader loader(path, error, edits.empty() ? nullptr : &edits);
    return loader.run(end_effector, out);
  } catch (const std::exception& e) {
    error = path + ": " + e.what();
    return false;
  } catch (...) {
    error = path + ": unexpected error while loading";
    return false;
  }
}

}  // namespace ff::description
