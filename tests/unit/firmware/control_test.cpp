#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/control/trajectory.hpp"
#include "ff/firmware/control/velocity_inner_loop.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "test_robots.hpp"

namespace ff::control {
namespace {

TEST(Trajectory, QuinticScalingEndpointsAndPeak) {
  EXPECT_DOUBLE_EQ(StraightLineTrajectory::scaling(0.0), 0.0);
  EXPECT_DOUBLE_EQ(StraightLineTrajectory::scaling(1.0), 1.0);
  EXPECT_DOUBLE_EQ(StraightLineTrajectory::scaling(0.5), 0.5);
  EXPECT_DOUBLE_EQ(StraightLineTrajectory::scaling_rate(0.5), 1.875);
  EXPECT_DOUBLE_EQ(StraightLineTrajectory::scaling_rate(0.0), 0.0);
  // The rate is the derivative of the scaling.
  for (double tau = 0.05; tau < 1.0; tau += 0.1) {
    const double h = 1e-6;
    const double numeric = (StraightLineTrajectory::scaling(tau + h) - StraightLineTrajectory::scaling(tau - h)) / (2 * h);
    EXPECT_NEAR(StraightLineTrajectory::scaling_rate(tau), numeric, 1e-8);
  }
}

TEST(Trajectory, StraightLinePaperPath) {
  StraightLineTrajectory traj;
  PathSpec spec;
  spec.displacement = Eigen::Vector3d(-1.5, 1.5, 0.0);
  spec.duration = 10.0;
  const Eigen::Vector3d p0(3.0, 1.0, 0.0);
  traj.start(p0, Eigen::Matrix3d::Identity(), spec);
  EXPECT_NEAR(traj.max_speed(), 1.875 * std::sqrt(4.5) / 10.0, 1e-15);
  EXPECT_EQ(traj.max_angular_speed(), 0.0);
  double peak = 0.0;
  for (int k = 0; k <= 1500; ++k) {
    const TrajectorySample s = traj.sample(0.01 * k);
    peak = std::max(peak, s.velocity.norm());
    // On the line: the offset from the start is parallel to the displacement.
    EXPECT_LT((s.position - p0).cross(spec.displacement).norm(), 1e-12);
    EXPECT_EQ(s.angular_velocity.norm(), 0.0);
  }
  EXPECT_NEAR(peak, traj.max_speed(), 1e-12);
  EXPECT_LT((traj.sample(10.0).position - (p0 + spec.displacement)).norm(), 1e-15);
  EXPECT_LT((traj.sample(12.0).position - (p0 + spec.displacement)).norm(), 1e-15);
  EXPECT_EQ(traj.sample(12.0).velocity.norm(), 0.0);
}

TEST(Trajectory, SlerpReachesFinalOrientation) {
  StraightLineTrajectory traj;
  PathSpec spec;
  spec.duration = 4.0;
  spec.rotation_axis = Eigen::Vector3d(1, 2, 2).normalized();
  spec.rotation_angle = 0.3;
  const Eigen::Matrix3d r0 = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  traj.start(Eigen::Vector3d::Zero(), r0, spec);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(0.3, spec.rotation_axis).toRotationMatrix() * r0;
  EXPECT_LT((traj.sample(4.0).rotation - expected).norm(), 1e-14);
  EXPECT_NEAR(traj.max_angular_speed(), 1.875 * 0.3 / 4.0, 1e-15);
  // ω_d agrees with the finite difference of the desired rotation.
  const double h = 1e-6;
  const Eigen::Matrix3d dr = traj.sample(1.3 + h).rotation * traj.sample(1.3 - h).rotation.transpose();
  const Eigen::AngleAxisd aa(dr);
  EXPECT_LT((aa.angle() * aa.axis() / (2 * h) - traj.sample(1.3).angular_velocity).norm(), 1e-8);
}

TEST(TrackingLaw, ZeroMaximumGivesZeroRatioNotNaN) {
  EXPECT_EQ(velocity_ratio(0.0, 0.0), 0.0);
  EXPECT_EQ(velocity_ratio(1.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(velocity_ratio(1.0, 4.0), 0.25);
}

TEST(TrackingLaw, OrientationErrorIsRotationVectorForSmallAngles) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
  const double angle = 1e-4;
  const Eigen::Matrix3d re = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d rt = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * re;
  const Eigen::Vector3d e = orientation_error(re, rt);
  EXPECT_LT((e - angle * axis).norm(), 1e-10);
  EXPECT_EQ(orientation_error(re, re).norm(), 0.0);
}

TEST(TrackingLaw, EquationTwoOnThePaperRobot) {
  const model::Model<3> m(test::paper_robot());
  model::Data<3> d;
  model::BaseState base;
  model::JointVector<3> q(0.7, -1.4, 0.6), dq(0.05, -0.02, 0.03);
  m.update_kinematics(d, base, q);
  m.update_inertia(d);
  m.update_generalized_jacobian(d);
  TrackingGains g;
  g.kp = g.ko = 50000;
  g.k_lv = 5000 * Eigen::Matrix3d::Identity();
  g.k_av = 5000 * Eigen::Matrix3d::Identity();
  g.alpha_l = g.alpha_a = 0.8;
  g.beta_l = g.beta_a = 0.3;
  const TrackingLaw<3> law(g);
  TrajectorySample target;
  target.position = d.ee_position + Eigen::Vector3d(0.01, -0.02, 0);
  target.rotation = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitZ()).toRotationMatrix() * d.ee_rotation;
  target.velocity = Eigen::Vector3d(0.1, 0.1, 0);
  const model::Vector6 twist = d.j_star * dq;
  TrackingTerms terms;
  const model::JointVector<3> tau = law.compute(d, twist, target, 0.4, 0.0, terms);
  const double nu_l = std::sqrt(0.02) / 0.4;
  EXPECT_DOUBLE_EQ(terms.nu_l, nu_l);
  EXPECT_EQ(terms.nu_a, 0.0);
  const Eigen::Vector3d f = 50000 * (1 + 0.8 * nu_l) * Eigen::Vector3d(0.01, -0.02, 0) -
                            5000 * (1 - 0.3 * nu_l) * twist.head<3>();
  const Eigen::Vector3d n = 50000 * terms.e_o - 5000 * twist.tail<3>();
  const model::JointVector<3> expected = d.j_star.topRows<3>().transpose() * f + d.j_star.bottomRows<3>().transpose() * n;
  EXPECT_LT((tau - expected).norm(), 1e-9 * expected.norm());
  // A planar rotation by θ about z: n_E × n_T = s_E × s_T = sin θ z, a_E × a_T = 0, so e_OI = sin θ z.
  EXPECT_NEAR(terms.e_o.z(), std::sin(0.01), 1e-12);
  EXPECT_NEAR(terms.e_o.head<2>().norm(), 0.0, 1e-12);
}

TEST(VelocityInnerLoop, EquationFive) {
  VelocityInnerLoop<3> loop;
  model::JointMatrix<3> h;
  h << 4, 1, 0, 1, 3, 0.5, 0, 0.5, 2;
  const model::JointVector<3> tau_d(1, -2, 3), c_star(0.5, 0.1, -0.2), dq(0.1, 0.2, 0.3);
  EXPECT_FALSE(loop.ready());
  ASSERT_TRUE(loop.set_outer_step(h, tau_d));
  const model::JointVector<3> cmd = loop.command(dq, c_star, 1e-3);
  const model::JointVector<3> expected = dq - 1e-3 * h.inverse() * (c_star - tau_d);
  EXPECT_LT((cmd - expected).norm(), 1e-15);
  // A matrix that is not positive definite is refused and the previous factor is kept.
  model::JointMatrix<3> bad = -h;
  EXPECT_FALSE(loop.set_outer_step(bad, tau_d));
  EXPECT_LT((loop.command(dq, c_star, 1e-3) - expected).norm(), 1e-15);
}

}  // namespace
}  // namespace ff::control
