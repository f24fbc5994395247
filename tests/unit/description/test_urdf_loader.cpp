// load_urdf(): the robots of sim/robots, hand-checked merging, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "ff/tools/description/robot_description.hpp"

namespace fd = ff::description;

namespace {

const std::string kData = FF_TEST_DATA_DIR;
const std::string kRobots = FF_ROBOTS_DIR;
constexpr double kPi = 3.14159265358979323846;

fd::RobotDescription load_ok(const std::string& path, const std::string& ee = "") {
  fd::RobotDescription r;
  std::string error;
  EXPECT_TRUE(fd::load_urdf(path, ee, r, error)) << error;
  EXPECT_TRUE(error.empty()) << error;
  return r;
}

// Loading fails and the message contains every one of `parts`.
void expect_fail(const std::string& path, std::initializer_list<const char*> parts,
                 const std::string& ee = "") {
  fd::RobotDescription r;
  std::string error;
  EXPECT_FALSE(fd::load_urdf(path, ee, r, error)) << path;
  for (const char* p : parts)
    EXPECT_NE(error.find(p), std::string::npos) << "'" << p << "' not in: " << error;
}

}  // namespace

TEST(PaperUrdf, LoadsAsThreeRevoluteJoints) {
  const auto r = load_ok(kRobots + "/paper_planar.urdf");
  EXPECT_EQ(r.name, "paper_planar");
  EXPECT_EQ(r.base_link, "base");
  ASSERT_EQ(r.joints.size(), 3u);
  const double x[3] = {1.75, 2.5, 2.5};
  for (int i = 0; i < 3; ++i) {
    const auto& j = r.joints[static_cast<std::size_t>(i)];
    EXPECT_EQ(j.name, "joint" + std::to_string(i + 1));
    EXPECT_EQ(j.child_link, "link" + std::to_string(i + 1));
    EXPECT_TRUE(j.rotation.isIdentity(1e-15));
    EXPECT_TRUE(j.translation.isApprox(Eigen::Vector3d(x[i], 0, 0), 1e-15));
    EXPECT_TRUE(j.axis.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));
    EXPECT_DOUBLE_EQ(j.effort_limit, 1e5);
  }
}

TEST(PaperUrdf, BaseAndLinks1And2AreTable1) {
  const auto r = load_ok(kRobots + "/paper_planar.urdf");
  EXPECT_DOUBLE_EQ(r.base.mass, 2000.0);
  EXPECT_TRUE(r.base.com.isZero(0.0));
  EXPECT_TRUE(r.base.inertia_com.isApprox(3587.9 * Eigen::Matrix3d::Identity(), 1e-15));
  for (int i = 0; i < 2; ++i) {
    const auto& b = r.joints[static_cast<std::size_t>(i)].body;
    EXPECT_DOUBLE_EQ(b.mass, 50.0);
    EXPECT_TRUE(b.com.isApprox(Eigen::Vector3d(1.25, 0, 0), 1e-15));
    EXPECT_TRUE(b.inertia_com.isApprox(26.2 * Eigen::Matrix3d::Identity(), 1e-15));
  }
}

TEST(PaperUrdf, Link3MergedWithObject) {
  const auto r = load_ok(kRobots + "/paper_planar.urdf");
  const auto& b = r.joints[2].body;
  // 5 kg at x = 0.25 and 100 kg at x = 0.5 + 2.0 in link 3's frame.
  EXPECT_DOUBLE_EQ(b.mass, 105.0);
  EXPECT_NEAR(b.com.x(), (5 * 0.25 + 100 * 2.5) / 105.0, 1e-14);  // 2.392857...
  EXPECT_NEAR(b.com.x(), 2.392857142857143, 1e-14);
  EXPECT_NEAR(b.com.y(), 0.0, 1e-15);
  EXPECT_NEAR(b.com.z(), 0.0, 1e-15);
  // Parallel axis: 0.23 + 200 + (5 * 100 / 105) * 2.25^2 about y and z; no offset along x.
  const double transverse = 0.23 + 200.0 + 5.0 * 100.0 / 105.0 * 2.25 * 2.25;
  EXPECT_NEAR(transverse, 224.3371428571429, 1e-12);
  EXPECT_NEAR(b.inertia_com(0, 0), 200.23, 1e-12);
  EXPECT_NEAR(b.inertia_com(1, 1), transverse, 1e-12);
  EXPECT_NEAR(b.inertia_com(2, 2), transverse, 1e-12);
  EXPECT_NEAR((b.inertia_com - b.inertia_com.diagonal().asDiagonal().toDenseMatrix()).norm(), 0.0,
              1e-12);
}

TEST(PaperUrdf, EndEffectorIsPoiOnLink3) {
  for (const std::string ee : {"", "poi"}) {  // poi is also the deepest leaf
    const auto r = load_ok(kRobots + "/paper_planar.urdf", ee);
    EXPECT_EQ(r.end_effector_frame, "poi");
    EXPECT_EQ(r.end_effector_body, 2);
    EXPECT_TRUE(r.end_effector_translation.isApprox(Eigen::Vector3d(2.5, 0, 0), 1e-15));
    EXPECT_TRUE(r.end_effector_rotation.isIdentity(1e-15));
  }
}

TEST(PaperUrdf, NamedEndEffectorOnAnotherLink) {
  const auto r = load_ok(kRobots + "/paper_planar.urdf", "link2");
  EXPECT_EQ(r.end_effector_body, 1);
  EXPECT_TRUE(r.end_effector_translation.isZero(0.0));
  const auto o = load_ok(kRobots + "/paper_planar.urdf", "object");
  EXPECT_EQ(o.end_effector_body, 2);
  EXPECT_TRUE(o.end_effector_translation.isApprox(Eigen::Vector3d(0.5, 0, 0), 1e-15));
  expect_fail(kRobots + "/paper_planar.urdf", {"paper_planar.urdf", "'nowhere'"}, "nowhere");
}

TEST(Arm7Urdf, LoadsSevenJointsWithToolOnLink7) {
  const auto r = load_ok(kRobots + "/arm7_satellite.urdf");
  ASSERT_EQ(r.joints.size(), 7u);
  EXPECT_EQ(r.end_effector_frame, "tool");
  EXPECT_EQ(r.end_effector_body, 6);
  // Axes alternate z, y, z, y, z, y, z.
  for (std::size_t i = 0; i < 7; ++i) {
    const Eigen::Vector3d expected =
        (i % 2 == 0) ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
    EXPECT_TRUE(r.joints[i].axis.isApprox(expected, 1e-15)) << i;
  }
  // Base: 500 kg, CoM offset, full inertia as written (the mount is massless).
  EXPECT_DOUBLE_EQ(r.base.mass, 500.0);
  EXPECT_TRUE(r.base.com.isApprox(Eigen::Vector3d(0.03, -0.02, 0.05), 1e-15));
  Eigen::Matrix3d ib;
  ib << 300, 4, -6, 4, 350, 3, -6, 3, 400;
  EXPECT_TRUE(r.base.inertia_com.isApprox(ib, 1e-14));
  // Joint 1 through the rotated mount: T(mount) * T(joint1 origin).
  const Eigen::Matrix3d rm = fd::rpy_to_rotation(0, 0.35, 0.15);
  EXPECT_TRUE(r.joints[0].rotation.isApprox(rm, 1e-14));
  EXPECT_TRUE(r.joints[0].translation.isApprox(
      Eigen::Vector3d(0.8, 0, 0.5) + rm * Eigen::Vector3d(0, 0, 0.1), 1e-14));
  EXPECT_TRUE(r.joints[6].rotation.isApprox(fd::rpy_to_rotation(0, 0, -kPi / 4), 1e-14));
  // Link 7 carries the 2 kg gripper and the 20 kg payload.
  EXPECT_DOUBLE_EQ(r.joints[6].body.mass, 27.0);
  EXPECT_NEAR(r.joints[6].body.com.z(), (5 * 0.05 + 2 * (0.107 + 0.06) + 20 * (0.107 + 0.12 + 0.2)) / 27.0, 1e-14);
  // Tool (the payload's CoM): 0.107 + 0.12 + 0.2 along link 7's z, turned by -pi/4 about z.
  EXPECT_TRUE(r.end_effector_translation.isApprox(Eigen::Vector3d(0, 0, 0.427), 1e-14));
  EXPECT_TRUE(r.end_effector_rotation.isApprox(fd::rpy_to_rotation(0, 0, -kPi / 4), 1e-14));
  double arm_mass = 0;
  for (const auto& j : r.joints) arm_mass += j.body.mass;
  EXPECT_DOUBLE_EQ(arm_mass, 81.0);
}

TEST(UrdfMerge, RotatedFixedChildrenAndMount) {
  const auto r = load_ok(kData + "/merge.urdf");
  // Base: 10 kg at the origin + the 2 kg panel at (0, 2, 0) with its axes turned by 90 deg about z.
  EXPECT_DOUBLE_EQ(r.base.mass, 12.0);
  EXPECT_TRUE(r.base.com.isApprox(Eigen::Vector3d(0, 1.0 / 3.0, 0), 1e-14));
  const double pa = 10.0 * 2.0 / 12.0 * 4.0;  // reduced mass x distance^2
  Eigen::Matrix3d ib = Eigen::Vector3d(1.0 + 0.2 + pa, 2.0 + 0.1, 3.0 + 0.3 + pa).asDiagonal();
  EXPECT_TRUE(r.base.inertia_com.isApprox(ib, 1e-13)) << r.base.inertia_com;
  ASSERT_EQ(r.joints.size(), 1u);
  const auto& j = r.joints[0];
  EXPECT_TRUE(j.rotation.isApprox(fd::rpy_to_rotation(kPi / 2, 0, 0), 1e-14));
  EXPECT_TRUE(j.translation.isApprox(Eigen::Vector3d(0.5, -0.2, 0), 1e-14));
  EXPECT_TRUE(j.axis.isApprox(Eigen::Vector3d::UnitZ(), 1e-15));  // "0 0 2" normalised
  EXPECT_DOUBLE_EQ(j.effort_limit, 50.0);
  EXPECT_DOUBLE_EQ(j.velocity_limit, 3.0);
  // Inertial frame pitched by 90 deg: its z becomes the body's x.
  EXPECT_DOUBLE_EQ(j.body.mass, 1.0);
  EXPECT_TRUE(j.body.com.isApprox(Eigen::Vector3d(0, 0, 0.5), 1e-15));
  EXPECT_NEAR(
      (j.body.inertia_com - Eigen::Vector3d(0.03, 0.02, 0.01).asDiagonal().toDenseMatrix()).norm(),
      0, 1e-15);
  // Default end effector: the deepest leaf (tool, two fixed joints below link1), not marker.
  EXPECT_EQ(r.end_effector_frame, "tool");
  EXPECT_EQ(r.end_effector_body, 0);
  EXPECT_TRUE(r.end_effector_translation.isApprox(
      Eigen::Vector3d(0.1 * std::cos(0.3), 0.1 * std::sin(0.3), 1), 1e-14));
  EXPECT_TRUE(r.end_effector_rotation.isApprox(fd::rpy_to_rotation(0, 0, 0.3), 1e-14));
  const auto m = load_ok(kData + "/merge.urdf", "marker");
  EXPECT_TRUE(m.end_effector_translation.isApprox(Eigen::Vector3d(0, 0, 0.5), 1e-15));
}

TEST(UrdfRpy, MatchesUrdfConvention) {
  // R = Rz(yaw) Ry(pitch) Rx(roll): the x axis after roll only stays x.
  const Eigen::Matrix3d r = fd::rpy_to_rotation(0.1, 0.2, 0.3);
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(r.isApprox(expected, 1e-15));
}

TEST(UrdfBadInput, NegativeMass) {
  expect_fail(kData + "/negative_mass.urdf",
              {"negative_mass.urdf", "link 'link2'", "mass -1", "must be > 0"});
}

TEST(UrdfBadInput, MasslessMovingBody) {
  expect_fail(kData + "/massless_body.urdf",
              {"massless_body.urdf", "'link2'", "mass 0", "must be > 0"});
}

TEST(UrdfBadInput, InertiaNotPositiveDefinite) {
  expect_fail(kData + "/bad_inertia.urdf",
              {"bad_inertia.urdf", "'link2'", "not positive definite"});
}

TEST(UrdfBadInput, YamlIsNotUrdf) {
  expect_fail(kData + "/not_urdf.yaml", {"not_urdf.yaml is not URDF: not an XML document"});
}

TEST(UrdfBadInput, GarbageIsNotUrdf) {
  expect_fail(kData + "/garbage.txt", {"garbage.txt is not URDF: not an XML document"});
}

TEST(UrdfBadInput, XmlWithoutRobotIsNotUrdf) {
  expect_fail(kData + "/not_robot.xml", {"not_robot.xml is not URDF", "<scene>"});
}

TEST(UrdfBadInput, MalformedXml) {
  expect_fail(kData + "/malformed.urdf",
              {"malformed.urdf is not URDF: not well-formed XML", "line 4"});
}

TEST(UrdfBadInput, RejectedByUrdfdom) {
  // urdfdom's own diagnosis (through console_bridge) ends up in the message, not on stderr.
  expect_fail(kData + "/missing_link.urdf", {"missing_link.urdf: is not valid URDF", "[ghost]"});
}

TEST(UrdfBadInput, BranchingTree) {
  expect_fail(kData + "/branching.urdf",
              {"branching.urdf", "branches", "'link1'", "'joint2'", "'joint2b'"});
}

TEST(UrdfBadInput, PrismaticJoint) {
  expect_fail(kData + "/prismatic.urdf", {"prismatic.urdf", "joint 'joint2'", "prismatic"});
}

TEST(UrdfBadInput, ZeroAxis) {
  expect_fail(kData + "/zero_axis.urdf", {"zero_axis.urdf", "joint 'joint2'", "zero axis"});
}

// Joint graphs that are not trees are refused before urdfdom sees them (urdfdom would link the
// cycle by shared_ptr and never free it).
TEST(UrdfBadInput, JointWithItsParentAsChild) {
  expect_fail(kData + "/self_joint.urdf",
              {"self_joint.urdf", "joint 'joint2'", "'link1' as both its parent and its child"});
}

TEST(UrdfBadInput, LinkWithTwoParents) {
  expect_fail(kData + "/two_parents.urdf",
              {"two_parents.urdf", "link 'link2' is the child of two joints", "'joint1'", "'joint2'"});
}

TEST(UrdfBadInput, LoopOfJoints) {
  expect_fail(kData + "/joint_loop.urdf", {"joint_loop.urdf", "the joints form a loop", "link '"});
}

TEST(UrdfBadInput, FileEndingInsideAUtf8Sequence) {
  // TinyXML steps over a UTF-8 sequence by its announced length, past the end of the text (found by
  // fuzz_urdf_loader under ASan): the loader pads the text, and the file is reported as malformed.
  expect_fail(kData + "/truncated_utf8.urdf", {"truncated_utf8.urdf is not URDF: not well-formed XML"});
}

TEST(UrdfBadInput, NulByte) {
  expect_fail(kData + "/nul_byte.urdf", {"nul_byte.urdf is not URDF: a NUL byte at offset "});
}

TEST(UrdfBadInput, MissingFile) {
  expect_fail(kData + "/does_not_exist.urdf", {"does_not_exist.urdf", "cannot open"});
}

TEST(UrdfBadInput, AmbiguousDefaultEndEffector) {
  // Two equally deep leaves on the tip body: the default end effector needs a name.
  expect_fail(kData + "/ambiguous_tip.urdf",
              {"ambiguous_tip.urdf", "ambiguous", "'left'", "'right'"});
  const auto r = load_ok(kData + "/ambiguous_tip.urdf", "right");
  EXPECT_EQ(r.end_effector_body, 1);
  EXPECT_TRUE(r.end_effector_translation.isApprox(Eigen::Vector3d(1, -0.1, 0), 1e-15));
}
