// A user's URDF with mesh geometry (OBJ and STL, package:// URIs), as the official
// franka_description has, loads into the twin.

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"

namespace vfas::twin {
namespace {

namespace fs = std::filesystem;
using vfas::test::ThrowsWithMessage;

// A cube of side 2 * h, as OBJ.
void WriteCubeObj(const fs::path& path, double h) {
  std::ofstream out(path);
  for (int i = 0; i < 8; ++i) {
    out << "v " << ((i & 1) ? h : -h) << " " << ((i & 2) ? h : -h) << " " << ((i & 4) ? h : -h) << "\n";
  }
  out << "f 1 3 4 2\nf 5 6 8 7\nf 1 2 6 5\nf 3 7 8 4\nf 1 5 7 3\nf 2 4 8 6\n";
}

// A tetrahedron, as ASCII STL.
void WriteTetraStl(const fs::path& path, double s) {
  const double v[4][3] = {{0, 0, 0}, {s, 0, 0}, {0, s, 0}, {0, 0, s}};
  const int f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::ofstream out(path);
  out << "solid tetra\n";
  for (const auto& t : f) {
    out << " facet normal 0 0 0\n  outer loop\n";
    for (int k : t) out << "   vertex " << v[k][0] << " " << v[k][1] << " " << v[k][2] << "\n";
    out << "  endloop\n endfacet\n";
  }
  out << "endsolid tetra\n";
}

const char* kUrdf = R"(<?xml version="1.0"?>
<robot name="toy">
  <link name="base">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://toy_description/meshes/cube.obj"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="1" effort="50"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="0.001" iyy="0.004" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.1 0 0"/><geometry><mesh filename="../meshes/cube.obj" scale="2 2 2"/></geometry>
      <material name="red"><color rgba="1 0 0 1"/></material></visual>
    <collision><origin xyz="0.1 0 0"/><geometry><mesh filename="package://toy_description/meshes/tetra.stl"/></geometry></collision>
  </link>
  <joint name="tip_joint" type="fixed"><parent link="arm"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
  <link name="tip"/>
  <joint name="f1" type="prismatic">
    <parent link="arm"/><child link="finger1"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
  </joint>
  <link name="finger1">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.01 0.01 0.04"/></geometry></collision>
  </link>
  <joint name="f2" type="prismatic">
    <parent link="arm"/><child link="finger2"/><origin xyz="0.3 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.04" velocity="0.2" effort="70"/>
  </joint>
  <link name="finger2">
    <inertial><mass value="0.02"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.01 0.01 0.04"/></geometry></collision>
  </link>
</robot>
)";

TEST(UrdfMeshTest, LoadsMeshGeometryThroughPackageAndRelativePaths) {
  const fs::path root = fs::temp_directory_path() / ("vfas_urdf_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path package = root / "toy_description";
  fs::create_directories(package / "meshes");
  fs::create_directories(package / "urdf");
  WriteCubeObj(package / "meshes" / "cube.obj", 0.05);
  WriteTetraStl(package / "meshes" / "tetra.stl", 0.05);
  std::ofstream(package / "urdf" / "toy.urdf") << kUrdf;

  SimWorld world({});
  RobotConfig config;
  config.urdf_path = (package / "urdf" / "toy.urdf").string();
  config.q_initial = {0.5};
  config.finger_joints = {"f1", "f2"};
  config.acceleration_limits = {5.0};
  SimRobot robot(world, config);
  EXPECT_EQ(robot.num_joints(), 1);
  // FK of the massless tip frame: 0.2 up, then 0.3 along the arm turned by q = 0.5
  const Eigen::Vector3d p_tip = robot.T_base_link("tip").translation();
  EXPECT_LT((p_tip - Eigen::Vector3d(0.3 * std::cos(0.5), 0.3 * std::sin(0.5), 0.2)).norm(), 1e-9);
  // the scaled OBJ visual: a 0.2 m cube, red
  bool found = false;
  for (const VisualInstance& v : world.visuals()) {
    if (v.shape.kind != ShapeKind::kMesh) continue;
    Eigen::AlignedBox3f bounds;
    for (const auto& p : v.shape.mesh->vertices) bounds.extend(p);
    EXPECT_NEAR(bounds.sizes().x(), 0.2, 1e-6);
    EXPECT_FLOAT_EQ(v.shape.color.r, 1.0f);
    found = true;
  }
  EXPECT_TRUE(found);
  EXPECT_EQ(robot.colliders().size(), 4u);  // base, arm, two fingers
  fs::remove_all(root);
}

TEST(UrdfMeshTest, UnresolvablePackageIsAnErrorNamingIt) {
  const fs::path dir = fs::temp_directory_path() / ("vfas_urdf_missing_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string urdf = kUrdf;
  std::ofstream(dir / "toy.urdf") << urdf;
  SimWorld world({});
  RobotConfig config;
  config.urdf_path = (dir / "toy.urdf").string();
  config.q_initial = {0.0};
  config.finger_joints = {"f1", "f2"};
  config.acceleration_limits = {5.0};
  EXPECT_TRUE(ThrowsWithMessage<std::runtime_error>([&] { SimRobot robot(world, config); }, {"toy_description"}));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vfas::twin
