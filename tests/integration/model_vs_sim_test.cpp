// The firmware's model against the independent simulator, on the URDF robots:
// H* and C* against what the simulator's ABA implies, momentum, and J* against finite differences
// of the end-effector pose along a zero-momentum motion integrated by the simulator.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/Geometry>

#include "ff/firmware/model/free_floating_model.hpp"
#include "ff/sim/dynamics/plant.hpp"
#include "robots.hpp"

namespace ff {
namespace {

template <int N>
struct Pair {
  model::ModelParams<N> params;
  sim::PlantModel plant;
};

template <int N>
Pair<N> load(const description::RobotDescription& robot) {
  Pair<N> p;
  std::string error;
  EXPECT_TRUE(description::to_model_params<N>(robot, p.params, error)) << error;
  p.plant = description::to_plant_model(robot);
  return p;
}

sim::PlantState random_state(int n, std::mt19937& rng, bool zero_momentum, const sim::FloatingBaseDynamics& dyn) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  sim::PlantState s;
  s.base_position = Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.base_attitude = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
  s.base_velocity = 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.base_angular_velocity = 0.2 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  s.q = 2.0 * Eigen::VectorXd::NullaryExpr(n, [&] { return u(rng); });
  s.dq = 0.5 * Eigen::VectorXd::NullaryExpr(n, [&] { return u(rng); });
  if (zero_momentum) dyn.set_base_twist_for_momentum(s, sim::Momentum{});
  return s;
}

template <int N>
model::BaseState base_of(const sim::PlantState& s) {
  model::BaseState b;
  b.position = s.base_position;
  b.rotation = s.base_attitude.toRotationMatrix();
  b.velocity = s.base_velocity;
  b.angular_velocity = s.base_angular_velocity;
  return b;
}

double relative(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / b.norm(); }

template <int N>
void check_reduced_dynamics(const description::RobotDescription& robot, unsigned seed) {
  const Pair<N> p = load<N>(robot);
  const model::Model<N> fw(p.params);
  const sim::FloatingBaseDynamics dyn(p.plant);
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 10; ++trial) {
    const sim::PlantState s = random_state(N, rng, trial % 2 == 0, dyn);
    Eigen::MatrixXd h_sim;
    Eigen::VectorXd c_sim;
    dyn.reduced_dynamics(s, h_sim, c_sim);
    model::Data<N> d;
    const model::BaseState base = base_of<N>(s);
    const model::JointVector<N> q = s.q, dq = s.dq;
    fw.update_kinematics(d, base, q);
    fw.update_inertia(d);
    fw.update_reduced_inertia(d);
    fw.update_bias(d, base.velocity, base.angular_velocity, dq);
    EXPECT_LT(relative(d.h_star, h_sim), 1e-9) << "H*, trial " << trial;
    EXPECT_LT(relative(d.c_star, c_sim), 1e-9) << "C*, trial " << trial;
    const model::MomentumState m_fw = fw.momentum(d, base.velocity, base.angular_velocity, dq);
    const sim::Momentum m_sim = dyn.momentum(s);
    const double scale = 1.0 + m_sim.linear.norm() + m_sim.angular.norm();
    EXPECT_LT((m_fw.linear - m_sim.linear).norm() / scale, 1e-12) << "P, trial " << trial;
    EXPECT_LT((m_fw.angular - m_sim.angular).norm() / scale, 1e-12) << "L, trial " << trial;
    // Σ_E: the same frame on both sides.
    const sim::FramePose ee = dyn.end_effector_pose(s);
    EXPECT_LT((d.ee_position - ee.position).norm(), 1e-12);
    EXPECT_LT((d.ee_rotation - ee.rotation).norm(), 1e-12);
  }
}

TEST(ModelVsSim, ReducedDynamicsAndMomentumPaperRobot) { check_reduced_dynamics<3>(test::paper_robot(), 1); }
TEST(ModelVsSim, ReducedDynamicsAndMomentumArm7) { check_reduced_dynamics<7>(test::arm7(), 2); }

// [v_E; ω_E] = J* dq on a zero-momentum motion: compare with central differences of Σ_E's pose,
// moving forward and backward by h with the ideal velocity drive (base by momentum conservation).
template <int N>
void check_generalized_jacobian(const description::RobotDescription& robot, unsigned seed) {
  const Pair<N> p = load<N>(robot);
  const model::Model<N> fw(p.params);
  const sim::FloatingBaseDynamics dyn(p.plant);
  std::mt19937 rng(seed);
  const double h = 1e-4;
  for (int trial = 0; trial < 5; ++trial) {
    const sim::PlantState s = random_state(N, rng, true, dyn);
    sim::PlantConfig config;
    config.physics_dt = h / 10;
    config.drive.kind = sim::DriveKind::kVelocityIdeal;
    config.drive.torque_limit = Eigen::VectorXd::Constant(N, 1e9);
    sim::Plant forward(p.plant, config, s), backward(p.plant, config, s);
    forward.advance(h, s.dq);
    backward.advance(h, -s.dq);
    const sim::FramePose a = dyn.end_effector_pose(forward.state());
    const sim::FramePose b = dyn.end_effector_pose(backward.state());
    const Eigen::Vector3d v = (a.position - b.position) / (2 * h);
    const Eigen::AngleAxisd turn(a.rotation * b.rotation.transpose());
    const Eigen::Vector3d w = turn.angle() * turn.axis() / (2 * h);

    model::Data<N> d;
    fw.update_kinematics(d, base_of<N>(s), s.q);
    fw.update_inertia(d);
    fw.update_generalized_jacobian(d);
    const model::JointVector<N> dq = s.dq;
    const model::Vector6 twist = d.j_star * dq;
    EXPECT_LT((twist.template head<3>() - v).norm() / v.norm(), 1e-6) << "J_L, trial " << trial;
    EXPECT_LT((twist.template tail<3>() - w).norm() / w.norm(), 1e-6) << "J_A, trial " << trial;
  }
}

TEST(ModelVsSim, GeneralizedJacobianMatchesFiniteDifferencesPaperRobot) {
  check_generalized_jacobian<3>(test::paper_robot(), 3);
}
TEST(ModelVsSim, GeneralizedJacobianMatchesFiniteDifferencesArm7) { check_generalized_jacobian<7>(test::arm7(), 4); }

}  // namespace
}  // namespace ff
