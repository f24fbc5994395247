#pragma once
// Floating-base rigid-body dynamics of a PlantModel, in spatial vector algebra (Featherstone).
// Host code: dynamic sizes and the heap are allowed here, but not in the per-step paths: every
// query works in a workspace preallocated by the constructor, so the const member functions of one
// object must not be called from several threads at once. No gravity, no external forces.
#include <cstdint>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ff/sim/dynamics/plant_model.hpp"
#include "ff/sim/dynamics/spatial.hpp"

namespace ff::sim {

// The full state. Base quantities refer to the origin of Σ_B; velocities are in Σ_I.
struct PlantState {
  Eigen::Vector3d base_position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond base_attitude = Eigen::Quaterniond::Identity();  // Σ_B to Σ_I, unit
  Eigen::Vector3d base_velocity = Eigen::Vector3d::Zero();            // of Σ_B's origin, in Σ_I
  Eigen::Vector3d base_angular_velocity = Eigen::Vector3d::Zero();    // in Σ_I
  Eigen::VectorXd q;
  Eigen::VectorXd dq;
};

// Time derivative of a PlantState's velocities.
struct PlantAcceleration {
  Eigen::Vector3d base_linear = Eigen::Vector3d::Zero();   // d/dt of base_velocity (Σ_I)
  Eigen::Vector3d base_angular = Eigen::Vector3d::Zero();  // d/dt of base_angular_velocity (Σ_I)
  Eigen::VectorXd ddq;
};

struct Momentum {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();   // P, in Σ_I
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();  // L about the inertial origin, in Σ_I
};

struct FramePose {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // frame to Σ_I
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      // in Σ_I
};

class FloatingBaseDynamics {
 public:
  explicit FloatingBaseDynamics(PlantModel model);

  [[nodiscard]] const PlantModel& model() const { return model_; }
  [[nodiscard]] int joint_count() const { return static_cast<int>(model_.joints.size()); }

  // Forward dynamics by the articulated-body algorithm: accelerations under joint torques tau.
  [[nodiscard]] PlantAcceleration forward_dynamics(const PlantState& s, const Eigen::VectorXd& tau) const;
  // The same into `out`, without allocating once out.ddq has N elements.
  void forward_dynamics(const PlantState& s, const Eigen::VectorXd& tau, PlantAcceleration& out) const;

  // The momentum of the last state asked for is kept: the same state again (bit for bit) returns
  // it without recomputing (the run log and the ideal velocity drive ask at the same state).
  [[nodiscard]] Momentum momentum(const PlantState& s) const;
  [[nodiscard]] double kinetic_energy(const PlantState& s) const;
  // Sets the base twist so that the system has momentum m, given q and dq.
  void set_base_twist_for_momentum(PlantState& s, const Momentum& m) const;

  [[nodiscard]] FramePose end_effector_pose(const PlantState& s) const;
  // end_effector_pose(s) and momentum(s) together, from one kinematics pass (the same numbers).
  void pose_and_momentum(const PlantState& s, FramePose& pose, Momentum& m) const;
  // Linear and angular velocity of Σ_E in Σ_I.
  void end_effector_twist(const PlantState& s, Eigen::Vector3d& v, Eigen::Vector3d& w) const;
  // Position and velocity of the base CoM in Σ_I.
  [[nodiscard]] Eigen::Vector3d base_com_position(const PlantState& s) const;
  [[nodiscard]] Eigen::Vector3d base_com_velocity(const PlantState& s) const;
  // Origins of every joint frame, then of Σ_E, in Σ_I (for drawing the robot).
  [[nodiscard]] std::vector<Eigen::Vector3d> skeleton_points(const PlantState& s) const;

  // The joint-space dynamics with the base eliminated, as the simulator sees them: the joint
  // accelerations obey H*(q) ddq + C*(q, dq, base twist) = tau. Built by the ABA: C* from one pass
  // at tau = 0, the columns of H*^-1 from N torque-only passes over the same articulated inertias.
  // Used by tests to check the firmware's model and by the ideal velocity drive to report torques.
  void reduced_dynamics(const PlantState& s, Eigen::MatrixXd& h_star, Eigen::VectorXd& c_star) const;

 private:
  // The algorithms work in *aligned* body frames: every body frame turned about its origin so that
  // its joint's axis is z (the base keeps its own frame). Then the motion subspace of a joint is
  // e_z, U = I^A S is a column of I^A, D one of its entries, and the rotation of a joint frame by q
  // is fixed_rot * Rz(q). Poses and twists reported outside are those of the model's frames.

  using Sym3 = spatial::Sym3;
  // Constants of body b (0: the base; b >= 1: the child of joint b - 1), set by the constructor.
  struct Body {
    std::size_t parent = 0;
    double mass = 0.0;
    Eigen::Vector3d h = Eigen::Vector3d::Zero();  // mass * CoM, aligned frame
    Sym3 ibar;                                    // rotational inertia about the frame origin
    // The rigid-body inertia's other blocks as the ABA starts from them: B = h~ and C = m 1.
    Eigen::Matrix3d h_skew = Eigen::Matrix3d::Zero();
    Sym3 mass_sym;
    // Rotation of the (aligned) child frame in the parent's aligned frame: fixed_rot * Rz(q).
    Eigen::Matrix3d fixed_rot = Eigen::Matrix3d::Identity();
    bool fixed_identity = true;                   // fixed_rot is exactly the identity
    Eigen::Vector3d t = Eigen::Vector3d::Zero();  // child origin in the parent's aligned frame
    Eigen::Matrix3d align = Eigen::Matrix3d::Identity();  // aligned axes in the model's body frame
  };
  // Per-evaluation quantities of body b, in its aligned frame.
  struct BodyVars {
    spatial::JointRotation jr;                              // fixed_rot Rz(q)
    std::uint64_t jr_q_bits = 0;                            // the q of jr, bit for bit, if jr_valid
    bool jr_valid = false;
    Eigen::Vector3d w = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();    // spatial velocity
    Eigen::Vector3d cw = Eigen::Vector3d::Zero(), cv = Eigen::Vector3d::Zero();  // v x S dq
    Sym3 ia_a, ia_c;                                        // articulated inertia [A B; B^T C]
    Eigen::Matrix3d ia_b = Eigen::Matrix3d::Zero();
    Eigen::Vector3d pn = Eigen::Vector3d::Zero(), pf = Eigen::Vector3d::Zero();  // bias force
    Eigen::Vector3d ut = Eigen::Vector3d::Zero(), ub = Eigen::Vector3d::Zero();  // U = I^A S
    double dinv = 0.0, u = 0.0;                             // 1/D, tau - S^T p^A
    Eigen::Vector3d aw = Eigen::Vector3d::Zero(), av = Eigen::Vector3d::Zero();  // acceleration
    Eigen::Matrix3d prot = Eigen::Matrix3d::Identity();     // pose in Σ_I (if poses were asked for)
    Eigen::Vector3d ppos = Eigen::Vector3d::Zero();
    double sub_mass = 0.0;                                  // the subtree's rigid-body inertia
    Eigen::Vector3d sub_h = Eigen::Vector3d::Zero();
    Sym3 sub_i;
  };
  struct Workspace {
    std::vector<BodyVars> body;
    Eigen::Matrix3d r0 = Eigen::Matrix3d::Identity();  // base attitude as a rotation matrix
    double base_ld[6][6] = {};                         // LDL^T of the base's articulated inertia
    double base_dinv[6] = {};
    // set_base_twist_for_momentum: the system's composite rigid-body inertia about the base origin
    // (mass, first moment, the CoM inertia's LDL^T) and the momentum due to dq, in base
    // coordinates: functions of q and dq only, kept for the last ones.
    bool twist_cache_valid = false;
    Eigen::VectorXd twist_cache_q, twist_cache_dq;
    double sys_mass = 0.0;
    Eigen::Vector3d sys_h = Eigen::Vector3d::Zero();
    double jc_ld[3][3] = {}, jc_dinv[3] = {};
    Eigen::Vector3d h_dq_n = Eigen::Vector3d::Zero(), h_dq_f = Eigen::Vector3d::Zero();
    // momentum()'s cache: the last state's numbers (state_key) and its momentum.
    bool momentum_valid = false;
    std::vector<double> momentum_key, state_key;
    Momentum momentum;
    Eigen::VectorXd tau;                 // reduced_dynamics' torques and matrices
    Eigen::MatrixXd h_inv, h_sym, h_tmp;
    Eigen::VectorXd ddq0;
    Eigen::LDLT<Eigen::MatrixXd> h_ldlt;
    PlantAcceleration acc;
  };

  // Sets every body's joint rotation jr and, with `velocities`, w, v (the base's from s, or zero with
  // zero_base_twist), with `poses` also prot and ppos (the base at s's pose, or at Σ_I with
  // base_identity).
  void compute_kinematics(const PlantState& s, bool base_identity, bool zero_base_twist, bool velocities,
                          bool poses) const;
  // The articulated-body algorithm. aba_inertias: kinematics, articulated inertias and bias forces
  // for torques tau (leaves to root) and the factors of the base's articulated inertia.
  // aba_accelerations: the base's acceleration and the joints' (root to leaves) into out; with
  // velocity_terms false the velocity-product accelerations are left out (for the response to
  // torques alone, after aba_torque_bias).
  void aba_inertias(const PlantState& s, const Eigen::VectorXd& tau) const;
  // aba_inertias' steps: velocities, rigid-body inertias and velocity bias forces (root to leaves);
  // articulated inertias and bias forces (leaves to root); the factors of the base's.
  void aba_velocity_pass(const PlantState& s) const;
  void aba_inertia_pass(const Eigen::VectorXd& tau) const;
  void factor_base_inertia() const;
  void aba_accelerations(bool velocity_terms, Eigen::VectorXd& ddq) const;
  // Bias forces of torques tau alone (no velocity terms), with the inertias of the last aba_inertias.
  void aba_torque_bias(const Eigen::VectorXd& tau) const;
  // Momentum of every subtree about its root's origin, in its coordinates, into pn/pf; needs v.
  void subtree_momenta() const;
  // The system's momentum in Σ_I from the velocities of the last kinematics at s, kept in the
  // momentum cache under ws_.state_key (which momentum_cached(s) has set to s).
  Momentum momentum_of_kinematics(const PlantState& s) const;
  // True if momentum() was last computed at s, bit for bit; sets ws_.state_key to s.
  bool momentum_cached(const PlantState& s) const;
  // Σ_E's pose from the poses of the last kinematics.
  FramePose end_effector_pose_of_kinematics() const;
  // Sizes the workspace for the model's joints (the constructor's last step).
  void allocate_workspace();
  // x.jr = fixed_rot Rz(q) of body b, unless it holds that q already.
  void set_joint_rotation(std::size_t b, double q) const;
  // set_base_twist_for_momentum's cache (Workspace::sys_mass .. twist_cache_valid) for s's q and dq.
  void cache_composite_inertia(const PlantState& s) const;

  PlantModel model_;
  std::vector<Body> bodies_;
  Eigen::Matrix3d ee_rot_ = Eigen::Matrix3d::Identity();  // Σ_E in its body's aligned frame
  Eigen::Vector3d ee_pos_ = Eigen::Vector3d::Zero();
  mutable Workspace ws_;
};

}  // namespace ff::sim
