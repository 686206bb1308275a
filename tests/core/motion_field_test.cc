#include "core/motion_field.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace vfas::core {
namespace {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kDt = 1.0 / 30.0;  // s, one frame at 30 fps
constexpr double kDegree = std::numbers::pi / 180.0;

// ---------------------------------------------------------------------------------------------
// A small analytic renderer: a static textured table (the plane z = 0 of the base frame) and one
// textured box, ray-cast into a pinhole camera for colour and depth.

/// Smooth random texture: value noise on a periodic grid of random grey levels, two octaves,
/// interpolated with a C1 smoothstep so that its image gradients are continuous.
class ValueNoise {
 public:
  explicit ValueNoise(unsigned seed) : values_(kGrid * kGrid) {
    std::mt19937 generator(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    for (double& value : values_) value = uniform(generator);
  }

  /// Grey level in [0, 255] at surface coordinates (s, t), metres.
  double operator()(double s, double t) const {
    const double coarse = Octave(s / 0.005, t / 0.005);
    const double fine = Octave(s / 0.002 + 17.0, t / 0.002 + 31.0);
    return std::clamp(128.0 + 80.0 * coarse + 40.0 * fine, 0.0, 255.0);
  }

 private:
  static constexpr int kGrid = 256;

  double Lattice(long i, long j) const {
    const auto wrap = [](long x) { return static_cast<int>(((x % kGrid) + kGrid) % kGrid); };
    return values_[wrap(i) * kGrid + wrap(j)];
  }

  double Octave(double x, double y) const {
    const double fx = std::floor(x), fy = std::floor(y);
    const long i = static_cast<long>(fx), j = static_cast<long>(fy);
    const auto smooth = [](double a) { return a * a * (3.0 - 2.0 * a); };
    const double ax = smooth(x - fx), ay = smooth(y - fy);
    const double top = (1 - ax) * Lattice(i, j) + ax * Lattice(i + 1, j);
    const double bottom = (1 - ax) * Lattice(i, j + 1) + ax * Lattice(i + 1, j + 1);
    return (1 - ay) * top + ay * bottom;
  }

  std::vector<double> values_;
};

/// What the renderer draws: the table and a box of `half_extents_m` at `T_base_box`.
struct Scene {
  Isometry3d T_base_box = Isometry3d::Identity();
  Vector3d half_extents_m = Vector3d(0.04, 0.04, 0.03);
};

/// The D405-like wrist camera of the tests: 640 x 480, square pixels, ~80 degrees across.
CameraIntrinsics TestIntrinsics() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = k.fy = 385.0;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

/// Camera pose in the base frame at `eye`, looking at `target` (optical z forward, y down).
Isometry3d LookAt(const Vector3d& eye, const Vector3d& target) {
  const Vector3d z = (target - eye).normalized();
  const Vector3d x = z.cross(Vector3d::UnitZ()).normalized();  // image right
  const Vector3d y = z.cross(x);                               // image down
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

/// The nominal wrist view: about 30 cm from the box top, looking down at 55 degrees.
Isometry3d NominalCameraPose() { return LookAt({0.25, 0.0, 0.32}, {0.45, 0.0, 0.04}); }

/// Sensor imperfections added to a rendered frame (all deterministic from `seed`).
struct Imperfections {
  double color_noise_levels = 2.0;  ///< standard deviation of per-channel colour noise, grey levels
  double depth_noise_m = 0.0003;    ///< standard deviation of depth noise, metres
  double hole_fraction = 0.0;       ///< share of depth pixels zeroed at random
  unsigned seed = 1;
};

/// Distance along a ray (with unit camera-z component, so the distance is the depth) to the
/// nearest face of the box, and that face's texture value; nothing when it misses.
std::optional<std::pair<double, double>> HitBox(const Scene& scene, const ValueNoise& texture,
                                                const Vector3d& origin_base,
                                                const Vector3d& direction_base) {
  const Isometry3d T_box_base = scene.T_base_box.inverse();
  const Vector3d o = T_box_base * origin_base;
  const Vector3d d = T_box_base.linear() * direction_base;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int face_axis = -1;
  for (int a = 0; a < 3; ++a) {
    const double h = scene.half_extents_m[a];
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > h) return std::nullopt;
      continue;
    }
    double t0 = (-h - o[a]) / d[a];
    double t1 = (h - o[a]) / d[a];
    if (t0 > t1) std::swap(t0, t1);
    if (t0 > t_near) {
      t_near = t0;
      face_axis = a;
    }
    t_far = std::min(t_far, t1);
  }
  if (t_near > t_far || t_near <= 0.0 || face_axis < 0) return std::nullopt;
  const Vector3d p = o + t_near * d;
  const int s_axis = (face_axis + 1) % 3, t_axis = (face_axis + 2) % 3;
  const double face_offset = (p[face_axis] > 0 ? 0.37 : 0.71) * (face_axis + 1);
  return std::make_pair(t_near, texture(p[s_axis] + face_offset, p[t_axis] - face_offset));
}

/// Renders the scene seen from `T_base_camera` at `timestamp_s`.
RgbdFrame Render(const Scene& scene, const Isometry3d& T_base_camera, double timestamp_s,
                 const Imperfections& imperfections = {}) {
  static const ValueNoise kBoxTexture(7);  // immutable after construction
  static const ValueNoise kTableTexture(11);
  RgbdFrame frame;
  frame.intrinsics = TestIntrinsics();
  frame.T_base_camera = T_base_camera;
  frame.timestamp_s = timestamp_s;
  const CameraIntrinsics& k = frame.intrinsics;
  frame.color.create(k.height, k.width, CV_8UC3);
  frame.depth.create(k.height, k.width, CV_32FC1);
  std::mt19937 generator(imperfections.seed);
  std::normal_distribution<double> color_noise(0.0, imperfections.color_noise_levels);
  std::normal_distribution<double> depth_noise(0.0, imperfections.depth_noise_m);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const Vector3d origin = T_base_camera.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vector3d direction =
          T_base_camera.linear() * Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      double depth = 0.0;
      double grey = 0.0;
      Vector3d tint(1.0, 1.0, 1.0);
      if (const auto box_hit = HitBox(scene, kBoxTexture, origin, direction)) {
        depth = box_hit->first;
        grey = box_hit->second;
        tint = Vector3d(1.0, 0.85, 0.7);
      }
      if (direction.z() < 0.0) {
        const double t_table = -origin.z() / direction.z();
        if (depth == 0.0 || t_table < depth) {
          const Vector3d p = origin + t_table * direction;
          depth = t_table;
          grey = kTableTexture(p.x(), p.y());
          tint = Vector3d(0.7, 0.9, 1.0);
        }
      }
      cv::Vec3b& pixel = frame.color.at<cv::Vec3b>(v, u);
      for (int c = 0; c < 3; ++c) {
        pixel[c] = cv::saturate_cast<uchar>(grey * tint[c] + color_noise(generator));
      }
      const bool hole = uniform(generator) < imperfections.hole_fraction;
      frame.depth.at<float>(v, u) =
          hole || depth == 0.0 ? 0.f : static_cast<float>(depth + depth_noise(generator));
    }
  }
  return frame;
}

/// The nominal scene: the box resting on the table 20 cm in front of the camera's foot.
Scene NominalScene() {
  Scene scene;
  scene.T_base_box.translation() = Vector3d(0.45, 0.0, 0.03);
  return scene;
}

/// The seed the tests average around: inside the box, 1 cm below its top face, so the 4 cm
/// ball holds a disc of the top face and a band of the face towards the camera.
Vector3d NominalCenter() { return Vector3d(0.45, 0.0, 0.05); }

/// A pair of frames: the nominal scene, then the box shifted by `box_step_m` (base frame) and
/// the camera moved by `camera_step` (applied on the left, in the base frame).
std::pair<RgbdFrame, RgbdFrame> RenderPair(const Vector3d& box_step_m,
                                          const Isometry3d& camera_step = Isometry3d::Identity(),
                                          const Imperfections& imperfections = {}) {
  const Scene before = NominalScene();
  Scene after = before;
  after.T_base_box.translation() += box_step_m;
  Imperfections second = imperfections;
  second.seed = imperfections.seed + 1000;
  return {Render(before, NominalCameraPose(), 0.0, imperfections),
          Render(after, camera_step * NominalCameraPose(), kDt, second)};
}

/// Relative error of `estimate` against `truth`, |estimate - truth| / |truth|.
double RelativeError(const Vector3d& estimate, const Vector3d& truth) {
  return (estimate - truth).norm() / truth.norm();
}

/// Angle between two velocities, radians.
double Angle(const Vector3d& a, const Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0));
}

/// The flow methods the project ships, run through the same accuracy tests.
struct MethodCase {
  std::string name;
  MotionFieldConfig config;
};

std::vector<MethodCase> Methods() {
  MotionFieldConfig dis_fast;
  dis_fast.method = MotionFieldConfig::Method::kDis;
  dis_fast.dis_preset = MotionFieldConfig::DisPreset::kFast;
  MotionFieldConfig dis_medium;
  dis_medium.method = MotionFieldConfig::Method::kDis;
  dis_medium.dis_preset = MotionFieldConfig::DisPreset::kMedium;
  MotionFieldConfig farneback;
  farneback.method = MotionFieldConfig::Method::kFarneback;
  return {{"DisFast", dis_fast}, {"DisMedium", dis_medium}, {"Farneback", farneback}};
}

void PrintTo(const MethodCase& method, std::ostream* os) { *os << method.name; }

class MotionFieldAccuracyTest : public ::testing::TestWithParam<MethodCase> {};

// (a) A textured box moved 1 cm between frames: its velocity within 10 % (the error vector's
// length, so direction and magnitude both).
TEST_P(MotionFieldAccuracyTest, MovingBoxVelocityWithinTenPercent) {
  const Vector3d step_m = 0.01 * Vector3d(0.6, 0.8, 0.0);
  const auto [previous, current] = RenderPair(step_m);
  MotionField field(GetParam().config);
  const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
  ASSERT_TRUE(estimate.valid);
  const Vector3d truth = step_m / kDt;
  EXPECT_LT(RelativeError(estimate.v_base_mps, truth), 0.10)
      << "estimate " << estimate.v_base_mps.transpose() << " truth " << truth.transpose();
  EXPECT_LT(Angle(estimate.v_base_mps, truth), 0.10);
  EXPECT_NEAR(estimate.dt_s, kDt, 1e-12);
  EXPECT_GE(estimate.num_points, 1000);
  EXPECT_LE(estimate.num_points, field.config().max_points);
}

// (a) with the camera moving too: the object's own velocity comes out, not the relative one.
TEST_P(MotionFieldAccuracyTest, MovingBoxSeenByMovingCamera) {
  // the camera follows the box half-way, as a servoing wrist camera does
  const Vector3d step_m = 0.01 * Vector3d(0.0, -1.0, 0.0);
  Isometry3d camera_step = Isometry3d::Identity();
  camera_step.translation() = Vector3d(0.002, -0.004, 0.002);
  const auto [previous, current] = RenderPair(step_m, camera_step);
  MotionField field(GetParam().config);
  const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
  ASSERT_TRUE(estimate.valid);
  const Vector3d truth = step_m / kDt;
  EXPECT_LT(RelativeError(estimate.v_base_mps, truth), 0.10)
      << "estimate " << estimate.v_base_mps.transpose() << " truth " << truth.transpose();
}

// (b) A static scene seen by a camera that moves 1 cm and turns 1 degree: about zero
// (below 10 % of the camera's speed), because each frame is lifted with its own pose.
TEST_P(MotionFieldAccuracyTest, StaticSceneMovingCameraGivesAboutZero) {
  Isometry3d camera_step = Isometry3d::Identity();
  camera_step.translation() = 0.01 * Vector3d(0.3, -0.8, 0.52).normalized();
  // turn about an axis through the camera, so the 1 cm is all the camera's own translation
  const Vector3d eye = NominalCameraPose().translation();
  const Matrix3d turn = AngleAxisd(1.0 * kDegree, Vector3d(0.2, 1.0, 0.4).normalized()).matrix();
  camera_step.linear() = turn;
  camera_step.translation() += eye - turn * eye;
  const auto [previous, current] = RenderPair(Vector3d::Zero(), camera_step);
  MotionField field(GetParam().config);
  const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
  ASSERT_TRUE(estimate.valid);
  const double camera_speed_mps = 0.01 / kDt;
  EXPECT_LT(estimate.v_base_mps.norm(), 0.10 * camera_speed_mps)
      << "estimate " << estimate.v_base_mps.transpose();
}

// (c) Motion along the optical axis (towards the camera: mostly a depth change, little flow).
TEST_P(MotionFieldAccuracyTest, MotionAlongOpticalAxisRecovered) {
  const Vector3d optical_axis = NominalCameraPose().linear().col(2);
  const Vector3d step_m = -0.01 * optical_axis;
  const auto [previous, current] = RenderPair(step_m);
  MotionField field(GetParam().config);
  const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
  ASSERT_TRUE(estimate.valid);
  const Vector3d truth = step_m / kDt;
  EXPECT_LT(RelativeError(estimate.v_base_mps, truth), 0.10)
      << "estimate " << estimate.v_base_mps.transpose() << " truth " << truth.transpose();
}

// (d) 30 % of the depth pixels missing in both frames: still within 15 %.
TEST_P(MotionFieldAccuracyTest, DepthHolesStillWithinFifteenPercent) {
  const Vector3d step_m = 0.01 * Vector3d(-0.8, 0.0, 0.6);
  Imperfections imperfections;
  imperfections.hole_fraction = 0.3;
  const auto [previous, current] = RenderPair(step_m, Isometry3d::Identity(), imperfections);
  MotionField field(GetParam().config);
  const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
  ASSERT_TRUE(estimate.valid);
  const Vector3d truth = step_m / kDt;
  EXPECT_LT(RelativeError(estimate.v_base_mps, truth), 0.15)
      << "estimate " << estimate.v_base_mps.transpose() << " truth " << truth.transpose();
  EXPECT_GE(estimate.num_points, field.config().min_points);
}

// Image motion beyond the flow's reach (3 cm, ~40 px, for this 8 cm box) must not come out as
// a valid but wrong velocity: the collapsed flow fails the patch check and the estimate says
// it is not valid. Pins the silent failure seen before that check existed (~100 % error).
TEST_P(MotionFieldAccuracyTest, MotionBeyondReachIsInvalidNotWrong) {
  for (const Vector3d& step_m : {Vector3d(0.0, 0.03, 0.0), Vector3d(0.03, 0.0, 0.0)}) {
    const auto [previous, current] = RenderPair(step_m);
    MotionField field(GetParam().config);
    const MotionEstimate estimate = field.Estimate(previous, current, NominalCenter());
    if (estimate.valid) {
      EXPECT_LT(RelativeError(estimate.v_base_mps, step_m / kDt), 0.10)
          << "estimate " << estimate.v_base_mps.transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Methods, MotionFieldAccuracyTest, ::testing::ValuesIn(Methods()),
                         [](const auto& param_info) { return param_info.param.name; });

// The pair the remaining tests share: the box moving 1 cm along x, rendered once.
const std::pair<RgbdFrame, RgbdFrame>& SharedPair() {
  static const std::pair<RgbdFrame, RgbdFrame> pair = RenderPair(Vector3d(0.01, 0.0, 0.0));
  return pair;
}
const RgbdFrame& previous() { return SharedPair().first; }
const RgbdFrame& current() { return SharedPair().second; }

// Deep copies, so a test can damage one without touching the shared frames.
RgbdFrame Copy(const RgbdFrame& frame) {
  RgbdFrame copy = frame;
  copy.color = frame.color.clone();
  copy.depth = frame.depth.clone();
  return copy;
}

// (e) Unusable inputs give valid = false, never an exception.
TEST(MotionFieldInputTest, EmptyFramesAreInvalid) {
  MotionField field;
  const MotionEstimate estimate = field.Estimate(RgbdFrame{}, RgbdFrame{}, NominalCenter());
  EXPECT_FALSE(estimate.valid);
  EXPECT_EQ(estimate.num_points, 0);

  RgbdFrame no_color = Copy(current());
  no_color.color.release();
  EXPECT_FALSE(field.Estimate(previous(), no_color, NominalCenter()).valid);
}

TEST(MotionFieldInputTest, SizeMismatchIsInvalid) {
  MotionField field;
  RgbdFrame smaller = Copy(current());
  cv::resize(current().color, smaller.color, cv::Size(320, 240));
  cv::resize(current().depth, smaller.depth, cv::Size(320, 240), 0, 0, cv::INTER_NEAREST);
  EXPECT_FALSE(field.Estimate(previous(), smaller, NominalCenter()).valid);

  // images of one size, intrinsics saying another
  smaller.intrinsics = current().intrinsics;
  EXPECT_FALSE(field.Estimate(previous(), smaller, NominalCenter()).valid);

  // colour and depth of different sizes within one frame
  RgbdFrame mixed = Copy(current());
  mixed.depth = smaller.depth;
  EXPECT_FALSE(field.Estimate(previous(), mixed, NominalCenter()).valid);

  // different intrinsics between the frames
  RgbdFrame other_camera = Copy(current());
  other_camera.intrinsics.fx += 10.0;
  EXPECT_FALSE(field.Estimate(previous(), other_camera, NominalCenter()).valid);
}

TEST(MotionFieldInputTest, WrongPixelTypesAreInvalid) {
  MotionField field;
  RgbdFrame millimetres = Copy(current());
  current().depth.convertTo(millimetres.depth, CV_16UC1, 1000.0);
  EXPECT_FALSE(field.Estimate(previous(), millimetres, NominalCenter()).valid);

  RgbdFrame grey = Copy(current());
  cv::cvtColor(current().color, grey.color, cv::COLOR_RGB2GRAY);
  EXPECT_FALSE(field.Estimate(previous(), grey, NominalCenter()).valid);
}

TEST(MotionFieldInputTest, NonIncreasingTimestampsAreInvalid) {
  MotionField field;
  RgbdFrame same_time = Copy(current());
  same_time.timestamp_s = previous().timestamp_s;
  EXPECT_FALSE(field.Estimate(previous(), same_time, NominalCenter()).valid);
  // the frames handed over in the wrong order
  EXPECT_FALSE(field.Estimate(current(), previous(), NominalCenter()).valid);
  RgbdFrame no_time = Copy(current());
  no_time.timestamp_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(field.Estimate(previous(), no_time, NominalCenter()).valid);
}

TEST(MotionFieldInputTest, NonFinitePoseOrCenterIsInvalid) {
  MotionField field;
  RgbdFrame lost_pose = Copy(current());
  lost_pose.T_base_camera.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(field.Estimate(previous(), lost_pose, NominalCenter()).valid);
  EXPECT_FALSE(field
                   .Estimate(previous(), current(),
                             Vector3d(std::numeric_limits<double>::infinity(), 0.0, 0.0))
                   .valid);
}

TEST(MotionFieldInputTest, AllZeroDepthIsInvalid) {
  MotionField field;
  RgbdFrame blind_previous = Copy(previous());
  blind_previous.depth.setTo(0.f);
  MotionEstimate estimate = field.Estimate(blind_previous, current(), NominalCenter());
  EXPECT_FALSE(estimate.valid);
  EXPECT_EQ(estimate.num_points, 0);

  RgbdFrame blind_current = Copy(current());
  blind_current.depth.setTo(0.f);
  estimate = field.Estimate(previous(), blind_current, NominalCenter());
  EXPECT_FALSE(estimate.valid);
  EXPECT_EQ(estimate.num_points, 0);
}

// (e) Too few points near the centre: not valid, and the count found is reported.
TEST(MotionFieldInputTest, TooFewPointsReportsTheirNumber) {
  MotionFieldConfig config;
  config.radius_m = 0.004;  // a ball of ~50 pixels on the box top
  config.min_points = 200;
  MotionField field(config);
  const MotionEstimate estimate =
      field.Estimate(previous(), current(), NominalCenter() + Vector3d(0.0, 0.0, 0.01));
  EXPECT_FALSE(estimate.valid);
  EXPECT_GT(estimate.num_points, 0);
  EXPECT_LT(estimate.num_points, config.min_points);
}

// (f) Centres with nothing around them: out of view, behind the camera, or in the air.
TEST(MotionFieldInputTest, CenterAwayFromAnyPointsIsInvalid) {
  MotionField field;
  const Isometry3d& T_base_camera = previous().T_base_camera;
  const std::vector<Vector3d> centers = {
      T_base_camera * Vector3d(0.0, 0.0, -0.3),  // behind the camera
      T_base_camera * Vector3d(2.0, 0.0, 0.3),   // far outside the field of view
      Vector3d(0.45, 0.0, 0.20),                 // in view, 14 cm above the box: empty air
  };
  for (const Vector3d& center : centers) {
    const MotionEstimate estimate = field.Estimate(previous(), current(), center);
    EXPECT_FALSE(estimate.valid) << center.transpose();
    EXPECT_EQ(estimate.num_points, 0) << center.transpose();
  }
}

// Buffers are reused between calls of different crop sizes: a reused instance gives exactly
// what a fresh one gives. Pins DIS's habit of taking a same-sized output as an initial guess.
TEST(MotionFieldInputTest, ReusedInstanceMatchesFreshInstance) {
  const Vector3d other_center = Vector3d(0.45, 0.0, 0.0) + Vector3d(-0.06, 0.05, 0.0);
  for (const MethodCase& method : Methods()) {
    MotionField reused(method.config);
    reused.Estimate(previous(), current(), NominalCenter());
    reused.Estimate(previous(), current(), other_center);
    const MotionEstimate again = reused.Estimate(previous(), current(), NominalCenter());
    MotionField fresh(method.config);
    const MotionEstimate first = fresh.Estimate(previous(), current(), NominalCenter());
    ASSERT_TRUE(first.valid) << method.name;
    EXPECT_EQ(again.num_points, first.num_points) << method.name;
    EXPECT_EQ(again.v_base_mps, first.v_base_mps) << method.name;
  }
}

// The table around the box is static: a centre on it gives about zero, the box beside it
// notwithstanding.
TEST(MotionFieldInputTest, StaticTableBesideMovingBoxIsAboutZero) {
  MotionField field;
  const MotionEstimate estimate =
      field.Estimate(previous(), current(), Vector3d(0.45, 0.10, 0.0));
  ASSERT_TRUE(estimate.valid);
  EXPECT_LT(estimate.v_base_mps.norm(), 0.03) << estimate.v_base_mps.transpose();
}

TEST(MotionFieldConfigTest, BadConfigurationThrows) {
  const auto bad = [](auto mutate) {
    MotionFieldConfig config;
    mutate(config);
    return config;
  };
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.radius_m = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.min_points = 0; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.max_points = 10; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.trim_fraction = 0.6; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.max_speed_mps = -1.0; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.flow_margin_px = -1; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.max_depth_step_m = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.max_patch_mismatch = 0.0; })),
               std::invalid_argument);
  EXPECT_THROW(MotionField(bad([](MotionFieldConfig& c) { c.min_tracked_fraction = 1.5; })),
               std::invalid_argument);
  EXPECT_NO_THROW(MotionField(bad([](MotionFieldConfig& c) { c.trim_fraction = 0.5; })));
}

}  // namespace
}  // namespace vfas::core
