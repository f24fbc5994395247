#pragma once
// Robots built in code for the firmware's unit tests (the integration tests load the URDFs instead).
#include <random>

#include <Eigen/Geometry>

#include "ff/firmware/model/model_params.hpp"

namespace ff::test {

inline Eigen::Matrix3d diagonal_inertia(double i) { return i * Eigen::Matrix3d::Identity(); }

// The paper's planar robot (Table 1), object merged into link 3, Σ_E at the object's CoM.
inline model::ModelParams<3> paper_robot() {
  model::ModelParams<3> p;
  p.base.mass = 2000.0;
  p.base.inertia_com = diagonal_inertia(3587.9);
  const double length[3] = {2.5, 2.5, 0.5};
  const double mass[3] = {50.0, 50.0, 5.0};
  const double inertia[3] = {26.2, 26.2, 0.23};
  for (std::size_t i = 0; i < 3; ++i) {
    p.joint_placement[i].translation = (i == 0) ? Eigen::Vector3d(1.75, 0, 0) : Eigen::Vector3d(length[i - 1], 0, 0);
    p.joint_axis[i] = Eigen::Vector3d::UnitZ();
    p.link[i].mass = mass[i];
    p.link[i].com = Eigen::Vector3d(length[i] / 2, 0, 0);
    p.link[i].inertia_com = diagonal_inertia(inertia[i]);
  }
  // Object: 100 kg, I 200, CoM 2.0 m beyond the tip of link 3 (x = 2.5 in link 3's frame).
  model::BodyInertia& l3 = p.link[2];
  const Eigen::Vector3d object_com(2.5, 0, 0);
  const double m = l3.mass + 100.0;
  const Eigen::Vector3d com = (l3.mass * l3.com + 100.0 * object_com) / m;
  auto shift = [](double mass_, const Eigen::Vector3d& r) {
    return mass_ * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
  };
  l3.inertia_com = l3.inertia_com + shift(l3.mass, l3.com - com) + diagonal_inertia(200.0) + shift(100.0, object_com - com);
  l3.mass = m;
  l3.com = com;
  p.end_effector.translation = object_com;
  return p;
}

// A non-planar 7-joint arm with random (but physical) parameters, base CoM off the base origin.
inline model::ModelParams<7> random_arm7(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_rotation = [&] {
    return Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  };
  auto random_inertia = [&](double scale) {
    const Eigen::Matrix3d r = random_rotation();
    const Eigen::Vector3d principal(scale * (1.0 + 0.5 * u(rng)), scale * (1.0 + 0.5 * u(rng)), scale * (1.0 + 0.5 * u(rng)));
    // Triangle inequality keeps the tensor physical.
    Eigen::Vector3d d = principal;
    d.z() = std::min(d.z(), d.x() + d.y() - 1e-3);
    return Eigen::Matrix3d(r * d.asDiagonal() * r.transpose());
  };
  model::ModelParams<7> p;
  p.base.mass = 500.0;
  p.base.com = Eigen::Vector3d(0.03, -0.02, 0.05);
  p.base.inertia_com = random_inertia(300.0);
  for (std::size_t i = 0; i < 7; ++i) {
    p.joint_placement[i].rotation = random_rotation();
    p.joint_placement[i].translation = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.4;
    p.joint_axis[i] = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    p.link[i].mass = 8.0 + 4.0 * u(rng);
    p.link[i].com = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.2;
    p.link[i].inertia_com = random_inertia(0.3);
  }
  p.end_effector.translation = Eigen::Vector3d(0.1, 0.0, 0.15);
  p.end_effector.rotation = random_rotation();
  return p;
}

}  // namespace ff::test
