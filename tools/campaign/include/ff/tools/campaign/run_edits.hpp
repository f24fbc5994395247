#pragma once
// How a run's draws change its scenario: the plant's robot, its start, its drives, sensors, bus
// and injected fault. The firmware keeps the base scenario's robot (its nominal model). Host code,
// internal to the campaign (plan.cpp).
#include <string>
#include <vector>

#include <Eigen/Core>

#include "ff/tools/campaign/campaign.hpp"
#include "ff/tools/campaign/plan.hpp"

namespace ff::campaign {

class RunEdits {
 public:
  RunEdits(const CampaignSpec& c, const RunDraw& d, description::Scenario& s) : c_(c), d_(d), s_(s) {}
  // One parameter's value; false with `problem` if it is not physical or does not apply.
  bool apply(const Parameter& p, double value, std::string& problem);
  // After every parameter: the plant's robot from the edited URDF, the base's turned attitude,
  // the fault; false with `problem` naming the parameter.
  bool finish(std::string& problem);

 private:
  bool apply_link(const Parameter& p, double value, std::string& problem);
  bool apply_joint(const Parameter& p, double value, std::string& problem);
  bool apply_navigation(const Parameter& p, double value, std::string& problem);
  description::InertialEdit& edit_of(const std::string& link);

  const CampaignSpec& c_;
  const RunDraw& d_;
  description::Scenario& s_;
  std::vector<description::InertialEdit> inertial_;
  std::vector<std::string> inertial_parameters_;  // which parameters edit the URDF (for errors)
  Eigen::Vector3d base_rotation_deg_ = Eigen::Vector3d::Zero();
  const FaultKind* fault_ = nullptr;
  double fault_at_ = -1.0;
};

}  // namespace ff::campaign
