#include "twin/renderer.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/support/expect_throw.h"
#include "twin/egl_context.h"

namespace vfas::twin {
namespace {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

constexpr double kPi = std::numbers::pi;

/// A 320 x 240 camera with unequal focal lengths and a principal point off the image
/// centre, so that a misplaced principal point or a swapped axis shows.
core::CameraIntrinsics TestIntrinsics() {
  core::CameraIntrinsics k;
  k.width = 320;
  k.height = 240;
  k.fx = 300.0;
  k.fy = 280.0;
  k.cx = 150.3;
  k.cy = 130.7;
  return k;
}

Isometry3d Pose(const AngleAxisd& rotation, const Vector3d& translation) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = rotation.toRotationMatrix();
  T.translation() = translation;
  return T;
}

/// A camera pose that is neither the identity nor axis-aligned.
Isometry3d TiltedCameraPose() {
  return Pose(AngleAxisd(0.7, Vector3d(0.3, -1.0, 0.5).normalized()), Vector3d(0.4, -0.2, 1.1));
}

/// The view ray through pixel (u, v), scaled to unit depth: ((u - cx) / fx, (v - cy) / fy, 1).
Vector3d RayAtUnitDepth(const core::CameraIntrinsics& k, int u, int v) {
  return {(u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0};
}

/// Pixel (u, v) whose centre is nearest the projection of camera-frame point p.
std::pair<int, int> NearestPixel(const core::CameraIntrinsics& k, const Vector3d& p_camera) {
  return {static_cast<int>(std::lround(k.fx * p_camera.x() / p_camera.z() + k.cx)),
          static_cast<int>(std::lround(k.fy * p_camera.y() / p_camera.z() + k.cy))};
}

class RendererTest : public ::testing::Test {
 protected:
  RendererTest() {
    view_.intrinsics = TestIntrinsics();
    view_.near_m = 0.05;
    view_.far_m = 5.0;
  }

  /// Adds `shape` (tessellated) posed at T_world_mesh, returns its draw item.
  DrawItem Add(const Shape& shape, const Isometry3d& T_world_mesh, Rgba color = {},
               int segments = 48) {
    DrawItem item;
    item.mesh = renderer_.AddMesh(Tessellate(shape, segments));
    item.T_world_mesh = T_world_mesh;
    item.color = color;
    return item;
  }

  /// A box 10 m x 10 m x 1 cm whose front face (local z = -5 mm) is centred on the
  /// camera-frame point `p_camera` with outward normal `n_camera` pointing at the camera.
  DrawItem AddPlane(const Vector3d& p_camera, const Vector3d& n_camera, Rgba color = {}) {
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(-Vector3d::UnitZ(), n_camera);
    Isometry3d T_camera_plane = Isometry3d::Identity();
    T_camera_plane.linear() = q.toRotationMatrix();
    T_camera_plane.translation() = p_camera - 0.005 * n_camera;
    return Add(Shape::Box(Vector3d(5.0, 5.0, 0.005), Isometry3d::Identity()),
               view_.T_world_camera * T_camera_plane, color);
  }

  Renderer renderer_{RendererOptions{.background = {20.0f / 255, 40.0f / 255, 60.0f / 255, 1.0f}}};
  CameraView view_;
  RenderOutput out_;
};

TEST_F(RendererTest, OutputsHaveTheViewsSizeAndTypes) {
  renderer_.Render({}, view_, &out_);
  for (const cv::Mat* m : {&out_.color, &out_.depth, &out_.cos_incidence}) {
    EXPECT_EQ(m->rows, 240);
    EXPECT_EQ(m->cols, 320);
  }
  EXPECT_EQ(out_.color.type(), CV_8UC3);
  EXPECT_EQ(out_.depth.type(), CV_32FC1);
  EXPECT_EQ(out_.cos_incidence.type(), CV_32FC1);
}

TEST_F(RendererTest, NothingHitGivesBackgroundAndZeroDepth) {
  renderer_.Render({}, view_, &out_);
  EXPECT_EQ(cv::countNonZero(out_.depth), 0);
  EXPECT_EQ(cv::countNonZero(out_.cos_incidence), 0);
  const cv::Vec3b background(20, 40, 60);
  for (int v = 0; v < out_.color.rows; ++v) {
    for (int u = 0; u < out_.color.cols; ++u) {
      ASSERT_EQ(out_.color.at<cv::Vec3b>(v, u), background) << u << ", " << v;
    }
  }
}

TEST_F(RendererTest, PlaneFacingTheCameraHasItsDepthEverywhere) {
  view_.T_world_camera = TiltedCameraPose();
  const Rgba color{0.2f, 0.6f, 0.8f, 1.0f};
  const std::vector<DrawItem> items = {AddPlane({0.0, 0.0, 0.3}, -Vector3d::UnitZ(), color)};
  renderer_.Render(items, view_, &out_);
  const core::CameraIntrinsics& k = view_.intrinsics;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      ASSERT_NEAR(out_.depth.at<float>(v, u), 0.3, 0.001) << u << ", " << v;
      // |cos| between the plane normal (the optical axis) and the ray through the pixel
      const double cos_expected = 1.0 / RayAtUnitDepth(k, u, v).norm();
      ASSERT_NEAR(out_.cos_incidence.at<float>(v, u), cos_expected, 1e-3) << u << ", " << v;
    }
  }
  // Head-on, the colour reads true: (ambient + diffuse) x colour = colour.
  const cv::Vec3b centre = out_.color.at<cv::Vec3b>(131, 150);
  EXPECT_NEAR(centre[0], 51, 2);
  EXPECT_NEAR(centre[1], 153, 2);
  EXPECT_NEAR(centre[2], 204, 2);
}

// A printed surface (DrawItem::texture) darkens its colour by a pattern fixed to the mesh, down
// to (1 - contrast) of it and never brighter; the depth is untouched. Seen from the same camera,
// the pattern shifts with the surface.
TEST_F(RendererTest, APrintedPlaneVariesBetweenItsColourAndTheContrastBelowIt) {
  const Rgba color{0.2f, 0.6f, 0.8f, 1.0f};
  DrawItem plane = AddPlane({0.0, 0.0, 0.3}, -Vector3d::UnitZ(), color);
  plane.texture = 0.5f;
  renderer_.Render({plane}, view_, &out_);
  const cv::Rect centre(110, 70, 100, 100);  // near the optical axis: head-on, lit at full colour
  double lo = 255.0, hi = 0.0;
  for (int v = centre.y; v < centre.y + centre.height; ++v) {
    for (int u = centre.x; u < centre.x + centre.width; ++u) {
      const double green = out_.color.at<cv::Vec3b>(v, u)[1];
      lo = std::min(lo, green);
      hi = std::max(hi, green);
      ASSERT_NEAR(out_.depth.at<float>(v, u), 0.3, 0.001) << u << ", " << v;
    }
  }
  EXPECT_LE(hi, 153 + 2);
  EXPECT_GE(lo, 0.5 * 153 - 6);  // the headlight's falloff off-axis, a few levels
  EXPECT_GT(hi - lo, 0.3 * 153) << "the print shows";
  const cv::Mat before = out_.color.clone();
  plane.T_world_mesh = plane.T_world_mesh * Eigen::Translation3d(0.005, 0.0, 0.0);
  renderer_.Render({plane}, view_, &out_);
  EXPECT_GT(cv::norm(before(centre), out_.color(centre), cv::NORM_L1) / (centre.area() * 3.0), 2.0)
      << "the pattern moves with the surface";
}

TEST_F(RendererTest, SphereBackProjectsOntoItsSurface) {
  view_.T_world_camera = TiltedCameraPose();
  const double radius = 0.08;
  const Vector3d p_camera_centre(0.05, -0.03, 0.6);
  const Vector3d p_world_centre = view_.T_world_camera * p_camera_centre;
  const std::vector<DrawItem> items = {
      Add(Shape::Sphere(radius, Isometry3d::Identity()),
          Isometry3d(Eigen::Translation3d(p_world_centre)) *
              AngleAxisd(1.0, Vector3d(1.0, 2.0, 3.0).normalized()))};
  renderer_.Render(items, view_, &out_);

  const core::CameraIntrinsics& k = view_.intrinsics;
  int hits = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vector3d ray = RayAtUnitDepth(k, u, v);
      // distance from the sphere centre to the pixel's view ray, and the silhouette margin
      const double miss_distance = ray.cross(p_camera_centre).norm() / ray.norm();
      const double margin = 1.5 * p_camera_centre.z() / k.fx;
      const float z = out_.depth.at<float>(v, u);
      if (miss_distance < radius - margin) {
        EXPECT_GT(z, 0.0f) << u << ", " << v;
      }
      if (miss_distance > radius + margin) {
        EXPECT_EQ(z, 0.0f) << u << ", " << v;
      }
      if (z == 0.0f) continue;
      ++hits;
      const Vector3d p_world = view_.T_world_camera * (z * ray);
      ASSERT_NEAR((p_world - p_world_centre).norm(), radius, 0.002) << u << ", " << v;
    }
  }
  const double disc_pixels = kPi * (k.fx * radius / 0.6) * (k.fy * radius / 0.6);
  EXPECT_GT(hits, 0.9 * disc_pixels);
  const auto [u_centre, v_centre] = NearestPixel(k, p_camera_centre);
  EXPECT_NEAR(out_.depth.at<float>(v_centre, u_centre), 0.6 - radius, 0.002);
  EXPECT_GT(out_.cos_incidence.at<float>(v_centre, u_centre), 0.99f);
}

TEST_F(RendererTest, BoxesShowTheirColoursWhereTheyAre) {
  // Red up and to the left, blue down and to the right (the optical y axis points down).
  const Vector3d red_centre(-0.25, -0.1, 1.0);
  const Vector3d blue_centre(0.25, 0.1, 1.0);
  const double half = 0.1;
  const Shape box = Shape::Box(Vector3d::Constant(half), Isometry3d::Identity());
  const std::vector<DrawItem> items = {
      Add(box, Isometry3d(Eigen::Translation3d(red_centre)), {1.0f, 0.0f, 0.0f, 1.0f}),
      Add(box, Isometry3d(Eigen::Translation3d(blue_centre)), {0.0f, 0.0f, 1.0f, 1.0f})};
  renderer_.Render(items, view_, &out_);

  const core::CameraIntrinsics& k = view_.intrinsics;
  // Where a box may show: its front face at z - half and its back corners at z + half.
  const auto inside_bounds = [&](const Vector3d& c, int u, int v) {
    double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
    for (const double dz : {-half, half}) {
      const double z = c.z() + dz;
      for (const double dx : {-half, half}) {
        u_min = std::min(u_min, k.fx * (c.x() + dx) / z + k.cx);
        u_max = std::max(u_max, k.fx * (c.x() + dx) / z + k.cx);
      }
      for (const double dy : {-half, half}) {
        v_min = std::min(v_min, k.fy * (c.y() + dy) / z + k.cy);
        v_max = std::max(v_max, k.fy * (c.y() + dy) / z + k.cy);
      }
    }
    return u >= u_min - 1 && u <= u_max + 1 && v >= v_min - 1 && v <= v_max + 1;
  };
  const cv::Vec3b background(20, 40, 60);
  int red = 0, blue = 0;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const cv::Vec3b c = out_.color.at<cv::Vec3b>(v, u);
      const float z = out_.depth.at<float>(v, u);
      if (c == background) {
        ASSERT_EQ(z, 0.0f) << u << ", " << v;
      } else if (c[0] >= 89 && c[1] == 0 && c[2] == 0) {  // at least ambient 0.35 x 255
        ++red;
        ASSERT_LT(u, k.cx) << v;
        ASSERT_TRUE(inside_bounds(red_centre, u, v)) << u << ", " << v;
        ASSERT_GT(z, 0.0f);
      } else if (c[0] == 0 && c[1] == 0 && c[2] >= 89) {
        ++blue;
        ASSERT_GT(u, k.cx) << v;
        ASSERT_TRUE(inside_bounds(blue_centre, u, v)) << u << ", " << v;
        ASSERT_GT(z, 0.0f);
      } else {
        FAIL() << "unexpected colour " << c << " at " << u << ", " << v;
      }
    }
  }
  // Each front face alone covers (fx 0.2 / 0.9) x (fy 0.2 / 0.9) pixels.
  const double front_face_pixels = (k.fx * 0.2 / 0.9) * (k.fy * 0.2 / 0.9);
  EXPECT_GT(red, 0.95 * front_face_pixels);
  EXPECT_GT(blue, 0.95 * front_face_pixels);
  const auto [u_red, v_red] = NearestPixel(k, red_centre - Vector3d(0, 0, half));
  const auto [u_blue, v_blue] = NearestPixel(k, blue_centre - Vector3d(0, 0, half));
  EXPECT_GT(out_.color.at<cv::Vec3b>(v_red, u_red)[0], 240);
  EXPECT_GT(out_.color.at<cv::Vec3b>(v_blue, u_blue)[2], 240);
  EXPECT_NEAR(out_.depth.at<float>(v_red, u_red), 0.9, 1e-4);
  // between the boxes and in the corners: background, no depth
  for (const auto& [u, v] :
       {NearestPixel(k, {0.0, 0.0, 1.0}), std::pair{0, 0}, std::pair{k.width - 1, 0},
        std::pair{0, k.height - 1}, std::pair{k.width - 1, k.height - 1}}) {
    EXPECT_EQ(out_.color.at<cv::Vec3b>(v, u), background) << u << ", " << v;
    EXPECT_EQ(out_.depth.at<float>(v, u), 0.0f) << u << ", " << v;
    EXPECT_EQ(out_.cos_incidence.at<float>(v, u), 0.0f) << u << ", " << v;
  }
}

TEST_F(RendererTest, GeometryOutsideTheClipRangeIsNotDrawn) {
  view_.near_m = 0.1;
  view_.far_m = 2.0;
  // a plane before near, a box beyond far
  const std::vector<DrawItem> outside = {
      AddPlane({0.0, 0.0, 0.05}, -Vector3d::UnitZ()),
      Add(Shape::Box(Vector3d::Constant(0.5), Isometry3d::Identity()),
          Isometry3d(Eigen::Translation3d(0.0, 0.0, 3.0)))};
  renderer_.Render(outside, view_, &out_);
  EXPECT_EQ(cv::countNonZero(out_.depth), 0);
  EXPECT_EQ(cv::countNonZero(out_.cos_incidence), 0);

  // A plane through (0, 0, 1) steeply inclined (80 degrees): its far side crosses far_m.
  const Vector3d n = AngleAxisd(80.0 * kPi / 180.0, Vector3d::UnitX()) * -Vector3d::UnitZ();
  renderer_.Render({AddPlane({0.0, 0.0, 1.0}, n)}, view_, &out_);
  int clipped = 0;
  for (int v = 0; v < out_.depth.rows; ++v) {
    for (int u = 0; u < out_.depth.cols; ++u) {
      const float z = out_.depth.at<float>(v, u);
      if (z == 0.0f) {
        ++clipped;
        EXPECT_EQ(out_.cos_incidence.at<float>(v, u), 0.0f);
      } else {
        EXPECT_GE(z, view_.near_m - 1e-4);
        EXPECT_LE(z, view_.far_m + 1e-4);
      }
    }
  }
  EXPECT_GT(clipped, 0);
  EXPECT_LT(clipped, out_.depth.rows * out_.depth.cols);
}

TEST_F(RendererTest, CosIncidenceFollowsThePlaneTilt) {
  view_.T_world_camera = TiltedCameraPose();
  const core::CameraIntrinsics& k = view_.intrinsics;
  for (const double tilt_deg : {0.0, 60.0}) {
    SCOPED_TRACE("tilt " + std::to_string(tilt_deg) + " deg");
    const Vector3d p0(0.0, 0.0, 0.5);
    const Vector3d n = AngleAxisd(tilt_deg * kPi / 180.0, Vector3d::UnitY()) * -Vector3d::UnitZ();
    renderer_.Render({AddPlane(p0, n)}, view_, &out_);
    for (int v = 0; v < k.height; ++v) {
      for (int u = 0; u < k.width; ++u) {
        const Vector3d ray = RayAtUnitDepth(k, u, v);
        const double z_expected = n.dot(p0) / n.dot(ray);
        if (z_expected < view_.near_m || z_expected > view_.far_m) continue;
        ASSERT_NEAR(out_.depth.at<float>(v, u), z_expected, 1e-3 * z_expected) << u << ", " << v;
        ASSERT_NEAR(out_.cos_incidence.at<float>(v, u), std::abs(n.dot(ray)) / ray.norm(), 2e-3)
            << u << ", " << v;
      }
    }
    const auto [u0, v0] = NearestPixel(k, p0);
    EXPECT_NEAR(out_.cos_incidence.at<float>(v0, u0), std::cos(tilt_deg * kPi / 180.0), 0.02);
  }
}

TEST_F(RendererTest, OutputBuffersAreReusedForOneSize) {
  renderer_.Render({}, view_, &out_);
  const uchar* color = out_.color.data;
  const uchar* depth = out_.depth.data;
  renderer_.Render({}, view_, &out_);
  EXPECT_EQ(out_.color.data, color);
  EXPECT_EQ(out_.depth.data, depth);

  view_.intrinsics = core::CameraIntrinsics::FromFieldOfView(64, 48, 1.0, 0.8);
  renderer_.Render({AddPlane({0.0, 0.0, 0.7}, -Vector3d::UnitZ())}, view_, &out_);
  EXPECT_EQ(out_.depth.size(), cv::Size(64, 48));
  EXPECT_NEAR(out_.depth.at<float>(0, 0), 0.7, 1e-4);
  EXPECT_NEAR(out_.depth.at<float>(47, 63), 0.7, 1e-4);
}

TEST(RendererStandaloneTest, RenderersTakeTurnsOnOneThread) {
  CameraView view;
  view.intrinsics = core::CameraIntrinsics::FromFieldOfView(80, 60, 1.0, 0.8);
  const TriangleMesh box = Tessellate(Shape::Box(Vector3d(1.0, 1.0, 0.01), Isometry3d::Identity()));
  const auto render_at = [&](Renderer& renderer, double z_m) {
    DrawItem item;
    item.mesh = renderer.AddMesh(box);
    item.T_world_mesh = Eigen::Translation3d(0.0, 0.0, z_m + 0.01);
    RenderOutput out;
    renderer.Render({item}, view, &out);
    return out.depth.at<float>(30, 40);
  };
  Renderer first;
  auto second = std::make_unique<Renderer>();
  EXPECT_NEAR(render_at(first, 0.5), 0.5, 1e-5);
  EXPECT_NEAR(render_at(*second, 0.8), 0.8, 1e-5);
  EXPECT_NEAR(render_at(first, 0.6), 0.6, 1e-5);
  second.reset();
  EXPECT_NEAR(render_at(first, 0.7), 0.7, 1e-5);
}

TEST(RendererStandaloneTest, DescriptionNamesRendererAndPlatform) {
  const Renderer surfaceless(RendererOptions{.platform = EglPlatform::kSurfaceless});
  const std::string suffix = " [surfaceless]";
  const std::string& description = surfaceless.description();
  ASSERT_GT(description.size(), suffix.size());
  EXPECT_EQ(description.substr(description.size() - suffix.size()), suffix);

  const Renderer automatic;
  const std::string& chosen = automatic.description();
  const std::size_t bracket = chosen.rfind(" [");
  ASSERT_NE(bracket, std::string::npos) << chosen;
  const std::string platform = chosen.substr(bracket);
  EXPECT_TRUE(platform == suffix ||
              (platform.size() > 10 && platform.starts_with(" [device ") &&
               platform.ends_with("]") &&
               platform.find_first_not_of("0123456789", 9) == platform.size() - 1))
      << chosen;
}

TEST(RendererStandaloneTest, DevicePlatformRendersLikeSurfaceless) {
  std::unique_ptr<Renderer> device;
  try {
    device = std::make_unique<Renderer>(RendererOptions{.platform = EglPlatform::kDevice});
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "no EGL device here: " << e.what();
  }
  EXPECT_NE(device->description().find(" [device 0]"), std::string::npos) << device->description();
  Renderer surfaceless(RendererOptions{.platform = EglPlatform::kSurfaceless});
  CameraView view;
  view.intrinsics = TestIntrinsics();
  view.T_world_camera = TiltedCameraPose();
  const TriangleMesh sphere = Tessellate(Shape::Sphere(0.1, Isometry3d::Identity()), 24);
  const auto render = [&](Renderer& renderer) {
    DrawItem item;
    item.mesh = renderer.AddMesh(sphere);
    item.T_world_mesh = view.T_world_camera * Eigen::Translation3d(0.0, 0.0, 0.5);
    RenderOutput out;
    renderer.Render({item}, view, &out);
    return out;
  };
  const RenderOutput a = render(*device);
  const RenderOutput b = render(surfaceless);
  // Different rasterisers may break ties on silhouette edges differently.
  const int hits = cv::countNonZero(a.depth);
  EXPECT_GT(hits, 1000);
  int differing = 0;
  for (int v = 0; v < a.depth.rows; ++v) {
    for (int u = 0; u < a.depth.cols; ++u) {
      const float za = a.depth.at<float>(v, u);
      const float zb = b.depth.at<float>(v, u);
      if ((za == 0.0f) != (zb == 0.0f)) {
        ++differing;
      } else {
        EXPECT_NEAR(za, zb, 1e-4) << u << ", " << v;
      }
    }
  }
  EXPECT_LE(differing, hits / 100);
}

TEST(RendererStandaloneTest, MissingDeviceIsAnError) {
  try {
    Renderer renderer(RendererOptions{.platform = EglPlatform::kDevice, .device_index = 1000});
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    // the index when devices can be enumerated, the missing extension when not
    EXPECT_TRUE(what.find("1000") != std::string::npos ||
                what.find("EGL_EXT_") != std::string::npos)
        << what;
  }
}

TEST(RendererStandaloneTest, MisuseThrowsNamingTheValues) {
  Renderer renderer;
  CameraView view;
  view.intrinsics = core::CameraIntrinsics::FromFieldOfView(80, 60, 1.0, 0.8);
  RenderOutput out;
  const auto message = [](const auto& call) -> std::string {
    try {
      call();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "no exception";
  };
  DrawItem unknown;
  unknown.mesh = 7;
  EXPECT_NE(message([&] { renderer.Render({unknown}, view, &out); }).find("mesh id 7"),
            std::string::npos);
  CameraView bad_range = view;
  bad_range.near_m = 2.0;
  bad_range.far_m = 1.5;
  EXPECT_NE(message([&] { renderer.Render({}, bad_range, &out); }).find("far_m=1.5"),
            std::string::npos);
  CameraView bad_intrinsics = view;
  bad_intrinsics.intrinsics.fx = -1.0;
  EXPECT_NE(message([&] { renderer.Render({}, bad_intrinsics, &out); }).find("fx=-1"),
            std::string::npos);
  TriangleMesh mismatched = Tessellate(Shape::Sphere(0.1, Isometry3d::Identity()), 6);
  mismatched.normals.pop_back();
  EXPECT_NE(message([&] { renderer.AddMesh(mismatched); }).find("normals for"), std::string::npos);
  TriangleMesh out_of_range = Tessellate(Shape::Sphere(0.1, Isometry3d::Identity()), 6);
  out_of_range.indices[4] = 999;
  EXPECT_NE(message([&] { renderer.AddMesh(out_of_range); }).find("999"), std::string::npos);
}

TEST(EglErrorStringTest, NamesTheErrorAndItsHexCode) {
  EXPECT_EQ(internal::EglErrorString(EGL_BAD_ALLOC), "EGL_BAD_ALLOC (0x3003)");
  EXPECT_EQ(internal::EglErrorString(0x1234), "unknown EGL error (0x1234)");
}

TEST(ParseEglPlatformTest, ParsesNamesAndRejectsOthersNamingThem) {
  EXPECT_EQ(ParseEglPlatform("auto"), EglPlatform::kAuto);
  EXPECT_EQ(ParseEglPlatform("surfaceless"), EglPlatform::kSurfaceless);
  EXPECT_EQ(ParseEglPlatform("device"), EglPlatform::kDevice);
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { ParseEglPlatform("surfacless"); }, {"\"surfacless\""}));
  EXPECT_THROW(ParseEglPlatform("Auto"), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::twin
