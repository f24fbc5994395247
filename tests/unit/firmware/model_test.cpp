// The firmware's model checked against itself by independent routes: kinetic energy from finite
// differences of body motion against the assembled inertia H, momentum round trips, Jacobians
// against finite differences of the kinematics, and the power identity ẋᵀc = ½ ẋᵀḢẋ for the bias.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/firmware/model/sin_cos.hpp"
#include "test_robots.hpp"

namespace ff::model {
namespace {

template <int N>
struct State {
  BaseState base;
  JointVector<N> q;
  Vector6 x_b;  // [v_0; ω_0]
  JointVector<N> dq;
};

template <int N>
State<N> random_state(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  State<N> s;
  s.base.position = Vector3(u(rng), u(rng), u(rng));
  s.base.rotation = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  for (int i = 0; i < N; ++i) s.q(i) = 3.0 * u(rng);
  for (int i = 0; i < 6; ++i) s.x_b(i) = 0.3 * u(rng);
  for (int i = 0; i < N; ++i) s.dq(i) = u(rng);
  s.base.velocity = s.x_b.template head<3>();
  s.base.angular_velocity = s.x_b.template tail<3>();
  return s;
}

// The state moved along its velocity by h (base rotation by the exponential map).
template <int N>
State<N> moved(const State<N>& s, double h) {
  State<N> out = s;
  out.base.position += h * s.x_b.template head<3>();
  const Vector3 w = s.x_b.template tail<3>();
  if (w.norm() > 0) out.base.rotation = Eigen::AngleAxisd(h * w.norm(), w.normalized()).toRotationMatrix() * s.base.rotation;
  out.q += h * s.dq;
  return out;
}

Vector3 rotation_log(const Matrix3& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

template <int N>
double kinetic_energy_by_differences(const Model<N>& model, const State<N>& s) {
  const double h = 1e-6;
  Data<N> plus, minus;
  model.update_kinematics(plus, moved(s, h).base, moved(s, h).q);
  model.update_kinematics(minus, moved(s, -h).base, moved(s, -h).q);
  double energy = 0.0;
  for (int b = 0; b <= N; ++b) {
    const auto j = static_cast<std::size_t>(b);
    const double mass = b == 0 ? model.params().base.mass : model.params().link[j - 1].mass;
    const Vector3 c_plus = plus.body_com[j] + plus.body_origin[0];
    const Vector3 c_minus = minus.body_com[j] + minus.body_origin[0];
    const Vector3 v = (c_plus - c_minus) / (2 * h);
    const Vector3 w = rotation_log(plus.body_rotation[j] * minus.body_rotation[j].transpose()) / (2 * h);
    Data<N> mid;
    model.update_kinematics(mid, s.base, s.q);
    model.update_inertia(mid);
    energy += 0.5 * mass * v.squaredNorm() + 0.5 * w.dot(mid.body_inertia[j] * w);
  }
  return energy;
}

template <int N>
void check_inertia_against_energy(const ModelParams<N>& params, unsigned seed) {
  const Model<N> model(params);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 5; ++trial) {
    const State<N> s = random_state<N>(rng);
    Data<N> d;
    model.update_kinematics(d, s.base, s.q);
    model.update_inertia(d);
    Eigen::Matrix<double, 6 + N, 6 + N> h;
    h << d.h_b, d.h_bm, d.h_bm.transpose(), d.h_m;
    Eigen::Matrix<double, 6 + N, 1> x;
    x << s.x_b, s.dq;
    const double from_h = 0.5 * x.dot(h * x);
    const double from_motion = kinetic_energy_by_differences(model, s);
    EXPECT_NEAR(from_h, from_motion, 1e-7 * from_motion) << "trial " << trial;
    EXPECT_LT((h - h.transpose()).cwiseAbs().maxCoeff(), 1e-9 * h.cwiseAbs().maxCoeff());
  }
}

TEST(Model, InertiaMatchesKineticEnergyPaperRobot) { check_inertia_against_energy<3>(test::paper_robot(), 1); }
TEST(Model, InertiaMatchesKineticEnergyArm7) { check_inertia_against_energy<7>(test::random_arm7(7), 2); }

TEST(Model, TotalMassOfPaperRobot) {
  const Model<3> model(test::paper_robot());
  EXPECT_DOUBLE_EQ(model.total_mass(), 2000.0 + 50.0 + 50.0 + 5.0 + 100.0);
}

template <int N>
void check_momentum_round_trip(const ModelParams<N>& params, unsigned seed) {
  const Model<N> model(params);
  std::mt19937 rng(seed);
  const State<N> s = random_state<N>(rng);
  Data<N> d;
  model.update_kinematics(d, s.base, s.q);
  model.update_inertia(d);
  const MomentumState m = model.momentum(d, s.base.velocity, s.base.angular_velocity, s.dq);
  const Vector6 x_b = model.base_twist_from_momentum(d, m, s.dq);
  EXPECT_LT((x_b - s.x_b).norm(), 1e-12 * (1.0 + s.x_b.norm()));
  // Zero momentum: the base twist is −H_b⁻¹ H_bm dq, and the end-effector twist is J* dq.
  const Vector6 x0 = model.base_twist_from_momentum(d, MomentumState{}, s.dq);
  const MomentumState zero = model.momentum(d, x0.template head<3>(), x0.template tail<3>(), s.dq);
  EXPECT_LT(zero.linear.norm() + zero.angular.norm(), 1e-9);
  model.update_generalized_jacobian(d);
  const Vector6 twist = model.end_effector_twist(d, x0.template head<3>(), x0.template tail<3>(), s.dq);
  EXPECT_LT((twist - d.j_star * s.dq).norm(), 1e-12 * (1.0 + twist.norm()));
}

template <int N>
void check_base_solve(const ModelParams<N>& params, unsigned seed) {
  const Model<N> model(params);
  std::mt19937 rng(seed);
  const State<N> s = random_state<N>(rng);
  Data<N> d;
  model.update_kinematics(d, s.base, s.q);
  model.update_inertia(d);
  for (int trial = 0; trial < 6; ++trial) {
    Vector6 b = Vector6::Zero();
    b(trial) = 1.0;
    b += 0.3 * s.x_b;
    const Vector6 x = model.solve_base(d, b);
    EXPECT_LT((d.h_b * x - b).norm(), 1e-12 * b.norm());
  }
  // H_b⁻¹ H_bm column by column.
  EXPECT_LT((d.h_b * d.h_b_inv_h_bm - d.h_bm).norm(), 1e-12 * d.h_bm.norm());
}

TEST(Model, ClosedFormBaseSolvePaperRobot) { check_base_solve<3>(test::paper_robot(), 21); }
TEST(Model, ClosedFormBaseSolveArm7) { check_base_solve<7>(test::random_arm7(22), 23); }

TEST(Model, MomentumRoundTripPaperRobot) { check_momentum_round_trip<3>(test::paper_robot(), 3); }
TEST(Model, MomentumRoundTripArm7) { check_momentum_round_trip<7>(test::random_arm7(8), 4); }

template <int N>
void check_fixed_base_jacobian(const ModelParams<N>& params, unsigned seed) {
  const Model<N> model(params);
  std::mt19937 rng(seed);
  State<N> s = random_state<N>(rng);
  s.x_b.setZero();
  const double h = 1e-6;
  Data<N> d, plus, minus;
  model.update_kinematics(d, s.base, s.q);
  model.update_inertia(d);
  model.update_generalized_jacobian(d);
  model.update_kinematics(plus, moved(s, h).base, moved(s, h).q);
  model.update_kinematics(minus, moved(s, -h).base, moved(s, -h).q);
  const Vector3 v = (plus.ee_position - minus.ee_position) / (2 * h);
  const Vector3 w = rotation_log(plus.ee_rotation * minus.ee_rotation.transpose()) / (2 * h);
  const Vector6 twist = d.j_m * s.dq;
  EXPECT_LT((twist.template head<3>() - v).norm(), 1e-7 * v.norm());
  EXPECT_LT((twist.template tail<3>() - w).norm(), 1e-7 * w.norm());
}

TEST(Model, FixedBaseJacobianMatchesFiniteDifferencesPaper) { check_fixed_base_jacobian<3>(test::paper_robot(), 5); }
TEST(Model, FixedBaseJacobianMatchesFiniteDifferencesArm7) { check_fixed_base_jacobian<7>(test::random_arm7(9), 6); }

// Energy balance of H ẍ + c = F: dT/dt = ẋᵀF, and dT/dt = ẋᵀHẍ + ½ẋᵀḢẋ, so ẋᵀc = ½ẋᵀḢẋ.
template <int N>
void check_bias_power(const ModelParams<N>& params, unsigned seed) {
  const Model<N> model(params);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 5; ++trial) {
    const State<N> s = random_state<N>(rng);
    const double h = 1e-6;
    auto full_inertia = [&](const State<N>& st) {
      Data<N> d;
      model.update_kinematics(d, st.base, st.q);
      model.update_inertia(d);
      Eigen::Matrix<double, 6 + N, 6 + N> m;
      m << d.h_b, d.h_bm, d.h_bm.transpose(), d.h_m;
      return m;
    };
    const Eigen::Matrix<double, 6 + N, 6 + N> h_dot = (full_inertia(moved(s, h)) - full_inertia(moved(s, -h))) / (2 * h);
    Data<N> d;
    model.update_kinematics(d, s.base, s.q);
    model.update_inertia(d);
    model.update_bias(d, s.base.velocity, s.base.angular_velocity, s.dq);
    Eigen::Matrix<double, 6 + N, 1> x, c;
    x << s.x_b, s.dq;
    c << d.c_b, d.c_m;
    const double lhs = x.dot(c);
    const double rhs = 0.5 * x.dot(h_dot * x);
    EXPECT_NEAR(lhs, rhs, 1e-6 * (std::abs(rhs) + c.norm() * x.norm())) << "trial " << trial;
  }
}

TEST(Model, BiasSatisfiesPowerIdentityPaper) { check_bias_power<3>(test::paper_robot(), 10); }
TEST(Model, BiasSatisfiesPowerIdentityArm7) { check_bias_power<7>(test::random_arm7(11), 12); }

TEST(Model, ReducedInertiaIsSymmetricPositiveDefinite) {
  const Model<7> model(test::random_arm7(13));
  std::mt19937 rng(14);
  const State<7> s = random_state<7>(rng);
  Data<7> d;
  model.update_kinematics(d, s.base, s.q);
  model.update_inertia(d);
  model.update_reduced_inertia(d);
  EXPECT_EQ((d.h_star - d.h_star.transpose()).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::SelfAdjointEigenSolver<JointMatrix<7>> eig(d.h_star);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  // Eliminating the free base can only reduce the apparent inertia: H* <= H_m.
  const Eigen::SelfAdjointEigenSolver<JointMatrix<7>> diff(d.h_m - d.h_star);
  EXPECT_GE(diff.eigenvalues().minCoeff(), -1e-9);
}

// The model's own sin/cos (model/sin_cos.hpp) against the C library's, in units of the last place of
// the C library's value: within 2.5 ulp for joint angles (|x| <= 100 rad; 1.5 measured against long
// double), within 3.5 up to the reduction's limit, and the C library's own values beyond it.
TEST(SinCos, MatchesTheCLibrary) {
  auto ulps = [](double got, double ref) {
    const double ulp = std::nextafter(std::fabs(ref), std::numeric_limits<double>::infinity()) - std::fabs(ref);
    return std::fabs(got - ref) / std::max(ulp, std::numeric_limits<double>::denorm_min());
  };
  double worst_small = 0.0, worst_large = 0.0;
  auto check = [&](double x) {
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    const double e = std::max(ulps(s, std::sin(x)), ulps(c, std::cos(x)));
    double& worst = std::fabs(x) <= 100.0 ? worst_small : worst_large;
    worst = std::max(worst, e);
  };
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> joint(-4.0, 4.0), wide(-100.0, 100.0);
  std::uniform_real_distribution<double> large(-kSinCosReducedLimit, kSinCosReducedLimit);
  for (int i = 0; i < 200000; ++i) {
    check(joint(rng));
    check(wide(rng));
    check(large(rng));
  }
  // Around every multiple of π/4 in ±100 rad (quadrant edges, sin or cos near zero), a few ulps either side.
  for (int k = -127; k <= 127; ++k) {
    double up = k * (M_PI / 4), down = up;
    for (int t = 0; t < 8; ++t) {
      check(up);
      check(down);
      up = std::nextafter(up, 1e300);
      down = std::nextafter(down, -1e300);
    }
  }
  for (double x : {0.0, -0.0, 1e-300, -1e-300, 1e-9, M_PI, -M_PI, M_PI / 2, kSinCosReducedLimit}) check(x);
  EXPECT_LE(worst_small, 2.5);
  EXPECT_LE(worst_large, 3.5);
  EXPECT_GT(worst_small, 0.0);  // the comparison compared something
  // Beyond the limit, and for NaN and infinities: the C library's values.
  for (double x : {1.5e5, -3e7, 1e300}) {
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    EXPECT_EQ(s, std::sin(x)) << x;
    EXPECT_EQ(c, std::cos(x)) << x;
  }
  for (double x : {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN()}) {
    double s = 0.0, c = 0.0;
    sin_cos(x, s, c);
    EXPECT_TRUE(std::isnan(s) && std::isnan(c)) << x;
  }
}

// Every kind of joint the kinematics tells apart: coordinate axes of both signs (x, y, z), a general
// axis, placements that are the identity, a rotation about the joint's own axis, or anything else.
ModelParams<7> every_joint_kind() {
  ModelParams<7> p = test::random_arm7(41);
  using Eigen::AngleAxisd;
  const Vector3 x = Vector3::UnitX(), y = Vector3::UnitY(), z = Vector3::UnitZ();
  const Vector3 axes[7] = {z, -y, x, -z, Vector3(1, -2, 0.5).normalized(), -x, y};
  // Rotations about a coordinate axis written out, so that the other entries are exactly 0 and 1.
  auto about = [](int k, double angle) {
    Matrix3 m = Matrix3::Identity();
    const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
    m(k1, k1) = m(k2, k2) = std::cos(angle);
    m(k2, k1) = std::sin(angle);
    m(k1, k2) = -std::sin(angle);
    return m;
  };
  const Matrix3 placements[7] = {AngleAxisd(0.7, Vector3(1, 1, 0).normalized()).toRotationMatrix(),  // general
                                 Matrix3::Identity(),
                                 about(0, 0.3),   // about the axis
                                 about(2, -2.2),  // about the (negative) axis
                                 about(1, 0.4),   // general axis, placement about a coordinate axis
                                 about(1, 0.9),   // about another axis than the joint's
                                 Matrix3::Identity()};
  for (std::size_t i = 0; i < 7; ++i) {
    p.joint_axis[i] = axes[i];
    p.joint_placement[i].rotation = placements[i];
  }
  return p;
}

TEST(Model, KinematicsOfEveryJointKindMatchesAngleAxis) {
  const ModelParams<7> p = every_joint_kind();
  const Model<7> model(p);
  std::mt19937 rng(42);
  for (int trial = 0; trial < 20; ++trial) {
    const State<7> s = random_state<7>(rng);
    Data<7> d;
    model.update_kinematics(d, s.base, s.q);
    // The straightforward chain: R_{i+1} = R_i R_p AngleAxis(q_i, a_i), o_{i+1} = o_i + R_i t_p.
    Matrix3 r = s.base.rotation;
    Vector3 o = s.base.position;
    for (std::size_t i = 0; i < 7; ++i) {
      const Matrix3 joint = r * p.joint_placement[i].rotation;
      o += r * p.joint_placement[i].translation;
      r = joint * Eigen::AngleAxisd(s.q(static_cast<int>(i)), p.joint_axis[i]).toRotationMatrix();
      EXPECT_LT((d.body_rotation[i + 1] - r).cwiseAbs().maxCoeff(), 1e-14) << "joint " << i;
      EXPECT_LT((d.joint_axis[i] - joint * p.joint_axis[i]).norm(), 1e-14) << "joint " << i;
      EXPECT_LT((d.body_origin[i + 1] - o).norm(), 1e-14) << "joint " << i;
      EXPECT_LT((d.joint_offset[i] - (o - s.base.position)).norm(), 1e-14) << "joint " << i;
      EXPECT_LT((d.body_com[i + 1] - (o - s.base.position + r * p.link[i].com)).norm(), 1e-14) << "joint " << i;
    }
    EXPECT_LT((d.ee_rotation - r * p.end_effector.rotation).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((d.ee_position - (o + r * p.end_effector.translation)).norm(), 1e-14);
  }
}

TEST(Model, InertiaMatchesKineticEnergyEveryJointKind) { check_inertia_against_energy<7>(every_joint_kind(), 43); }
TEST(Model, BiasSatisfiesPowerIdentityEveryJointKind) { check_bias_power<7>(every_joint_kind(), 44); }
TEST(Model, ClosedFormBaseSolveEveryJointKind) { check_base_solve<7>(every_joint_kind(), 45); }
TEST(Model, FixedBaseJacobianMatchesFiniteDifferencesEveryJointKind) {
  check_fixed_base_jacobian<7>(every_joint_kind(), 46);
}
TEST(Model, MomentumRoundTripEveryJointKind) { check_momentum_round_trip<7>(every_joint_kind(), 47); }

}  // namespace
}  // namespace ff::model
