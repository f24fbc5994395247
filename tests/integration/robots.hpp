#pragma once
// The project's robots, loaded from their URDFs: the one source of truth for both the firmware's
// parameter struct and the simulator's plant model.
#include <string>

#include <gtest/gtest.h>

#include "ff/tools/description/converters.hpp"
#include "ff/tools/description/robot_description.hpp"
#include "ff/tools/description/scenario.hpp"

namespace ff::test {

inline std::string source_path(const std::string& relative) { return std::string(FF_SOURCE_DIR) + "/" + relative; }

inline description::RobotDescription load_robot(const std::string& urdf, const std::string& ee) {
  description::RobotDescription robot;
  std::string error;
  EXPECT_TRUE(description::load_urdf(source_path(urdf), ee, robot, error)) << error;
  return robot;
}

inline description::RobotDescription paper_robot() { return load_robot("sim/robots/paper_planar.urdf", "poi"); }
inline description::RobotDescription arm7() { return load_robot("sim/robots/arm7_satellite.urdf", "tool"); }

inline description::Scenario load_scenario_file(const std::string& yaml) {
  description::Scenario s;
  std::string error;
  EXPECT_TRUE(description::load_scenario(source_path(yaml), s, error)) << error;
  return s;
}

}  // namespace ff::test
