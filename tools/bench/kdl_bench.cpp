// Orocos KDL side by side with the project's model, on the same 7-joint chain: the arm of
// sim/robots/arm7_satellite.urdf as a fixed-base chain from its base link, built from the same
// RobotDescription the firmware's ModelParams<7> come from (fixed links merged, so the inertias are
// the ones of H_m). Segment i is URDF's joint i: the joint rotates about its axis through the
// joint frame's origin, the tip frame is the child link's frame, and the link's inertia is given
// about its CoM in that frame (as kdl_parser builds it). A last fixed segment carries Σ_E, for FK and
// the Jacobian; the dynamics chain stops at the last link (KDL does no extra work on it).
//
// Before anything is timed, on 16 random configurations:
//   ChainDynParam::JntToMass        == H_m      (the fixed-base joint-space inertia)
//   ChainDynParam::JntToCoriolis    == c_m at zero base twist (the fixed-base Coriolis/centrifugal term)
//   ChainFkSolverPos_recursive      == p_E, R_E from update_kinematics (base at the identity)
//   ChainJntToJacSolver             == J_m      (reference point p_E, Σ_I axes, [v; ω])
// each to 1e-9 relative to the largest entry; the program exits with a message if any is off.
//
// Each pair is timed from the joint state, and the project's side always does at least KDL's work:
//   mass:      update_kinematics + update_body_inertias + update_composite_inertia: the composite-
//              rigid-body pass, which builds H_b and H_bm with H_m (the base elimination H_b⁻¹ H_bm
//              that update_inertia adds is no part of H_m; it is timed apart, model/base_elimination)
//   coriolis:  update_kinematics + update_body_inertias + update_bias (which also gives c_b)
//   fk:        update_kinematics (poses, CoMs and axes of every link and Σ_E)
//   jacobian:  update_kinematics + update_generalized_jacobian (which also gives J_b and J*)
#include "bench_registry.hpp"

#ifdef FF_HAVE_KDL
#include <benchmark/benchmark.h>

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "bench_common.hpp"

namespace ff::bench {
namespace {

constexpr int kN = 7;
constexpr double kTolerance = 1e-9;

KDL::Vector to_kdl(const Eigen::Vector3d& v) { return KDL::Vector(v.x(), v.y(), v.z()); }
KDL::Rotation to_kdl(const Eigen::Matrix3d& r) {
  return KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0), r(2, 1), r(2, 2));
}

KDL::Chain build_chain(const description::RobotDescription& robot, bool with_end_effector) {
  KDL::Chain chain;
  for (const description::Joint& j : robot.joints) {
    const KDL::Frame placement(to_kdl(j.rotation), to_kdl(j.translation));
    const KDL::Joint joint(j.name, placement.p, placement.M * to_kdl(j.axis), KDL::Joint::RotAxis);
    const Eigen::Matrix3d& i = j.body.inertia_com;
    const KDL::RigidBodyInertia inertia(j.body.mass, to_kdl(j.body.com),
                                        KDL::RotationalInertia(i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2), i(1, 2)));
    chain.addSegment(KDL::Segment(j.child_link, joint, placement, inertia));
  }
  if (with_end_effector)
    chain.addSegment(KDL::Segment(robot.end_effector_frame, KDL::Joint(KDL::Joint::Fixed),
                                  KDL::Frame(to_kdl(robot.end_effector_rotation), to_kdl(robot.end_effector_translation))));
  return chain;
}

struct KdlFixture {
  explicit KdlFixture(const description::Scenario& s)
      : robot(s.robot),
        model(model_params_or_die<kN>(s.robot)),
        dyn_chain(build_chain(robot, false)),
        kin_chain(build_chain(robot, true)),
        dyn(dyn_chain, KDL::Vector::Zero()),
        fk(kin_chain),
        jac_solver(kin_chain),
        q(kN), dq(kN), coriolis(kN), mass(kN), jac(kN) {}

  description::RobotDescription robot;
  model::Model<kN> model;
  model::Data<kN> d;
  model::BaseState base;  // the identity: Σ_I is the base link's frame, as KDL's chain root
  model::JointVector<kN> ff_q = model::JointVector<kN>::Zero(), ff_dq = model::JointVector<kN>::Zero();
  KDL::Chain dyn_chain, kin_chain;
  KDL::ChainDynParam dyn;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac_solver;
  KDL::JntArray q, dq, coriolis;
  KDL::JntSpaceInertiaMatrix mass;
  KDL::Frame tip;
  KDL::Jacobian jac;

  void set_state(const model::JointVector<kN>& qv, const model::JointVector<kN>& dqv) {
    ff_q = qv;
    ff_dq = dqv;
    for (int i = 0; i < kN; ++i) {
      q(static_cast<unsigned>(i)) = qv(i);
      dq(static_cast<unsigned>(i)) = dqv(i);
    }
  }
};

double relative_error(const Eigen::MatrixXd& ff, const Eigen::MatrixXd& kdl) {
  const double scale = std::max(ff.cwiseAbs().maxCoeff(), 1e-300);
  return (ff - kdl).cwiseAbs().maxCoeff() / scale;
}

// Checks the four pairs on random configurations; returns the worst relative errors.
std::array<double, 4> check(KdlFixture& f) {
  std::mt19937 rng(20240904);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-1.0, 1.0);
  std::array<double, 4> worst{};
  for (int trial = 0; trial < 16; ++trial) {
    model::JointVector<kN> q, dq;
    for (int i = 0; i < kN; ++i) {
      q(i) = angle(rng);
      dq(i) = rate(rng);
    }
    f.set_state(q, dq);
    f.model.update_kinematics(f.d, f.base, q);
    f.model.update_inertia(f.d);
    f.model.update_generalized_jacobian(f.d);
    f.model.update_bias(f.d, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), dq);
    auto timed = std::make_unique<model::Data<kN>>();  // H_m by the timed path alone
    f.model.update_kinematics(*timed, f.base, q);
    f.model.update_body_inertias(*timed);
    f.model.update_composite_inertia(*timed);
    if (timed->h_m != f.d.h_m) die("H_m of the composite-rigid-body pass differs from update_inertia's");
    if (f.dyn.JntToMass(f.q, f.mass) < 0 || f.dyn.JntToCoriolis(f.q, f.dq, f.coriolis) < 0 ||
        f.fk.JntToCart(f.q, f.tip) < 0 || f.jac_solver.JntToJac(f.q, f.jac) < 0)
      die("a KDL solver returned an error");
    Eigen::Matrix<double, 3, 4> pose_kdl, pose_ff;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pose_kdl(r, c) = f.tip.M(static_cast<unsigned>(r), static_cast<unsigned>(c));
      pose_kdl(r, 3) = f.tip.p(static_cast<unsigned>(r));
    }
    pose_ff << f.d.ee_rotation, f.d.ee_position;
    const std::array<double, 4> e = {relative_error(f.d.h_m, f.mass.data), relative_error(f.d.c_m, f.coriolis.data),
                                     relative_error(pose_ff, pose_kdl), relative_error(f.d.j_m, f.jac.data)};
    for (std::size_t k = 0; k < e.size(); ++k) worst[k] = std::max(worst[k], e[k]);
  }
  return worst;
}

template <typename T>
void touch(T& x) {
  benchmark::DoNotOptimize(&x);
  benchmark::ClobberMemory();
}

// Prints the check's worst relative differences (and gives them to the benchmark's context); stops
// the program if any is above the tolerance.
void report_check(const std::array<double, 4>& worst) {
  const char* what[4] = {"H_m vs JntToMass", "c_m vs JntToCoriolis", "p_E,R_E vs ChainFkSolverPos_recursive",
                         "J_m vs ChainJntToJacSolver"};
  const char* key[4] = {"kdl_check_mass", "kdl_check_coriolis", "kdl_check_fk", "kdl_check_jacobian"};
  bool ok = true;
  for (int k = 0; k < 4; ++k) {
    char text[96];
    std::snprintf(text, sizeof text, "%.3g", worst[static_cast<std::size_t>(k)]);
    std::printf("KDL check (16 random configurations, %s): max relative difference %s%s\n", what[k], text,
                worst[static_cast<std::size_t>(k)] <= kTolerance ? "" : "  <-- above 1e-9");
    benchmark::AddCustomContext(key[k], text);
    ok = ok && worst[static_cast<std::size_t>(k)] <= kTolerance;
  }
  if (!ok) die("the KDL chain and the project's model disagree (see above): the comparison would be meaningless");
  std::fflush(stdout);
}

// The timed pieces, each pair's KDL side before the project's, on the fixture's joint state.
void add_timed_pieces(KdlFixture* p) {
  add_piece("vs_kdl/mass/kdl", [p] {
    touch(p->q);
    p->dyn.JntToMass(p->q, p->mass);
    touch(p->mass);
  });
  add_piece("vs_kdl/mass/freefloat", [p] {
    touch(p->ff_q);
    p->model.update_kinematics(p->d, p->base, p->ff_q);
    p->model.update_body_inertias(p->d);
    p->model.update_composite_inertia(p->d);
    touch(p->d);
  });
  add_piece("vs_kdl/coriolis/kdl", [p] {
    touch(p->q);
    p->dyn.JntToCoriolis(p->q, p->dq, p->coriolis);
    touch(p->coriolis);
  });
  add_piece("vs_kdl/coriolis/freefloat", [p] {
    const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
    touch(p->ff_q);
    p->model.update_kinematics(p->d, p->base, p->ff_q);
    p->model.update_body_inertias(p->d);
    p->model.update_bias(p->d, zero, zero, p->ff_dq);
    touch(p->d);
  });
  add_piece("vs_kdl/fk/kdl", [p] {
    touch(p->q);
    p->fk.JntToCart(p->q, p->tip);
    touch(p->tip);
  });
  add_piece("vs_kdl/fk/freefloat", [p] {
    touch(p->ff_q);
    p->model.update_kinematics(p->d, p->base, p->ff_q);
    touch(p->d);
  });
  add_piece("vs_kdl/jacobian/kdl", [p] {
    touch(p->q);
    p->jac_solver.JntToJac(p->q, p->jac);
    touch(p->jac);
  });
  add_piece("vs_kdl/jacobian/freefloat", [p] {
    touch(p->ff_q);
    p->model.update_kinematics(p->d, p->base, p->ff_q);
    p->model.update_generalized_jacobian(p->d);
    touch(p->d);
  });
}

}  // namespace

std::vector<KdlPair> kdl_pairs() {
  return {
      {"H_m: JntToMass", "vs_kdl/mass/kdl", "vs_kdl/mass/freefloat"},
      {"c_m: JntToCoriolis", "vs_kdl/coriolis/kdl", "vs_kdl/coriolis/freefloat"},
      {"FK: ChainFkSolverPos_recursive", "vs_kdl/fk/kdl", "vs_kdl/fk/freefloat"},
      {"J_m: ChainJntToJacSolver", "vs_kdl/jacobian/kdl", "vs_kdl/jacobian/freefloat"},
  };
}

void register_kdl_benchmarks() {
  static KdlFixture f(load_scenario_or_die(source_path(scenario_file(kN))));
  if (f.dyn_chain.getNrOfJoints() != kN) die("the KDL chain does not have 7 joints");
  report_check(check(f));

  // A configuration away from zero for the timing.
  model::JointVector<kN> q, dq;
  for (int i = 0; i < kN; ++i) {
    q(i) = 0.3 + 0.2 * i;
    dq(i) = 0.1 * (i % 3) - 0.05;
  }
  f.set_state(q, dq);
  KdlFixture* p = &f;
  p->model.update_kinematics(p->d, p->base, p->ff_q);
  p->model.update_inertia(p->d);  // update_generalized_jacobian reads H_b⁻¹ H_bm for J*
  add_timed_pieces(p);
}

}  // namespace ff::bench

#else  // no KDL

namespace ff::bench {
std::vector<KdlPair> kdl_pairs() { return {}; }
void register_kdl_benchmarks() {}
}  // namespace ff::bench

#endif
