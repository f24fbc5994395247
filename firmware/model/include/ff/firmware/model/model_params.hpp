#pragma once
// The constant description of a free-floating robot, as the firmware gets it.
//
// One source of truth: the host derives this struct from the robot's URDF (tools/description); the
// firmware never parses text. A base with 6 degrees of freedom carries a serial chain of N revolute
// joints; fixed links are already merged into their parent.
#include <array>

#include <Eigen/Core>

namespace ff::model {

// Inertial parameters of one rigid body, expressed in that body's frame.
struct BodyInertia {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();               // centre of mass in the body frame
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();       // about the CoM, body axes
};

// A rigid transform: a frame's orientation and origin, expressed in its parent frame.
struct Placement {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

template <int N>
struct ModelParams {
  static_assert(N >= 1, "a manipulator has at least one joint");
  static constexpr int kJoints = N;

  BodyInertia base;                        // in Σ_B
  // Joint i's frame in its parent body's frame (body i-1; the base for i = 0) at q_i = 0. Link i's
  // frame is joint i's frame rotated by q_i about joint_axis[i], as in URDF.
  std::array<Placement, N> joint_placement{};
  std::array<Eigen::Vector3d, N> joint_axis{};   // unit vector in joint i's frame
  std::array<BodyInertia, N> link{};             // link i, in its own frame
  Placement end_effector;                        // Σ_E in the last link's frame
};

}  // namespace ff::model
