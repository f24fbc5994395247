#pragma once
// The simulator's own description of a floating-base robot. Deliberately independent of firmware/:
// the simulator builds its own dynamics from this, so that each checks the other.
//
// The base is body 0 and moves freely in 6 DOF; joints are revolute and may form a tree (parent
// indices), which is more general than the firmware's serial chain.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ff::sim {

struct RigidBody {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();          // in the body frame
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  // about the CoM, body axes
};

struct RevoluteJoint {
  std::string name;
  int parent = -1;  // index of the joint whose child body is this joint's parent; -1 is the base
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // joint frame in the parent body frame
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();         // unit, in the joint frame
  RigidBody child;                                         // the body this joint moves
};

// A frame fixed on a body (-1: the base; otherwise the child body of joint `body`).
struct BodyFrame {
  int body = -1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};

struct PlantModel {
  std::string name;
  RigidBody base;
  std::vector<RevoluteJoint> joints;  // parents come before children
  BodyFrame end_effector;
};

}  // namespace ff::sim
