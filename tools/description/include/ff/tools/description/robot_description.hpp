#pragma once
// A robot as read from URDF, before it is handed to the firmware or to the simulator: the one
// source of truth for both. Host code.
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ff::description {

struct Inertial {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          // in the body frame
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  // about the CoM, body axes
};

struct Joint {
  std::string name;          // URDF joint name
  std::string child_link;    // URDF link it moves (after merging, the body it carries)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // joint frame in the parent body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // unit, joint frame
  Inertial body;             // the moving body, fixed children merged in
  double effort_limit = 0.0; // URDF <limit effort>, N·m (0: not given)
  double velocity_limit = 0.0;
  double position_lower = -std::numeric_limits<double>::infinity();  // URDF <limit lower/upper>, rad
  double position_upper = std::numeric_limits<double>::infinity();   // (revolute joints only)
};

// A serial chain: base, then joints in order from the base to the tip.
struct RobotDescription {
  std::string name;
  std::string source_file;
  std::string base_link;
  Inertial base;                    // fixed children merged in
  std::vector<Joint> joints;
  std::string end_effector_frame;   // URDF link whose frame is Σ_E
  int end_effector_body = -1;       // -1: base; otherwise index of the joint whose body holds Σ_E
  Eigen::Matrix3d end_effector_rotation = Eigen::Matrix3d::Identity();  // Σ_E in that body
  Eigen::Vector3d end_effector_translation = Eigen::Vector3d::Zero();
};

// Loads a URDF. The end effector is the link named `end_effector` (empty: the tip of the chain,
// following fixed joints to the deepest leaf). Fails with a message naming the file and what is
// wrong: not URDF, not a single serial chain, a non-positive mass, an unsupported joint type, ...
//
// Conventions: a link with no <inertial> is massless; a moving body's (or the base's) mass, after
// merging its fixed children, must be > 0 and its inertia about the CoM positive definite; every
// link with mass > 0 must have a positive definite inertia of its own. Branches of fixed links
// are merged wherever they are; only the moving joints must form one chain from the root link.
// Joint axes are normalised. `error` reads "<path>: <problem>".
bool load_urdf(const std::string& path, const std::string& end_effector, RobotDescription& out,
               std::string& error);

// A change to one URDF link's <inertial>, made before the links are merged into bodies: a plant
// that differs from the model the firmware is given (a Monte Carlo campaign's dispersions). The
// principal moments scale as D^1/2 I D^1/2 with D = diag(inertia_factor) in the inertial frame (a
// factor applied to ixx, iyy, izz and sqrt(fi fj) to the products), which keeps I symmetric and
// positive definite for positive factors; the centre of mass moves by com_offset in the link frame.
struct InertialEdit {
  std::string link;
  double mass_factor = 1.0;
  Eigen::Vector3d inertia_factor = Eigen::Vector3d::Ones();
  Eigen::Vector3d com_offset = Eigen::Vector3d::Zero();  // m
};
// load_urdf with every edit applied. An edit naming a link the URDF does not have, or one without
// <inertial>, is an error naming the link; so is an edited inertia whose principal moments break
// the triangle inequality (I1 + I2 >= I3), which no rigid body has.
bool load_urdf(const std::string& path, const std::string& end_effector, const std::vector<InertialEdit>& edits,
               RobotDescription& out, std::string& error);

// URDF's rpy convention: R = Rz(yaw) * Ry(pitch) * Rx(roll).
Eigen::Matrix3d rpy_to_rotation(double roll, double pitch, double yaw);

}  // namespace ff::description
