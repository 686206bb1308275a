// Antipodal grasp sampling (twin/antipodal_sampler.h) on the catalogue and the procedural
// objects: contacts on the surface, normals opposed within the friction cone, widths within the
// stroke, frames as core/grasp_types.h defines them; plus the convex hulls it stands on
// (twin/convex_polytope.h) and the procedural objects it samples (twin/procedural_objects.h).

#include "twin/antipodal_sampler.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "twin/convex_polytope.h"
#include "twin/object_model.h"
#include "twin/procedural_objects.h"
#include "twin/sim_world.h"

namespace vfas::twin {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

// Every property a candidate must have.
void ExpectAntipodal(const AntipodalSampler& sampler, const AntipodalGrasp& g, const std::string& what) {
  SCOPED_TRACE(what);
  const AntipodalSamplerConfig& c = sampler.config();
  const double cos_cone = 1.0 / std::sqrt(1.0 + c.friction_coefficient * c.friction_coefficient);
  const Vector3d& p = g.p_object_contacts[0];
  const Vector3d& q = g.p_object_contacts[1];
  // contacts on the surface: not inside any part, on the boundary of one
  for (const Vector3d& x : {p, q}) {
    const double d = sampler.PlaneDistance(x);
    EXPECT_GT(d, -2e-4) << "contact " << x.transpose() << " inside the object";
    EXPECT_LT(d, 1e-6) << "contact " << x.transpose() << " outside the object";
  }
  // width within the stroke, normals opposed within the cone
  EXPECT_NEAR((q - p).norm(), g.width_m, 1e-9);
  EXPECT_GE(g.width_m, c.min_width_m);
  EXPECT_LE(g.width_m, c.max_width_m);
  const Vector3d d = (q - p).normalized();
  EXPECT_GE(-g.n_object_contacts[0].dot(d), cos_cone - 1e-9);
  EXPECT_GE(g.n_object_contacts[1].dot(d), cos_cone - 1e-9);
  EXPECT_LE(g.n_object_contacts[0].dot(g.n_object_contacts[1]), -(2.0 * cos_cone * cos_cone - 1.0) + 1e-9);
  // the frame: rotation, y along the pair, contacts on the pads at z = -depth
  const Eigen::Matrix3d R = g.T_object_grasp.linear();
  EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(R.col(1).dot(d)), 1.0, 1e-9);
  for (const Vector3d& x : {p, q}) {
    const Vector3d in_grasp = g.T_object_grasp.inverse() * x;
    EXPECT_NEAR(in_grasp.x(), 0.0, 1e-9);
    EXPECT_NEAR(std::abs(in_grasp.y()), 0.5 * g.width_m, 1e-9);
    EXPECT_LE(in_grasp.z(), -c.min_depth_m + 1e-9);
    EXPECT_GE(in_grasp.z(), -c.max_depth_m - 1e-9);
  }
}

TEST(ConvexPolytopeTest, HullOfACube) {
  std::vector<Vector3d> points;
  for (int i = 0; i < 8; ++i) points.emplace_back(i & 1 ? 0.1 : -0.1, i & 2 ? 0.1 : -0.1, i & 4 ? 0.1 : -0.1);
  points.emplace_back(0.0, 0.0, 0.05);  // inside: no effect
  const ConvexPolytope cube = MakeConvexHull(points);
  EXPECT_EQ(cube.plane_normals.size(), 6u);
  EXPECT_NEAR(cube.PlaneDistance(Vector3d::Zero()), -0.1, 1e-12);
  EXPECT_NEAR(cube.PlaneDistance(Vector3d(0.3, 0.0, 0.0)), 0.2, 1e-12);
  double t0 = 0, t1 = 0;
  int plane = -1;
  ASSERT_TRUE(cube.ClipLine(Vector3d(-1, 0.02, 0), Vector3d::UnitX(), &t0, &t1, &plane));
  EXPECT_NEAR(t0, 0.9, 1e-12);
  EXPECT_NEAR(t1, 1.1, 1e-12);
  EXPECT_NEAR(cube.plane_normals[static_cast<std::size_t>(plane)].x(), 1.0, 1e-12);
  EXPECT_FALSE(cube.ClipLine(Vector3d(-1, 0.5, 0), Vector3d::UnitX(), &t0, &t1, &plane));
  // area of the triangulated surface, outward winding
  double area = 0.0;
  for (std::size_t t = 0; t < cube.mesh.num_triangles(); ++t) {
    const Eigen::Vector3f a = cube.mesh.vertices[cube.mesh.indices[3 * t]];
    const Eigen::Vector3f b = cube.mesh.vertices[cube.mesh.indices[3 * t + 1]];
    const Eigen::Vector3f c = cube.mesh.vertices[cube.mesh.indices[3 * t + 2]];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    EXPECT_GT(n.dot(a), 0.0f);  // counter-clockwise seen from outside
    area += 0.5 * n.norm();
  }
  EXPECT_NEAR(area, 6 * 0.04, 1e-6);
  EXPECT_THROW(MakeConvexHull(std::vector<Vector3d>(5, Vector3d::Zero())), std::invalid_argument);
}

TEST(AntipodalSamplerTest, BoxGraspsAreAntipodalAndOnOppositeFaces) {
  const ObjectModel box = MakeCatalogObject("small_box");  // 3.0 x 7.4 x 9.0 cm
  const AntipodalSampler sampler(box);
  std::mt19937_64 rng(3);
  const std::vector<AntipodalGrasp> grasps = sampler.Sample(200, &rng);
  ASSERT_EQ(grasps.size(), 200u);
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    ExpectAntipodal(sampler, grasps[i], "grasp " + std::to_string(i));
    // on a box the contacts lie on opposite faces: the 3 cm or 7.4 cm pair (9 cm is too wide)
    const double w = grasps[i].width_m;
    EXPECT_TRUE((w >= 0.030 - 1e-6 && w <= 0.030 / std::cos(std::atan(0.5)) + 1e-6) ||
                (w >= 0.074 - 1e-6 && w <= 0.076))
        << w;
  }
}

TEST(AntipodalSamplerTest, CatalogueAndProceduralObjectsGiveAntipodalGrasps) {
  std::vector<ObjectModel> models;
  for (const std::string& name : CatalogObjectNames()) models.push_back(MakeCatalogObject(name));
  for (int i = 0; i < 2 * kNumProceduralKinds; ++i) models.push_back(MakeProceduralSeriesObject(i, 11));
  for (const ObjectModel& model : models) {
    const AntipodalSampler sampler(model);
    std::mt19937_64 rng(5);
    const std::vector<AntipodalGrasp> grasps = sampler.Sample(40, &rng);
    EXPECT_EQ(grasps.size(), 40u) << model.name;
    for (std::size_t i = 0; i < grasps.size(); ++i) ExpectAntipodal(sampler, grasps[i], model.name + " " + std::to_string(i));
  }
}

TEST(AntipodalSamplerTest, SameSeedSameGraspsOtherSeedOtherGrasps) {
  const AntipodalSampler sampler(MakeCatalogObject("mug"));
  std::mt19937_64 a(9), b(9), c(10);
  const auto ga = sampler.Sample(30, &a), gb = sampler.Sample(30, &b), gc = sampler.Sample(30, &c);
  ASSERT_EQ(ga.size(), gb.size());
  for (std::size_t i = 0; i < ga.size(); ++i) {
    EXPECT_TRUE(ga[i].T_object_grasp.isApprox(gb[i].T_object_grasp, 0.0)) << i;
  }
  EXPECT_FALSE(ga[0].T_object_grasp.isApprox(gc[0].T_object_grasp, 1e-6));
}

TEST(AntipodalSamplerTest, AcceptTestSeesEveryFrameAndOnlyAcceptedOnesAreKept) {
  AntipodalSamplerConfig config;
  config.frames_per_contact_pair = 4;
  const AntipodalSampler sampler(MakeCatalogObject("can"), config);
  std::mt19937_64 rng(2);
  int calls = 0;
  // accept only approaches from above (grasp z pointing down)
  const auto grasps = sampler.Sample(20, &rng, [&](const AntipodalGrasp& g) {
    ++calls;
    return g.T_object_grasp.linear()(2, 2) < -0.5;
  });
  EXPECT_EQ(grasps.size(), 20u);
  EXPECT_GT(calls, 20);
  for (const AntipodalGrasp& g : grasps) {
    EXPECT_LT(g.T_object_grasp.linear()(2, 2), -0.5);
    ExpectAntipodal(sampler, g, "accepted");
  }
}

TEST(AntipodalSamplerTest, BadConfigurationNamesTheField) {
  AntipodalSamplerConfig config;
  config.max_width_m = 0.1;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { const AntipodalSampler sampler(MakeCatalogObject("can"), config); },
      {"max_width_m"}));
}

TEST(ProceduralObjectsTest, SeriesIsDeterministicVariedAndStandsOnItsBase) {
  for (int i = 0; i < 3 * kNumProceduralKinds; ++i) {
    const ObjectModel a = MakeProceduralSeriesObject(i, 4), b = MakeProceduralSeriesObject(i, 4);
    const ObjectModel other = MakeProceduralSeriesObject(i, 5);
    SCOPED_TRACE(a.name);
    EXPECT_EQ(a.name.rfind("proc_" + std::string(to_string(static_cast<ProceduralKind>(i % kNumProceduralKinds))), 0), 0u);
    ASSERT_EQ(a.collision.size(), b.collision.size());
    EXPECT_EQ(a.mass_kg, b.mass_kg);
    EXPECT_NE(a.mass_kg, other.mass_kg);
    EXPECT_GE(a.mass_kg, 0.05);
    EXPECT_LE(a.mass_kg, 0.8);
    // the lowest point of the collision geometry is the object frame's z = 0
    double z_min = 1.0;
    for (const Shape& part : a.collision) {
      for (const Eigen::Vector3f& v : PartHull(part, 16).mesh.vertices) z_min = std::min(z_min, static_cast<double>(v.z()));
    }
    EXPECT_NEAR(z_min, 0.0, 5e-5);  // float vertices
    // physics accepts it
    SimWorld world(PhysicsConfig{});
    EXPECT_NO_THROW(world.AddObject(a.name, a, Isometry3d::Identity()));
  }
}

}  // namespace
}  // namespace vfas::twin
