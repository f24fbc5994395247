// The resolved-motion-rate baseline (control::RmrcLaw) on known configurations: the exact inverse
// where J* is well conditioned, the minimum-norm and least-squares solutions, the 1/σ_min growth,
// the clip at the velocity limit, an exactly singular J*, the configuration checks, and no heap.
// Its own binary: it replaces the allocator.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Dense>

#include "counting_allocator.hpp"
#include "ff/firmware/control/rmrc.hpp"
#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "test_robots.hpp"

namespace ff::control {
namespace {

constexpr std::array<int, 3> kPlanarRows{0, 1, 5};

template <int N>
std::unique_ptr<model::Data<N>> state_at(const model::Model<N>& m, const model::JointVector<N>& q) {
  auto d = std::make_unique<model::Data<N>>();
  model::BaseState base;
  base.rotation = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  base.position = Eigen::Vector3d(0.1, -0.2, 0.0);
  m.update_kinematics(*d, base, q);
  m.update_inertia(*d);
  m.update_generalized_jacobian(*d);
  return d;
}

RmrcConfig<3, 3> planar_config(double gain, double limit) {
  RmrcConfig<3, 3> c;
  c.task_rows = kPlanarRows;
  c.gain.setConstant(gain);
  c.velocity_limit.setConstant(limit);
  return c;
}

RmrcConfigError check_of(const RmrcConfig<3, 3>& c) { return RmrcLaw<3, 3>(c).check(); }

Eigen::Vector3d deg(double a, double b, double c) { return Eigen::Vector3d(a, b, c) * M_PI / 180.0; }

// A target displaced from Σ_E by dp, turned by dphi about z, moving with v and ω.
TrajectorySample target_near(const model::Data<3>& d, const Eigen::Vector3d& dp, double dphi, const Eigen::Vector3d& v,
                             double w_z) {
  TrajectorySample t;
  t.position = d.ee_position + dp;
  t.rotation = Eigen::AngleAxisd(dphi, Eigen::Vector3d::UnitZ()).toRotationMatrix() * d.ee_rotation;
  t.velocity = v;
  t.angular_velocity = Eigen::Vector3d(0, 0, w_z);
  return t;
}

TEST(Rmrc, ExactInverseOfTheGjmWhereItIsWellConditioned) {
  const model::Model<3> m(test::paper_robot());
  const auto d = state_at(m, deg(45, -90, 45));
  const double k = 7.0;
  const RmrcLaw<3, 3> law(planar_config(k, 100.0));
  ASSERT_EQ(law.check(), RmrcConfigError::kOk);
  const TrajectorySample target = target_near(*d, Eigen::Vector3d(0.01, -0.02, 0), 0.003, Eigen::Vector3d(0.1, 0.05, 0), -0.02);
  RmrcTerms terms;
  model::JointVector<3> demand;
  const model::JointVector<3> cmd = law.compute(*d, target, terms, &demand);

  // The reference: rows x, y, ω_z of J*, inverted by a different decomposition (dynamic, with heap).
  Eigen::MatrixXd j(3, 3);
  j << d->j_star.row(0), d->j_star.row(1), d->j_star.row(5);
  const Eigen::Vector3d e_o = orientation_error(d->ee_rotation, target.rotation);
  const Eigen::Vector3d v(0.1 + k * 0.01, 0.05 + k * -0.02, -0.02 + k * e_o.z());
  const Eigen::VectorXd expected = j.colPivHouseholderQr().solve(Eigen::VectorXd(v));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cmd(i), expected(i), 1e-12 * expected.norm()) << "joint " << i;
  EXPECT_EQ(cmd, demand);
  EXPECT_LT((j * cmd - v).norm(), 1e-12 * v.norm());
  EXPECT_NEAR(e_o.z(), std::sin(0.003), 1e-12);  // the orientation error is the turn about z
  EXPECT_NEAR(terms.e_p.x(), 0.01, 1e-15);
  EXPECT_FALSE(terms.clipped());
  EXPECT_FALSE(terms.singular);
  EXPECT_NEAR(terms.demand_norm, expected.norm(), 1e-12);

  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j);
  EXPECT_NEAR(terms.sigma_min, svd.singularValues()(2), 1e-12);
  EXPECT_NEAR(terms.sigma_max, svd.singularValues()(0), 1e-12);
  EXPECT_NEAR(terms.condition(), svd.singularValues()(0) / svd.singularValues()(2), 1e-9);
  EXPECT_GT(terms.sigma_min, 0.3);  // q0 of the paper is far from singular (0.47)
}

TEST(Rmrc, FeedforwardOnlyReproducesTheDesiredTwist) {
  // K = 0 and the target on Σ_E: J* q̇ = ẋ_d exactly, and the end effector moves at ẋ_d.
  const model::Model<3> m(test::paper_robot());
  const model::JointVector<3> q = deg(30, -70, 25);
  const auto d = state_at(m, q);
  const RmrcLaw<3, 3> law(planar_config(0.0, 100.0));
  const TrajectorySample target = target_near(*d, Eigen::Vector3d(0.5, 0.5, 0), 0.2, Eigen::Vector3d(-0.2, 0.3, 0), 0.05);
  RmrcTerms terms;
  const model::JointVector<3> dq = law.compute(*d, target, terms);
  // The GJM gives the end-effector twist at zero momentum: [v_E; ω_E] = J* q̇.
  const model::Vector6 twist = d->j_star * dq;
  EXPECT_NEAR(twist(0), -0.2, 1e-12);
  EXPECT_NEAR(twist(1), 0.3, 1e-12);
  EXPECT_NEAR(twist(5), 0.05, 1e-12);
  // And the base twist that zero momentum implies moves Σ_E by exactly that: J_b x_b + J_m q̇.
  const model::Vector6 base = m.base_twist_from_momentum(*d, model::MomentumState{}, dq);
  const model::Vector6 ee = m.end_effector_twist(*d, base.head<3>(), base.tail<3>(), dq);
  EXPECT_LT((ee - twist).norm(), 1e-12);
}

TEST(Rmrc, RedundantArmGetsTheMinimumNormSolution) {
  const model::Model<7> m(test::random_arm7(3));
  model::JointVector<7> q;
  q << 0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2;
  const auto d = state_at(m, q);
  RmrcConfig<7, 6> c;
  c.task_rows = {0, 1, 2, 3, 4, 5};
  c.gain.setConstant(5.0);
  c.velocity_limit.setConstant(1e3);
  const RmrcLaw<7, 6> law(c);
  ASSERT_EQ(law.check(), RmrcConfigError::kOk);
  TrajectorySample target;
  target.position = d->ee_position + Eigen::Vector3d(0.01, 0.02, -0.01);
  target.rotation = Eigen::AngleAxisd(0.01, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * d->ee_rotation;
  target.velocity = Eigen::Vector3d(0.05, -0.02, 0.03);
  target.angular_velocity = Eigen::Vector3d(0.01, 0.02, -0.03);
  RmrcTerms terms;
  const model::JointVector<7> dq = law.compute(*d, target, terms);
  model::Vector6 v;
  v << target.velocity + 5.0 * terms.e_p, target.angular_velocity + 5.0 * terms.e_o;
  const Eigen::MatrixXd j = d->j_star;
  EXPECT_LT((j * dq - v).norm(), 1e-11 * v.norm());
  const Eigen::VectorXd pinv = j.completeOrthogonalDecomposition().solve(Eigen::VectorXd(v));
  EXPECT_LT((dq - pinv).norm(), 1e-10 * pinv.norm());  // the minimum-norm one of the many solutions
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j);
  EXPECT_NEAR(terms.sigma_min, svd.singularValues()(5), 1e-12);
}

TEST(Rmrc, MoreRowsThanJointsIsLeastSquares) {
  // The planar robot with all six rows: the three zero rows do not change the solution.
  const model::Model<3> m(test::paper_robot());
  const auto d = state_at(m, deg(45, -90, 45));
  RmrcConfig<3, 6> c6;
  c6.task_rows = {0, 1, 2, 3, 4, 5};
  c6.gain.setConstant(3.0);
  c6.velocity_limit.setConstant(100.0);
  const TrajectorySample target = target_near(*d, Eigen::Vector3d(0.02, 0.01, 0), -0.01, Eigen::Vector3d(0.1, 0.0, 0), 0.01);
  RmrcTerms t3, t6;
  const model::JointVector<3> a = RmrcLaw<3, 3>(planar_config(3.0, 100.0)).compute(*d, target, t3);
  const model::JointVector<3> b = RmrcLaw<3, 6>(c6).compute(*d, target, t6);
  EXPECT_LT((a - b).norm(), 1e-10 * a.norm());
  EXPECT_NEAR(t6.sigma_max, t3.sigma_max, 1e-12);
}

TEST(Rmrc, DemandGrowsLikeOneOverSigmaMinTowardTheStretchedArm) {
  const model::Model<3> m(test::paper_robot());
  const RmrcLaw<3, 3> law(planar_config(0.0, 1e9));
  double previous_sigma = std::numeric_limits<double>::infinity();
  double previous_demand = 0.0;
  // Along the worst direction (the left singular vector of σ_min) a 1 cm/s request needs
  // exactly 0.01 / σ_min rad/s: unbounded as the arm stretches out.
  for (const double q2_deg : {-60.0, -20.0, -5.0, -1.0}) {
    const auto d = state_at(m, deg(10, q2_deg, -q2_deg / 2));
    Eigen::Matrix3d j;
    j << d->j_star.row(0), d->j_star.row(1), d->j_star.row(5);
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(j, Eigen::ComputeFullU);
    const Eigen::Vector3d u = svd.matrixU().col(2);
    const TrajectorySample target = target_near(*d, Eigen::Vector3d::Zero(), 0.0, 0.01 * Eigen::Vector3d(u(0), u(1), 0), 0.01 * u(2));
    RmrcTerms terms;
    const model::JointVector<3> dq = law.compute(*d, target, terms);
    EXPECT_NEAR(terms.demand_norm, 0.01 / terms.sigma_min, 1e-8 * terms.demand_norm) << "q2 = " << q2_deg;
    EXPECT_NEAR(dq.norm(), terms.demand_norm, 1e-12 * terms.demand_norm);
    EXPECT_LT(terms.sigma_min, previous_sigma) << "q2 = " << q2_deg;
    EXPECT_GT(terms.demand_norm, previous_demand) << "q2 = " << q2_deg;
    previous_sigma = terms.sigma_min;
    previous_demand = terms.demand_norm;
  }
  EXPECT_GT(previous_demand, 10 * 0.01 / 0.47);  // well above the demand at the paper's q0
}

TEST(Rmrc, ClipsEachJointAtItsVelocityLimitAndSaysSo) {
  const model::Model<3> m(test::paper_robot());
  const auto d = state_at(m, deg(45, -90, 45));
  RmrcConfig<3, 3> c = planar_config(0.0, 1.0);
  const TrajectorySample target = target_near(*d, Eigen::Vector3d::Zero(), 0.0, Eigen::Vector3d(3.0, -2.0, 0), 0.0);
  RmrcTerms free_terms;
  c.velocity_limit.setConstant(1e9);
  const model::JointVector<3> raw = RmrcLaw<3, 3>(c).compute(*d, target, free_terms);
  // Limits between the joints' demands: the ones above are clipped to ±limit, the others pass.
  c.velocity_limit << 0.5 * std::abs(raw(0)), 2.0 * std::abs(raw(1)), 0.9 * std::abs(raw(2));
  RmrcTerms terms;
  model::JointVector<3> demand;
  const model::JointVector<3> cmd = RmrcLaw<3, 3>(c).compute(*d, target, terms, &demand);
  EXPECT_EQ(demand, raw);
  EXPECT_EQ(cmd(0), std::copysign(c.velocity_limit(0), raw(0)));
  EXPECT_EQ(cmd(1), raw(1));
  EXPECT_EQ(cmd(2), std::copysign(c.velocity_limit(2), raw(2)));
  EXPECT_EQ(terms.clipped_joints, 2);
  EXPECT_TRUE(terms.clipped());
  EXPECT_DOUBLE_EQ(terms.demand_max_abs, raw.cwiseAbs().maxCoeff());
  EXPECT_FALSE(free_terms.clipped());
}

TEST(Rmrc, ExactlySingularJacobianStopsTheJointsAndIsFlagged) {
  const model::Model<3> m(test::paper_robot());
  auto d = state_at(m, deg(45, -90, 45));
  d->j_star.row(5).setZero();  // no joint turns Σ_E: rank 2
  const RmrcLaw<3, 3> law(planar_config(1.0, 2.0));
  const TrajectorySample target = target_near(*d, Eigen::Vector3d::Zero(), 0.0, Eigen::Vector3d(0.1, 0, 0), 0.1);
  RmrcTerms terms;
  const model::JointVector<3> cmd = law.compute(*d, target, terms);
  EXPECT_TRUE(terms.singular);
  EXPECT_LT(terms.sigma_min, 1e-15 * terms.sigma_max);  // zero up to the SVD's rounding
  EXPECT_GT(terms.condition(), 1e15);
  EXPECT_TRUE(std::isinf(terms.demand_norm));
  EXPECT_EQ(terms.clipped_joints, 3);
  EXPECT_EQ(cmd, model::JointVector<3>::Zero());
}

TEST(Rmrc, ConfigurationChecksNameWhatIsWrong) {
  RmrcConfig<3, 3> c = planar_config(1.0, 2.0);
  EXPECT_EQ(check_of(c), RmrcConfigError::kOk);
  c.task_rows = {0, 1, 6};
  EXPECT_EQ(check_of(c), RmrcConfigError::kTaskRowOutOfRange);
  c.task_rows = {0, -1, 5};
  EXPECT_EQ(check_of(c), RmrcConfigError::kTaskRowOutOfRange);
  c.task_rows = {0, 5, 1};
  EXPECT_EQ(check_of(c), RmrcConfigError::kTaskRowsNotIncreasing);
  c.task_rows = {1, 1, 5};
  EXPECT_EQ(check_of(c), RmrcConfigError::kTaskRowsNotIncreasing);
  c = planar_config(1.0, 2.0);
  c.gain(1) = -0.1;
  EXPECT_EQ(check_of(c), RmrcConfigError::kNegativeGain);
  c.gain(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(check_of(c), RmrcConfigError::kNegativeGain);
  c = planar_config(1.0, 2.0);
  c.velocity_limit(2) = 0.0;
  EXPECT_EQ(check_of(c), RmrcConfigError::kBadVelocityLimit);
  c.velocity_limit(2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(check_of(c), RmrcConfigError::kBadVelocityLimit);
  EXPECT_STREQ(to_string(RmrcConfigError::kBadVelocityLimit), "velocity limit not positive and finite");
}

TEST(Rmrc, ComputeDoesNotAllocate) {
  const model::Model<3> m3(test::paper_robot());
  const model::Model<7> m7(test::random_arm7(5));
  model::JointVector<7> q7;
  q7 << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7;
  const auto d3 = state_at(m3, deg(45, -90, 45));
  const auto d7 = state_at(m7, q7);
  RmrcConfig<7, 6> c7;
  c7.task_rows = {0, 1, 2, 3, 4, 5};
  c7.gain.setConstant(2.0);
  c7.velocity_limit.setConstant(1.5);
  const RmrcLaw<3, 3> law3(planar_config(10.0, 2.0));
  const RmrcLaw<7, 6> law7(c7);
  const TrajectorySample t3 = target_near(*d3, Eigen::Vector3d(0.1, 0, 0), 0.01, Eigen::Vector3d(0.2, 0, 0), 0.0);
  TrajectorySample t7;
  t7.position = d7->ee_position + Eigen::Vector3d(0.01, 0, 0);
  RmrcTerms terms;
  double sink = 0.0;
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 1000; ++k) {
    sink += law3.compute(*d3, t3, terms).sum();
    sink += law7.compute(*d7, t7, terms).sum();
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace ff::control
