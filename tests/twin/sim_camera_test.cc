#include "twin/sim_camera.h"

#include <cmath>
#include <numbers>

#include <btBulletCollisionCommon.h>
#include <gtest/gtest.h>

#include "core/motion_field.h"
#include "tests/support/expect_throw.h"
#include "twin/bullet_conversions.h"
#include "twin/object_model.h"
#include "twin/twin_scene.h"

namespace vfas::twin {
namespace {

using vfas::test::ThrowsWithMessage;

TEST(DepthModelTest, CutsToRangeAndDropsOnlyGrazingPixels) {
  WristCameraConfig config;
  config.noise = true;
  config.depth_noise_base_m = 0.0;
  config.depth_noise_quadratic_per_m = 0.0;
  cv::Mat depth(100, 100, CV_32FC1, cv::Scalar(0.3f));
  depth(cv::Rect(0, 0, 100, 10)).setTo(0.05f);  // nearer than 7 cm
  depth(cv::Rect(0, 10, 100, 10)).setTo(0.6f);  // farther than 50 cm
  cv::Mat cos_incidence(100, 100, CV_32FC1, cv::Scalar(1.0f));
  cos_incidence(cv::Rect(0, 50, 100, 50)).setTo(std::cos(85.0 * M_PI / 180.0));  // grazing half
  cv::RNG rng(7);
  ApplyDepthModel(config, cos_incidence, rng, &depth);
  EXPECT_EQ(cv::countNonZero(depth(cv::Rect(0, 0, 100, 20))), 0);
  EXPECT_EQ(cv::countNonZero(depth(cv::Rect(0, 20, 100, 30)) != 0.3f), 0);  // untouched
  const double kept = cv::countNonZero(depth(cv::Rect(0, 50, 100, 50))) / 5000.0;
  EXPECT_NEAR(kept, 1.0 - config.grazing_dropout, 0.03);
}

TEST(DepthModelTest, NoiseGrowsWithDistanceAsConfigured) {
  WristCameraConfig config;
  config.grazing_dropout = 0.0;
  config.max_range_m = 2.0;
  const cv::Mat cos_incidence(200, 200, CV_32FC1, cv::Scalar(1.0f));
  for (double z : {0.1, 0.4}) {
    cv::Mat depth(200, 200, CV_32FC1, cv::Scalar(static_cast<float>(z)));
    cv::RNG rng(3);
    ApplyDepthModel(config, cos_incidence, rng, &depth);
    cv::Scalar mean, stddev;
    cv::meanStdDev(depth, mean, stddev);
    const double expected = config.depth_noise_base_m + config.depth_noise_quadratic_per_m * z * z;
    EXPECT_NEAR(mean[0], z, 3.0 * expected / 200.0 + 1e-6);
    EXPECT_NEAR(stddev[0], expected, 0.05 * expected) << "z " << z;
  }
}

TEST(LookAtTest, ProducesAnOpticalFrame) {
  const Eigen::Isometry3d T = LookAt({0, 0, 1}, {1, 0, 1}, {0, 0, 1});
  EXPECT_TRUE(T.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));   // z forward
  EXPECT_TRUE(T.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));  // x right
  EXPECT_TRUE(T.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ()));  // y down
  EXPECT_THROW(LookAt({0, 0, 0}, {0, 0, 1}, {0, 0, 1}), std::invalid_argument);
}

class WristCameraTest : public ::testing::Test {
 protected:
  WristCameraTest() : scene_({}, {}, Table(), {}), renderer_(scene_.world(), {}) {}
  static TableConfig Table() {
    TableConfig t;
    t.color = {0.2f, 0.8f, 0.2f, 1.0f};
    return t;
  }
  TwinScene scene_;
  SceneRenderer renderer_;
};

TEST_F(WristCameraTest, SeesTheTableWhereTheRobotSaysItIs) {
  WristCameraConfig config;
  config.noise = false;
  config.max_range_m = 1.0;  // the ready pose looks at the table from about 0.55 m
  SimWristCamera camera(renderer_, scene_.world(), scene_.robot(), config, 1);
  const core::RgbdFrame frame = camera.Capture();
  ASSERT_EQ(frame.depth.cols, 640);
  ASSERT_EQ(frame.depth.rows, 480);
  EXPECT_TRUE(frame.T_base_camera.isApprox(scene_.robot().T_base_link("camera_optical_frame")));
  // every valid pixel back-projects onto the table top (z = 0 in the base frame)
  const auto cloud = core::BackProjectToBase(frame, 4);
  ASSERT_GT(cloud.size(), 1000u);
  int on_table = 0;
  for (const auto& p : cloud) on_table += std::abs(p.z) < 0.002;
  EXPECT_GT(on_table, static_cast<int>(0.95 * cloud.size()));
  // the table is green where it is seen
  const cv::Vec3b c = frame.color.at<cv::Vec3b>(240, 320);
  if (frame.depth.at<float>(240, 320) > 0) {
    EXPECT_GT(c[1], c[0] + 40);
    EXPECT_GT(c[1], c[2] + 40);
  }
}

TEST_F(WristCameraTest, DeliversFramesAtItsRate) {
  WristCameraConfig config;
  config.fps = 30.0;
  config.width = 64;
  config.height = 48;
  SimWristCamera camera(renderer_, scene_.world(), scene_.robot(), config, 1);
  int frames = 0;
  for (int step = 0; step < 1000; ++step) {  // 1 s at 1 kHz
    if (camera.Next()) ++frames;
    scene_.world().Step();
  }
  EXPECT_EQ(frames, 30);
}

TEST_F(WristCameraTest, UnknownMountLinkIsAnError) {
  WristCameraConfig config;
  config.frame = "no_such_link";
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { SimWristCamera camera(renderer_, scene_.world(), scene_.robot(), config, 1); },
      {"no_such_link"}));
}

}  // namespace
}  // namespace vfas::twin

namespace vfas::twin {
namespace {

// Regression: removing a body's visuals (its owner is destroyed) must not leave the renderer
// drawing from a dead body.
TEST(SceneRendererTest, RemovedVisualsAreNoLongerDrawn) {
  SimWorld world({});
  SceneRenderer renderer(world, {});
  auto body = std::make_unique<btCollisionObject>();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1.0);
  body->setWorldTransform(internal::ToBullet(T));
  world.AddVisual({body.get(), Eigen::Isometry3d::Identity(),
                   Shape::Box(Eigen::Vector3d(0.5, 0.5, 0.01), Eigen::Isometry3d::Identity(), {1, 0, 0, 1})});
  CameraView view;
  view.intrinsics = core::CameraIntrinsics::FromFieldOfView(64, 48, 1.0, 0.8);
  RenderOutput out;
  renderer.Render(view, &out);
  EXPECT_NEAR(out.depth.at<float>(24, 32), 0.99f, 1e-3);
  world.RemoveVisuals(body.get());
  body.reset();
  EXPECT_TRUE(world.visuals().empty());
  renderer.Render(view, &out);
  EXPECT_EQ(out.depth.at<float>(24, 32), 0.0f);
}

// Optical flow sees an object move inside its outline only where its surface carries texture.
// A printed can (MakeCatalogObject gives it its label's print) drifting 4 cm/s sideways under a
// camera that itself moves 5 cm/s is measured by the motion field within 20 %; the same can in
// one flat colour reads as moving with the camera (the flow inside its outline is zero), which
// is what the motion field measured on every catalogue object before the print.
double MeasuredCanVelocityError(bool printed) {
  SimWorld world({});
  ObjectModel can = MakeCatalogObject("can");
  if (!printed) {
    for (Shape& shape : can.visual) shape.texture = 0.0f;
  }
  Eigen::Isometry3d T_object = Eigen::Isometry3d::Identity();
  SimObject& object = world.AddObject("can", can, T_object);
  SceneRenderer renderer(world, {});
  CameraView view;
  constexpr double kDeg = std::numbers::pi / 180.0;
  view.intrinsics = core::CameraIntrinsics::FromFieldOfView(640, 480, 87.0 * kDeg, 58.0 * kDeg);
  const Eigen::Vector3d v_object(0.0, 0.04, 0.0), v_camera(0.05, 0.0, 0.0);
  const auto capture = [&](double t) {
    T_object.translation() = v_object * t;
    object.SetPose(T_object);
    const Eigen::Vector3d eye = Eigen::Vector3d(0.0, 0.0, 0.30) + v_camera * t;
    view.T_world_camera = LookAt(eye, eye - Eigen::Vector3d(0.0, 0.0, 1.0), Eigen::Vector3d::UnitX());
    RenderOutput out;
    renderer.Render(view, &out);
    core::RgbdFrame frame;
    frame.color = out.color.clone();
    frame.depth = out.depth.clone();
    frame.intrinsics = view.intrinsics;
    frame.T_base_camera = view.T_world_camera;
    frame.timestamp_s = t;
    return frame;
  };
  const core::RgbdFrame previous = capture(0.0), current = capture(0.05);
  core::MotionField field;
  const core::MotionEstimate estimate = field.Estimate(previous, current, Eigen::Vector3d(0.0, 0.0, 0.102));
  EXPECT_TRUE(estimate.valid) << (printed ? "printed" : "plain");
  return (estimate.v_base_mps - v_object).norm() / v_object.norm();
}

TEST(SceneRendererTest, ThePrintOnACanLetsTheMotionFieldMeasureItUnderAMovingCamera) {
  EXPECT_LT(MeasuredCanVelocityError(true), 0.2);
  EXPECT_GT(MeasuredCanVelocityError(false), 0.5);
}

}  // namespace
}  // namespace vfas::twin
