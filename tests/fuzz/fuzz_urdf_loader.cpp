// The URDF loader of tools/description: arbitrary bytes as a URDF file (the end effector taken
// from the chain's tip, or named by a leading comment "<!--ee=LINK-->").
// Properties: load_urdf() returns true with a description that satisfies what it documents (at
// least one joint; unit, finite joint axes; positive masses and positive definite inertias about
// the CoM for the base and every moving body; finite placements and rotation matrices; the end
// effector in range), or false with an error that names the file ("<file>..."); never a crash, a
// hang or an exception.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "ff/tools/description/robot_description.hpp"
#include "fuzz_common.hpp"

namespace d = ff::description;

namespace {

void check_inertial(const d::Inertial& in, const std::string& what) {
  FF_PROPERTY(in.mass > 0.0 && std::isfinite(in.mass), what + ": mass " + std::to_string(in.mass));
  FF_PROPERTY(in.com.allFinite() && in.inertia_com.allFinite(), what + ": non-finite CoM or inertia");
  FF_PROPERTY((in.inertia_com - in.inertia_com.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + in.inertia_com.cwiseAbs().maxCoeff()),
              what + ": inertia not symmetric");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(in.inertia_com);
  FF_PROPERTY(es.eigenvalues().minCoeff() > 0.0, what + ": inertia not positive definite");
}

void check_rotation(const Eigen::Matrix3d& r, const std::string& what) {
  FF_PROPERTY(r.allFinite(), what + ": non-finite rotation");
  FF_PROPERTY((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9, what + ": not a rotation");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string ee;
  if (text.compare(0, 7, "<!--ee=") == 0) {
    const std::size_t end = text.find("-->");
    if (end != std::string::npos) ee = text.substr(7, end - 7);
  }
  const auto path = ff::fuzz::scratch_dir() / "robot.urdf";
  ff::fuzz::write_file(path, data, size);
  d::RobotDescription r;
  std::string error;
  const bool ok = d::load_urdf(path.string(), ee, r, error);
  if (!ok) {
    FF_PROPERTY(error.compare(0, path.string().size(), path.string()) == 0 && error.size() > path.string().size() + 2,
                "the error does not name the file: '" + error + "'");
    return 0;
  }
  FF_PROPERTY(!r.joints.empty(), "a robot without joints");
  FF_PROPERTY(r.source_file == path.string(), "source_file " + r.source_file);
  check_inertial(r.base, "base");
  for (std::size_t i = 0; i < r.joints.size(); ++i) {
    const d::Joint& j = r.joints[i];
    const std::string what = "joint " + std::to_string(i) + " '" + j.name + "'";
    FF_PROPERTY(j.axis.allFinite() && std::abs(j.axis.norm() - 1.0) < 1e-9, what + ": axis not unit");
    FF_PROPERTY(j.translation.allFinite(), what + ": non-finite placement");
    check_rotation(j.rotation, what);
    check_inertial(j.body, what + " body");
  }
  FF_PROPERTY(r.end_effector_body >= -1 && r.end_effector_body < static_cast<int>(r.joints.size()),
              "end effector body " + std::to_string(r.end_effector_body));
  FF_PROPERTY(!r.end_effector_frame.empty(), "no end-effector frame");
  FF_PROPERTY(ee.empty() || r.end_effector_frame == ee, "asked for '" + ee + "', got '" + r.end_effector_frame + "'");
  FF_PROPERTY(r.end_effector_translation.allFinite(), "non-finite end-effector placement");
  check_rotation(r.end_effector_rotation, "end effector");
  return 0;
}
