// The null-space term (control::NullSpaceTerm) on known configurations of a random 7-joint arm and
// of the paper robot: the projection annihilates the task (J* N* q̇ = 0), is idempotent and
// H*-orthogonal to the task space, its torque never accelerates Σ_E, the position-only task leaves
// a 4-D null space, the reaction velocity cancels the base's rotation, the term vanishes with zero
// gains, the gains are checked, and nothing allocates. Its own binary: it replaces the allocator.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include <Eigen/Dense>

#include "counting_allocator.hpp"
#include "ff/firmware/control/null_space.hpp"
#include "ff/firmware/control/tracking_law.hpp"
#include "ff/firmware/model/free_floating_model.hpp"
#include "test_robots.hpp"

namespace ff::control {
namespace {

template <int N>
std::unique_ptr<model::Data<N>> state_at(const model::Model<N>& m, const model::JointVector<N>& q) {
  auto d = std::make_unique<model::Data<N>>();
  model::BaseState base;
  base.rotation = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  base.position = Eigen::Vector3d(0.1, -0.2, 0.3);
  m.update_kinematics(*d, base, q);
  m.update_inertia(*d);
  m.update_generalized_jacobian(*d);
  m.update_reduced_inertia(*d);
  return d;
}

model::JointVector<7> arm7_q() {
  model::JointVector<7> q;
  q << 0.3, -0.5, 0.8, 1.1, -0.4, 0.6, 0.2;
  return q;
}

NullSpaceGains projected(double k, double singular_eigenvalue) {
  NullSpaceGains g;
  g.form = NullSpaceForm::kProjected;
  for (int i = 0; i < 7; ++i) g.damping[static_cast<std::size_t>(i)] = k * (1.0 + 0.1 * i);
  g.singular_eigenvalue = singular_eigenvalue;
  return g;
}

// The eigenvalues of the task rows' Λ⁻¹ = J H*⁻¹ Jᵀ, increasing (a dense reference).
Eigen::VectorXd task_eigenvalues(const model::Data<7>& d, int rows) {
  const Eigen::MatrixXd j = d.j_star.topRows(rows);
  const Eigen::MatrixXd li = j * Eigen::MatrixXd(d.h_star).inverse() * j.transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(li).eigenvalues();
}
double smallest_task_eigenvalue(const model::Data<7>& d, int rows) { return task_eigenvalues(d, rows)(0); }

TEST(NullSpace, ProjectionAnnihilatesTheTaskAndIsAProjector) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  // λ_ε far below every task eigenvalue: Λ is the exact inverse here.
  ASSERT_GT(smallest_task_eigenvalue(*d, 6), 1e3 * 1e-9);
  NullSpaceTerm<7> term(projected(10.0, 1e-9));
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kAllTaskRows));
  const model::JointMatrix<7>& n = term.projection();
  const double scale = d->j_star.norm() * n.norm();
  model::JointVector<7> dq;
  dq << 0.2, -0.1, 0.4, 0.05, -0.3, 0.7, -0.2;
  EXPECT_LT((d->j_star * n * dq).norm(), 1e-13 * scale * dq.norm());  // J* N* q̇ = 0
  EXPECT_LT((n * n - n).norm(), 1e-12 * n.norm());                     // idempotent
  EXPECT_NEAR(n.trace(), 1.0, 1e-10);                                  // rank 7 − 6
  // H*-orthogonal: task-space motion J̄ ẋ and null-space motion N* q̇ have no kinetic coupling,
  // J̄ᵀ H* N* = 0, and H* N* is symmetric (so N*ᵀ H* = H* N*, which the torque uses).
  const model::JointMatrix<7> hn = d->h_star * n;
  EXPECT_LT((term.inverse().transpose() * hn).norm(), 1e-12 * term.inverse().norm() * hn.norm());
  EXPECT_LT((hn - hn.transpose()).norm(), 1e-12 * hn.norm());
  // J̄ is a generalized inverse of J*: J* J̄ = E.
  EXPECT_LT((d->j_star * term.inverse() - model::Matrix6::Identity()).norm(), 1e-10);
}

TEST(NullSpace, ProjectedTorqueNeverAcceleratesTheEndEffectorAndDampsTheNullSpace) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  const NullSpaceGains g = projected(20.0, 1e-9);
  NullSpaceTerm<7> term(g);
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kAllTaskRows));
  model::JointVector<7> dq;
  dq << -0.3, 0.2, 0.1, -0.5, 0.4, 0.0, 0.6;
  NullSpaceTerms<7> t;
  const model::JointVector<7> tau = term.compute(*d, dq, model::Vector3::Zero(), t);
  EXPECT_EQ(tau, t.torque);
  // The acceleration it causes, H*⁻¹ τ_n, is in the null space: J* H*⁻¹ τ_n = 0.
  const model::JointVector<7> acc = d->h_star.llt().solve(tau);
  EXPECT_LT((d->j_star * acc).norm(), 1e-12 * d->j_star.norm() * acc.norm());
  // It is −N* K N* q̇, and it dissipates: q̇ᵀ τ_n = −(N* q̇)ᵀ H* K (N* q̇)... ≤ 0.
  model::JointVector<7> k;
  for (int i = 0; i < 7; ++i) k(i) = g.damping[static_cast<std::size_t>(i)];
  const model::JointVector<7> expected = -(term.projection() * k.asDiagonal() * term.projection() * dq);
  EXPECT_LT((acc - expected).norm(), 1e-10 * expected.norm());
  EXPECT_LT(dq.dot(tau), 0.0);
  EXPECT_LT((t.null_velocity - term.projection() * dq).norm(), 1e-15);
  EXPECT_EQ(t.reaction_velocity, model::JointVector<7>::Zero());
  // A joint motion that is all task motion (J̄ ẋ) gets no torque.
  model::Vector6 xdot;
  xdot << 0.1, -0.2, 0.05, 0.3, 0.0, -0.1;
  const model::JointVector<7> task_motion = term.inverse() * xdot;
  EXPECT_LT(term.compute(*d, task_motion, model::Vector3::Zero(), t).norm(), 1e-10 * tau.norm());
}

TEST(NullSpace, JointDampingIsMassWeighted) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceGains g = projected(5.0, 0.01);
  g.form = NullSpaceForm::kJointDamping;
  const NullSpaceTerm<7> term(g);
  model::JointVector<7> dq;
  dq << 0.1, 0.2, -0.3, 0.4, -0.5, 0.6, -0.7;
  model::JointVector<7> k;
  for (int i = 0; i < 7; ++i) k(i) = g.damping[static_cast<std::size_t>(i)];
  NullSpaceTerms<7> t;
  const model::JointVector<7> tau = term.compute(*d, dq, model::Vector3::Zero(), t);
  EXPECT_LT((tau + d->h_star * k.cwiseProduct(dq)).norm(), 1e-12 * tau.norm());
}

TEST(NullSpace, PositionOnlyTaskLeavesFourDimensions) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceTerm<7> term(projected(10.0, 1e-9));
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kPositionRows));
  const model::JointMatrix<7>& n = term.projection();
  EXPECT_NEAR(n.trace(), 4.0, 1e-10);
  EXPECT_LT((d->j_star.topRows<3>() * n).norm(), 1e-13 * d->j_star.norm() * n.norm());
  EXPECT_LT((n * n - n).norm(), 1e-12 * n.norm());
  EXPECT_EQ(term.task_jacobian().bottomRows<3>(), (Eigen::Matrix<double, 3, 7>::Zero()));
}

// The paper robot: planar, 3 joints and 3 task rows of 6 (v_z, ω_x, ω_y of J* are zero). Away from
// singularities there is no null space at all: N* = 0, so the term is zero whatever the gains.
TEST(NullSpace, ThePaperRobotHasNoNullSpaceAwayFromSingularities) {
  const model::Model<3> m(test::paper_robot());
  model::JointVector<3> q(0.785, -1.571, 0.785);
  const auto d = state_at(m, q);
  NullSpaceGains g;
  g.form = NullSpaceForm::kProjected;
  g.damping = {30.0, 30.0, 30.0};
  g.singular_eigenvalue = 1e-6;
  NullSpaceTerm<3> term(g);
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kAllTaskRows));
  EXPECT_LT(term.projection().norm(), 1e-9);
  NullSpaceTerms<3> t;
  const model::JointVector<3> dq(0.3, -0.2, 0.5);
  EXPECT_LT(term.compute(*d, dq, model::Vector3::Zero(), t).norm(), 1e-7 * (d->h_star * dq).norm());
}

// Near a singularity the damped Λ counts the direction Σ_E is losing as self-motion: the
// projection is no longer exact there, and its weight falls continuously with the eigenvalue.
TEST(NullSpace, BelowTheThresholdTheLostDirectionIsDampedToo) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  const Eigen::VectorXd lambda = task_eigenvalues(*d, 6);
  const double smallest = lambda(0);
  const double threshold = 10.0 * smallest;
  NullSpaceTerm<7> exact(projected(10.0, 1e-3 * smallest));
  NullSpaceTerm<7> damped(projected(10.0, threshold));
  ASSERT_TRUE(exact.update_projection(*d, TrackingGains::kAllTaskRows));
  ASSERT_TRUE(damped.update_projection(*d, TrackingGains::kAllTaskRows));
  // An eigenvalue λ below λ_ε is weighted (λ/λ_ε)² instead of 1: N* keeps 1 − (λ/λ_ε)² of that
  // direction (99 % of the smallest), so its trace grows by that and it stops annihilating J*.
  double kept = 0.0;
  for (int i = 0; i < 6; ++i)
    if (lambda(i) < threshold) kept += 1.0 - (lambda(i) / threshold) * (lambda(i) / threshold);
  ASSERT_GE(kept, 0.99);
  EXPECT_NEAR(damped.projection().trace() - exact.projection().trace(), kept, 1e-6);
  EXPECT_GT((d->j_star * damped.projection()).norm(), 1e-3 * d->j_star.norm());
  NullSpaceTerms<7> t;
  (void)damped.compute(*d, model::JointVector<7>::Zero(), model::Vector3::Zero(), t);
  EXPECT_TRUE(t.damped);
  EXPECT_TRUE(damped.damped());
  EXPECT_FALSE(exact.damped());
  // Just above the smallest eigenvalue it is damped, just below it exact: the Cholesky test of
  // Λ⁻¹ − λ_ε E sits exactly on the eigenvalue.
  NullSpaceTerm<7> just_below(projected(10.0, 0.999 * smallest));
  NullSpaceTerm<7> just_above(projected(10.0, 1.001 * smallest));
  ASSERT_TRUE(just_below.update_projection(*d, TrackingGains::kAllTaskRows));
  ASSERT_TRUE(just_above.update_projection(*d, TrackingGains::kAllTaskRows));
  EXPECT_FALSE(just_below.damped());
  EXPECT_TRUE(just_above.damped());
  // Either side of it the projection is continuous: the damped weight is (λ/λ_ε)² ≈ 1 there.
  EXPECT_LT((just_below.projection() - just_above.projection()).norm(), 1e-2 * exact.projection().norm());
}

TEST(NullSpace, ReactionVelocityCancelsTheBaseRotationOfThePositionTask) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceGains g = projected(10.0, 1e-9);
  g.reaction = true;
  g.attitude_gain = 2.0;
  g.reaction_damping = 1e-6;
  NullSpaceTerm<7> term(g);
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kPositionRows));
  // Joint rates of pure task motion, and an attitude error to turn back.
  const Eigen::Vector3d v(0.1, -0.05, 0.08);
  const model::JointVector<7> dq = term.inverse().leftCols<3>() * v;
  const Eigen::Vector3d e_phi(0.01, -0.02, 0.005);
  NullSpaceTerms<7> t;
  (void)term.compute(*d, dq, e_phi, t);
  const Eigen::Matrix<double, 3, 7> j_omega = -d->h_b_inv_h_bm.bottomRows<3>();
  // With q̇_r added the base turns at K_φ e_φ (toward its reference), and Σ_E moves as before.
  const Eigen::Vector3d omega = j_omega * (dq + t.reaction_velocity);
  EXPECT_LT((omega - g.attitude_gain * e_phi).norm(), 1e-6 * (j_omega * dq).norm());
  EXPECT_LT((d->j_star.topRows<3>() * t.reaction_velocity).norm(), 1e-12 * t.reaction_velocity.norm());
  // It is the base twist the model gives at zero momentum.
  const model::Vector6 base = m.base_twist_from_momentum(*d, model::MomentumState{}, dq + t.reaction_velocity);
  EXPECT_LT((base.tail<3>() - omega).norm(), 1e-12);
  // And the torque drives the null-space velocity toward q̇_r: from rest in the null space it
  // accelerates along N* K q̇_r.
  const model::JointVector<7> acc = d->h_star.llt().solve(t.torque);
  EXPECT_GT(acc.dot(t.reaction_velocity), 0.0);
}

// A 6-D task with 7 joints: a 1-D null space, so A = J_ω N* has rank 1 and only one component of
// the base's rotation can be cancelled (the damped least squares takes the nearest).
TEST(NullSpace, ReactionVelocityOfASixDimensionalTaskIsTheNearest) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceGains g = projected(10.0, 1e-9);
  g.reaction = true;
  g.reaction_damping = 1e-6;
  NullSpaceTerm<7> term(g);
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kAllTaskRows));
  const Eigen::Matrix<double, 3, 7> j_omega = -d->h_b_inv_h_bm.bottomRows<3>();
  const Eigen::Matrix<double, 3, 7> a = j_omega * term.projection();
  const Eigen::MatrixXd a_dense = a;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a_dense, Eigen::ComputeFullU);
  EXPECT_LT(svd.singularValues()(1), 1e-12 * svd.singularValues()(0));
  model::Vector6 xdot;
  xdot << 0.1, -0.05, 0.08, 0.1, 0.2, -0.1;
  const model::JointVector<7> dq = term.inverse() * xdot;
  NullSpaceTerms<7> t;
  (void)term.compute(*d, dq, model::Vector3::Zero(), t);
  const Eigen::Vector3d before = j_omega * dq;
  const Eigen::Vector3d after = j_omega * (dq + t.reaction_velocity);
  // What is left is the part of the rotation outside the range of A: orthogonal to it.
  const Eigen::Vector3d u = svd.matrixU().col(0);
  EXPECT_LT(std::abs(u.dot(after)), 1e-6 * before.norm());
  EXPECT_LT(after.norm(), before.norm());
}

TEST(NullSpace, TheTermVanishesWithZeroGains) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceGains g = projected(0.0, 0.01);
  g.reaction = true;
  g.attitude_gain = 3.0;
  EXPECT_FALSE(null_space_active<7>(g));
  NullSpaceTerm<7> term(g);
  ASSERT_TRUE(term.update_projection(*d, TrackingGains::kAllTaskRows));
  NullSpaceTerms<7> t;
  model::JointVector<7> dq;
  dq << 1, -1, 1, -1, 1, -1, 1;
  EXPECT_EQ(term.compute(*d, dq, Eigen::Vector3d(0.1, 0.2, 0.3), t), model::JointVector<7>::Zero());
  g.form = NullSpaceForm::kNone;
  g.damping.fill(5.0);
  EXPECT_FALSE(null_space_active<7>(g));
  g.form = NullSpaceForm::kJointDamping;
  EXPECT_TRUE(null_space_active<7>(g));
}

TEST(NullSpace, GainsOutOfRangeAreRefused) {
  EXPECT_TRUE(null_space_gains_valid<7>(NullSpaceGains{}));
  EXPECT_TRUE(null_space_gains_valid<7>(projected(20.0, 0.01)));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto refused = [](void (*change)(NullSpaceGains&)) {
    NullSpaceGains g = projected(20.0, 0.01);
    change(g);
    return !null_space_gains_valid<7>(g);
  };
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.damping[2] = -1.0; }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.damping[3] = std::numeric_limits<double>::infinity(); }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.damping[7] = 1.0; }));  // a joint the arm does not have
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.singular_eigenvalue = 0.0; }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.attitude_gain = -0.5; }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.reaction_damping = 0.0; }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) {
    g.form = NullSpaceForm::kJointDamping;
    g.reaction = true;
  }));
  EXPECT_TRUE(refused([](NullSpaceGains& g) { g.form = static_cast<NullSpaceForm>(7); }));
  NullSpaceGains g = projected(20.0, 0.01);
  g.attitude_gain = nan;
  EXPECT_FALSE(null_space_gains_valid<7>(g));
  EXPECT_STREQ(to_string(NullSpaceForm::kProjected), "projected");
}

TEST(NullSpace, NothingAllocates) {
  const model::Model<7> m(test::random_arm7(3));
  const auto d = state_at(m, arm7_q());
  NullSpaceGains g = projected(20.0, 0.01);
  g.reaction = true;
  g.attitude_gain = 1.0;
  auto term = std::make_unique<NullSpaceTerm<7>>(g);
  auto t = std::make_unique<NullSpaceTerms<7>>();
  model::JointVector<7> dq;
  dq << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7;
  g_allocations = 0;
  g_counting = true;
  bool ok = true;
  for (int k = 0; k < 100; ++k) {
    ok = term->update_projection(*d, k % 2 == 0 ? TrackingGains::kAllTaskRows : TrackingGains::kPositionRows) && ok;
    dq(k % 7) += term->compute(*d, dq, Eigen::Vector3d(0.01, 0.0, -0.01), *t)(0) * 1e-9;
  }
  g_counting = false;
  EXPECT_TRUE(ok);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace ff::control
