// to_model_params<N>() and to_plant_model(): plain copies, with the joint count and the
// end-effector body checked.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <string>
#include <vector>

#include "ff/tools/description/converters.hpp"

namespace fd = ff::description;

namespace {

const std::string kRobots = FF_ROBOTS_DIR;

fd::RobotDescription load(const std::string& file, const std::string& ee = "") {
  fd::RobotDescription r;
  std::string error;
  EXPECT_TRUE(fd::load_urdf(kRobots + "/" + file, ee, r, error)) << error;
  return r;
}

template <int N>
void expect_round_trip(const fd::RobotDescription& r) {
  ff::model::ModelParams<N> p;
  std::string error;
  ASSERT_TRUE(fd::to_model_params<N>(r, p, error)) << error;
  EXPECT_EQ(p.base.mass, r.base.mass);
  EXPECT_EQ(p.base.com, r.base.com);
  EXPECT_EQ(p.base.inertia_com, r.base.inertia_com);
  for (int i = 0; i < N; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(p.joint_placement[k].rotation, r.joints[k].rotation);
    EXPECT_EQ(p.joint_placement[k].translation, r.joints[k].translation);
    EXPECT_EQ(p.joint_axis[k], r.joints[k].axis);
    EXPECT_EQ(p.link[k].mass, r.joints[k].body.mass);
    EXPECT_EQ(p.link[k].com, r.joints[k].body.com);
    EXPECT_EQ(p.link[k].inertia_com, r.joints[k].body.inertia_com);
  }
  EXPECT_EQ(p.end_effector.rotation, r.end_effector_rotation);
  EXPECT_EQ(p.end_effector.translation, r.end_effector_translation);
}

}  // namespace

TEST(ToModelParams, PaperRoundTrip) {
  const auto r = load("paper_planar.urdf");
  expect_round_trip<3>(r);
  ff::model::ModelParams<3> p;
  std::string error;
  ASSERT_TRUE(fd::to_model_params<3>(r, p, error));
  EXPECT_DOUBLE_EQ(p.link[2].mass, 105.0);
  EXPECT_DOUBLE_EQ(p.end_effector.translation.x(), 2.5);
  EXPECT_DOUBLE_EQ(p.joint_placement[0].translation.x(), 1.75);
}

TEST(ToModelParams, Arm7RoundTrip) { expect_round_trip<7>(load("arm7_satellite.urdf")); }

TEST(ToModelParams, WrongJointCount) {
  ff::model::ModelParams<7> p;
  std::string error;
  EXPECT_FALSE(fd::to_model_params<7>(load("paper_planar.urdf"), p, error));
  EXPECT_NE(error.find("paper_planar.urdf"), std::string::npos) << error;
  EXPECT_NE(error.find("has 3 joints"), std::string::npos) << error;
  EXPECT_NE(error.find("built for 7"), std::string::npos) << error;
}

TEST(ToModelParams, EndEffectorNotOnLastLink) {
  ff::model::ModelParams<3> p;
  std::string error;
  EXPECT_FALSE(fd::to_model_params<3>(load("paper_planar.urdf", "link2"), p, error));
  EXPECT_NE(error.find("'link2' is not on the last link"), std::string::npos) << error;
}

TEST(ToPlantModel, ChainCopied) {
  const auto r = load("arm7_satellite.urdf");
  const ff::sim::PlantModel m = fd::to_plant_model(r);
  EXPECT_EQ(m.name, "arm7_satellite");
  EXPECT_EQ(m.base.mass, 500.0);
  ASSERT_EQ(m.joints.size(), 7u);
  for (std::size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(m.joints[i].parent, static_cast<int>(i) - 1);
    EXPECT_EQ(m.joints[i].name, r.joints[i].name);
    EXPECT_EQ(m.joints[i].rotation, r.joints[i].rotation);
    EXPECT_EQ(m.joints[i].translation, r.joints[i].translation);
    EXPECT_EQ(m.joints[i].axis, r.joints[i].axis);
    EXPECT_EQ(m.joints[i].child.mass, r.joints[i].body.mass);
    EXPECT_EQ(m.joints[i].child.com, r.joints[i].body.com);
    EXPECT_EQ(m.joints[i].child.inertia_com, r.joints[i].body.inertia_com);
  }
  EXPECT_EQ(m.end_effector.body, 6);
  EXPECT_EQ(m.end_effector.translation, r.end_effector_translation);
  EXPECT_EQ(m.end_effector.rotation, r.end_effector_rotation);
}

namespace {

// Fixed-base forward kinematics of the chain: Σ_E's pose and the 6 x N geometric Jacobian
// (linear rows first), both in the base frame. Independent of firmware/ and sim/.
struct Fk {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  Eigen::MatrixXd J;
};

Fk fixed_base_fk(const fd::RobotDescription& r, const std::vector<double>& q) {
  const std::size_t n = r.joints.size();
  std::vector<Eigen::Vector3d> axis(n), origin(n);
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& j = r.joints[i];
    p = p + R * j.translation;
    R = R * j.rotation;
    axis[i] = R * j.axis;
    origin[i] = p;
    R = R * Eigen::AngleAxisd(q[i], j.axis).toRotationMatrix();
  }
  Fk out;
  out.p = p + R * r.end_effector_translation;
  out.R = R * r.end_effector_rotation;
  out.J.resize(6, static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    out.J.block<3, 1>(0, c) = axis[i].cross(out.p - origin[i]);
    out.J.block<3, 1>(3, c) = axis[i];
  }
  return out;
}

}  // namespace

TEST(PaperScenario, InitialPoiPosition) {
  // q0 = (45, -90, 45) deg: links at 45, -45 and 0 deg, so Σ_E is on the base's x axis at
  // 1.75 + 2 * 2.5 cos(45 deg) + 0.5 + 2.0 = 7.7855 m, with the base's axes.
  const auto r = load("paper_planar.urdf", "poi");
  constexpr double d = 3.14159265358979323846 / 180.0;
  const Fk fk = fixed_base_fk(r, {45 * d, -90 * d, 45 * d});
  EXPECT_NEAR(fk.p.x(), 1.75 + 5.0 * std::sqrt(0.5) + 2.5, 1e-12);
  EXPECT_NEAR(fk.p.x(), 7.785533905932738, 1e-12);
  EXPECT_NEAR(fk.p.y(), 0.0, 1e-12);
  EXPECT_NEAR(fk.p.z(), 0.0, 1e-12);
  EXPECT_TRUE(fk.R.isIdentity(1e-12));
}

TEST(Arm7Scenario, InitialPoseIsWellConditioned) {
  // The scenario's q0 is away from singularities: the fixed-base Jacobian of the tool frame has
  // full rank with its smallest singular value well above zero (m or rad per rad).
  const auto r = load("arm7_satellite.urdf", "tool");
  constexpr double d = 3.14159265358979323846 / 180.0;
  const std::vector<double> q0 = {10 * d, 40 * d, -15 * d, -70 * d, 20 * d, 60 * d, -30 * d};
  const Fk fk = fixed_base_fk(r, q0);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(fk.J);
  EXPECT_GT(svd.singularValues().minCoeff(), 0.1) << svd.singularValues().transpose();
}

TEST(Arm7Urdf, BodiesArePhysical) {
  // Principal moments of every body satisfy the triangle inequality (I1 + I2 >= I3).
  const auto r = load("arm7_satellite.urdf");
  std::vector<Eigen::Matrix3d> inertias{r.base.inertia_com};
  for (const auto& j : r.joints) inertias.push_back(j.body.inertia_com);
  for (const auto& I : inertias) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I);
    const Eigen::Vector3d m = es.eigenvalues();  // ascending
    EXPECT_GT(m(0), 0.0);
    EXPECT_GE(m(0) + m(1), m(2)) << m.transpose();
  }
}
