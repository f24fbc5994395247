#pragma once
// From the one description read from URDF to the plain parameter structs of the firmware and of the
// simulator. Host code: tools may include both firmware/ and sim/ headers (they are plain data).
#include <string>

#include "ff/firmware/model/model_params.hpp"
#include "ff/sim/dynamics/plant_model.hpp"
#include "ff/tools/description/robot_description.hpp"

namespace ff::description {

// Copies a description into the firmware's constant model struct. Fails (with a message naming the
// robot's file) if the robot does not have exactly N joints or if Σ_E is not on the last link
// (ModelParams places the end effector in the last link's frame).
template <int N>
bool to_model_params(const RobotDescription& robot, ff::model::ModelParams<N>& out,
                     std::string& error) {
  const std::string who = robot.source_file.empty() ? robot.name : robot.source_file;
  if (robot.joints.size() != static_cast<std::size_t>(N)) {
    error = who + ": robot '" + robot.name + "' has " + std::to_string(robot.joints.size()) +
            " joints, the firmware model is built for " + std::to_string(N);
    return false;
  }
  if (robot.end_effector_body != N - 1) {
    error = who + ": end-effector frame '" + robot.end_effector_frame +
            "' is not on the last link (it is on body " + std::to_string(robot.end_effector_body) +
            ", -1 = base; the firmware needs Σ_E on " + "the body of joint '" +
            robot.joints.back().name + "')";
    return false;
  }
  out = ff::model::ModelParams<N>{};
  out.base.mass = robot.base.mass;
  out.base.com = robot.base.com;
  out.base.inertia_com = robot.base.inertia_com;
  for (int i = 0; i < N; ++i) {
    const Joint& j = robot.joints[static_cast<std::size_t>(i)];
    const auto k = static_cast<std::size_t>(i);
    out.joint_placement[k].rotation = j.rotation;
    out.joint_placement[k].translation = j.translation;
    out.joint_axis[k] = j.axis;
    out.link[k].mass = j.body.mass;
    out.link[k].com = j.body.com;
    out.link[k].inertia_com = j.body.inertia_com;
  }
  out.end_effector.rotation = robot.end_effector_rotation;
  out.end_effector.translation = robot.end_effector_translation;
  return true;
}

// Copies a description into the simulator's plant model (a chain: joint i's parent is i - 1).
ff::sim::PlantModel to_plant_model(const RobotDescription& robot);

}  // namespace ff::description
