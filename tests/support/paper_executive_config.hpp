#pragma once
// The executive configured as in the paper (Table 1 gains, the (−1.5, 1.5, 0) m path over 10 s),
// for the firmware's unit tests.
#include <Eigen/Core>

#include "ff/firmware/executive/executive.hpp"

namespace ff::test {

inline executive::ExecutiveConfig paper_executive_config(executive::InputMode mode) {
  executive::ExecutiveConfig c;
  c.mode = mode;
  c.gains.kp = c.gains.ko = 50000;
  c.gains.k_lv = 5000 * Eigen::Matrix3d::Identity();
  c.gains.k_av = 5000 * Eigen::Matrix3d::Identity();
  c.gains.alpha_l = c.gains.alpha_a = 0.8;
  c.gains.beta_l = c.gains.beta_a = 0.3;
  c.path.displacement = Eigen::Vector3d(-1.5, 1.5, 0);
  c.path.duration = 10.0;
  return c;
}

}  // namespace ff::test
