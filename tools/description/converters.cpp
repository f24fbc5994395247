#include "ff/tools/description/converters.hpp"

namespace ff::description {

ff::sim::PlantModel to_plant_model(const RobotDescription& robot) {
  ff::sim::PlantModel m;
  m.name = robot.name;
  m.base.mass = robot.base.mass;
  m.base.com = robot.base.com;
  m.base.inertia_com = robot.base.inertia_com;
  m.joints.reserve(robot.joints.size());
  for (std::size_t i = 0; i < robot.joints.size(); ++i) {
    const Joint& j = robot.joints[i];
    ff::sim::RevoluteJoint r;
    r.name = j.name;
    r.parent = static_cast<int>(i) - 1;
    r.rotation = j.rotation;
    r.translation = j.translation;
    r.axis = j.axis;
    r.child.mass = j.body.mass;
    r.child.com = j.body.com;
    r.child.inertia_com = j.body.inertia_com;
    m.joints.push_back(r);
  }
  m.end_effector.body = robot.end_effector_body;
  m.end_effector.rotation = robot.end_effector_rotation;
  m.end_effector.translation = robot.end_effector_translation;
  return m;
}

}  // namespace ff::description
