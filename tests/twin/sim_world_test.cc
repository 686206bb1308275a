#include "twin/sim_world.h"

#include <btBulletDynamicsCommon.h>
#include <gtest/gtest.h>

#include "twin/bullet_conversions.h"

#include "tests/support/expect_throw.h"
#include "twin/object_model.h"

namespace vfas::twin {
namespace {

using vfas::test::ThrowsWithMessage;

TEST(SimWorldTest, EveryCatalogueObjectRestsStillOnTheTable) {
  SimWorld world({});
  world.AddTable({});
  std::vector<SimObject*> objects;
  // two rows of four, 20 cm apart: no two objects touch
  int slot = 0;
  for (const std::string& name : CatalogObjectNames()) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(0.2 + 0.2 * (slot % 4), slot < 4 ? -0.2 : 0.2, 0.0);
    objects.push_back(&world.AddObject(name, MakeCatalogObject(name), T));
    ++slot;
  }
  std::vector<Eigen::Isometry3d> start;
  for (SimObject* o : objects) start.push_back(o->T_world_object());
  world.StepFor(2.0);
  for (size_t i = 0; i < objects.size(); ++i) {
    const Eigen::Isometry3d T = objects[i]->T_world_object();
    EXPECT_LT((T.translation() - start[i].translation()).norm(), 0.003) << objects[i]->name();
    EXPECT_LT(Eigen::AngleAxisd(T.rotation().transpose() * start[i].rotation()).angle(), 0.02) << objects[i]->name();
    EXPECT_LT(objects[i]->v_world_object().norm(), 0.01) << objects[i]->name();
  }
}

TEST(SimWorldTest, AnObjectDroppedFallsOntoTheTable) {
  SimWorld world({});
  world.AddTable({});
  ObjectModel cube;
  cube.collision = {Shape::Box(Eigen::Vector3d::Constant(0.025), Eigen::Isometry3d::Identity())};
  cube.mass_kg = 0.1;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0.5, 0.0, 0.3);
  SimObject& o = world.AddObject("cube", cube, T);
  // free fall: z(t) = z0 - g t^2 / 2 before contact
  world.StepFor(0.1);
  EXPECT_NEAR(o.T_world_object().translation().z(), 0.3 - 0.5 * 9.81 * 0.01, 1e-3);
  world.StepFor(1.5);
  EXPECT_NEAR(o.T_world_object().translation().z(), 0.025, 2e-3);
  EXPECT_FALSE(world.Contacts(o.body(), world.table()).empty());
}

TEST(SimWorldTest, PenetrationIsMeasuredFromTheShapesWhateverIgnoresThePair) {
  PhysicsConfig physics;
  physics.gravity_mps2 = Eigen::Vector3d::Zero();
  SimWorld world(physics);
  // a 10 cm static cube at the origin, a 5 cm cube whose centre moves along x
  const btCollisionObject* wall = world.AddStaticBox(Eigen::Vector3d::Constant(0.1), Eigen::Isometry3d::Identity(),
                                                     0.5, Rgba{});
  ObjectModel cube;
  cube.collision = {Shape::Box(Eigen::Vector3d::Constant(0.025), Eigen::Isometry3d::Identity())};
  cube.mass_kg = 0.1;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation().x() = 0.065;  // 1 cm into the wall (faces at 0.05 and 0.04)
  SimObject& o = world.AddObject("cube", cube, T);
  EXPECT_NEAR(world.Penetration(o.body(), wall), 0.01, 1e-3);
  EXPECT_NEAR(world.Penetration(wall, o.body()), 0.01, 1e-3);
  // no step has run, and a pair told to ignore each other has no contacts: measured all the same
  o.body()->setIgnoreCollisionCheck(wall, true);
  world.StepFor(0.01);
  EXPECT_TRUE(world.Contacts(o.body(), wall).empty());
  EXPECT_NEAR(world.Penetration(o.body(), wall), 0.01, 1e-3);
  T.translation().x() = 0.08;  // 5 mm apart
  o.SetPose(T);
  EXPECT_EQ(world.Penetration(o.body(), wall), 0.0);
}

TEST(SimWorldTest, ObjectCentreOfMassIsFromItsParts) {
  SimWorld world({});
  ObjectModel two;
  // a heavy-looking big box and a small one: the centre of mass sits nearer the big one
  Eigen::Isometry3d T_a = Eigen::Isometry3d::Identity(), T_b = Eigen::Isometry3d::Identity();
  T_b.translation() = Eigen::Vector3d(0.1, 0, 0);
  two.collision = {Shape::Box(Eigen::Vector3d::Constant(0.02), T_a), Shape::Box(Eigen::Vector3d::Constant(0.01), T_b)};
  two.mass_kg = 0.9;
  SimObject& o = world.AddObject("two", two, Eigen::Isometry3d::Identity());
  // volumes 8:1, so the COM is at x = 0.1 / 9
  const Eigen::Vector3d p_world_com = internal::ToEigen(o.body()->getWorldTransform().getOrigin());
  EXPECT_NEAR(p_world_com.x(), 0.1 / 9.0, 1e-9);
  // and the object frame is where it was put
  EXPECT_LT(o.T_world_object().translation().norm(), 1e-12);
}

TEST(SimWorldTest, BadInputIsRejectedWithItsName) {
  SimWorld world({});
  ObjectModel empty;
  EXPECT_THROW(world.AddObject("nothing", empty, Eigen::Isometry3d::Identity()), std::invalid_argument);
  ObjectModel cube;
  cube.collision = {Shape::Box(Eigen::Vector3d::Constant(0.02), Eigen::Isometry3d::Identity())};
  Eigen::Isometry3d nan_pose = Eigen::Isometry3d::Identity();
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { world.AddObject("lost", cube, nan_pose); }, {"lost"}));
  world.AddObject("a", cube, Eigen::Isometry3d::Identity());
  EXPECT_THROW(world.AddObject("a", cube, Eigen::Isometry3d::Identity()), std::invalid_argument);
  PhysicsConfig bad;
  bad.time_step_s = 0.0;
  EXPECT_THROW(SimWorld{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace vfas::twin
