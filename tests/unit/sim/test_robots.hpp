#pragma once
// Robots for the simulator tests, and a classical (non-spatial) reference for kinematics,
// momentum, energy and Newton-Euler inverse dynamics, written independently of sim/dynamics.
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ff/sim/dynamics/floating_base.hpp"
#include "ff/sim/dynamics/plant_model.hpp"

namespace ff::sim::test {

// The planar 3-link robot of the paper (Table 1), with the 100 kg object merged into link 3.
PlantModel paper_planar_robot();
// q0 = (45°, -90°, 45°).
Eigen::VectorXd paper_q0();
// The paper robot at q0, moving: dq = (0.02, -0.01, 0.03) rad/s, the base twist of zero momentum.
PlantState paper_moving_start(const PlantModel& m);
// A non-planar 7-joint arm with offsets, tilted joint frames and full inertia tensors.
PlantModel seven_joint_arm();
// A base with two 3-joint arms (a tree): parents -1, 0, 1, -1, 3, 4.
PlantModel dual_arm_tree();

// Classical reference, every quantity in Σ_I.
struct ClassicalBody {
  Eigen::Matrix3d rot;    // body to Σ_I
  Eigen::Vector3d pos;    // body origin
  Eigen::Vector3d omega;  // angular velocity
  Eigen::Vector3d vel;    // velocity of the body point at the origin
  Eigen::Vector3d axis;   // joint axis in Σ_I (bodies >= 1)
};
std::vector<ClassicalBody> classical_kinematics(const PlantModel& m, const PlantState& s);
Momentum classical_momentum(const PlantModel& m, const PlantState& s);
double classical_kinetic_energy(const PlantModel& m, const PlantState& s);

// Newton-Euler inverse dynamics with the given (classical) accelerations. Returns the wrench
// [force; moment about the base origin] that would have to act on the base from outside (zero for
// a free-floating robot) and the joint torques.
void classical_inverse_dynamics(const PlantModel& m, const PlantState& s, const PlantAcceleration& a,
                                Eigen::Matrix<double, 6, 1>& base_wrench, Eigen::VectorXd& tau);

// Full (6+N)x(6+N) mass matrix for generalised velocities (base_velocity, base_angular_velocity, dq),
// by polarisation of the classical kinetic energy.
Eigen::MatrixXd classical_mass_matrix(const PlantModel& m, const PlantState& s);

// Inertia of a body about its CoM with the parallel-axis theorem (d: CoM offset).
Eigen::Matrix3d parallel_axis(const Eigen::Matrix3d& ic, double mass, const Eigen::Vector3d& d);

}  // namespace ff::sim::test
