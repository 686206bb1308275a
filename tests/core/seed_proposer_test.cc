#include "core/seed_proposer.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <tuple>

#include <gtest/gtest.h>

#include "core/geometric_evaluator.h"
#include "tests/core/synthetic_scene.h"

namespace vfas::core {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using synthetic::TabletopScene;

constexpr double kDeg = std::numbers::pi / 180.0;

/// A scene camera a metre from the tabletop box, looking down at it at about 35°.
Isometry3d SceneCamera() {
  const Vector3d eye(1.1, -0.45, 0.6), target(0.5, 0.0, 0.03);
  const Vector3d z = (target - eye).normalized();
  const Vector3d x = z.cross(Vector3d::UnitZ()).normalized();
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

CameraIntrinsics SceneIntrinsics() {
  return CameraIntrinsics::FromFieldOfView(640, 480, 69.0 * kDeg, 2.0 * std::atan(std::tan(34.5 * kDeg) * 0.75));
}

/// The rendered scene and the box's mask (pixels whose point lies on the box, from the known
/// geometry).
struct SceneView {
  RgbdFrame frame;
  cv::Mat mask;
};

SceneView RenderScene(const TabletopScene& scene, const Isometry3d& T_base_camera, double noise_m = 0.0) {
  SceneView view;
  view.frame = synthetic::RenderFrame(SceneIntrinsics(), T_base_camera, {scene.box}, scene.table_z_m, 0.0,
                                      noise_m, 7, 0.2, 3.0);
  view.mask = cv::Mat(view.frame.depth.size(), CV_8UC1, cv::Scalar(0));
  const CameraIntrinsics& k = view.frame.intrinsics;
  const Isometry3d T_box_camera = scene.box.T_base_box.inverse() * T_base_camera;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const float z = view.frame.depth.at<float>(v, u);
      if (z <= 0.f) continue;
      const Vector3d p = T_box_camera * Vector3d((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
      if ((p.cwiseAbs() - scene.box.half_extents_m).maxCoeff() < 0.004) view.mask.at<std::uint8_t>(v, u) = 255;
    }
  }
  return view;
}

/// A camera 0.6 m in front of a wall standing across base x, looking along −x at `height_m`.
Isometry3d LevelCamera(double height_m) {
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = Vector3d(0.0, 1.0, 0.0);   // image right: base +y
  T.linear().col(1) = Vector3d(0.0, 0.0, -1.0);  // image down: base −z
  T.linear().col(2) = Vector3d(-1.0, 0.0, 0.0);  // looking along −x
  T.translation() = Vector3d(1.1, 0.0, height_m);
  return T;
}

/// The wall's frame and mask: pixels within 2 mm of the wall, above the table.
SceneView RenderWall(const synthetic::SceneBox& wall, const Isometry3d& T_base_camera) {
  SceneView view;
  view.frame = synthetic::RenderFrame(SceneIntrinsics(), T_base_camera, {wall}, 0.0, 0.0, 0.001, 7, 0.2, 3.0);
  view.mask = cv::Mat(view.frame.depth.size(), CV_8UC1, cv::Scalar(0));
  const CameraIntrinsics& k = view.frame.intrinsics;
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const float z = view.frame.depth.at<float>(v, u);
      if (z <= 0.f) continue;
      const Vector3d p_base = T_base_camera * Vector3d((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
      const Vector3d p = wall.T_base_box.inverse() * p_base;
      if ((p.cwiseAbs() - wall.half_extents_m).maxCoeff() < 0.002 && p_base.z() > 0.004) {
        view.mask.at<std::uint8_t>(v, u) = 255;
      }
    }
  }
  return view;
}

// A mug's or bowl's wall from one side: the camera, below its top, sees the near face only,
// so no slab has the wall's points on both sides of its centre. The thin-wall rule grasps it
// from above, the fingers straddling the wall, closing across it.
TEST(SeedProposerTest, AThinWallSeenFromOneSideIsGraspedFromAboveAcrossIt) {
  const synthetic::SceneBox wall{synthetic::Pose({0.5, 0.0, 0.03}), {0.0025, 0.04, 0.03}};  // 5 mm thick, 6 cm tall
  const SceneView view = RenderWall(wall, LevelCamera(0.04));
  GeometricEvaluator evaluator;
  SeedProposerConfig config;
  config.max_approach_tilt_deg = 30.0;  // from above only (the face's own approach is level)
  config.thin_wall_max_m = 0.0;
  const SeedProposal both_sides = SeedProposer(config, evaluator).Propose(view.frame, view.mask);
  EXPECT_GT(both_sides.num_target_pixels, 500);
  EXPECT_EQ(both_sides.num_antipodal, 0);
  EXPECT_FALSE(both_sides.found);

  config.thin_wall_max_m = SeedProposerConfig{}.thin_wall_max_m;
  const SeedProposal proposal = SeedProposer(config, evaluator).Propose(view.frame, view.mask);
  ASSERT_TRUE(proposal.found);
  EXPECT_GT(proposal.num_antipodal, 0);
  for (const ProposedGrasp& g : proposal.ranked) {
    const Isometry3d& T = g.T_base_grasp;
    EXPECT_GT(T.linear().col(2).dot(-Vector3d::UnitZ()), std::cos(10.0 * kDeg));  // straight down
    EXPECT_GT(std::abs(T.linear().col(1).x()), std::cos(30.0 * kDeg));             // across the wall
    EXPECT_NEAR(T.translation().x(), 0.5025, 0.006);                             // on its near face
    EXPECT_LT(std::abs(T.translation().y()), 0.04);
    // the top between the finger tips and (within the noise) the fingers' base, 4.5 cm above
    EXPECT_LT(T.translation().z(), 0.06);
    EXPECT_GT(T.translation().z(), 0.06 - 0.045 - 0.005);
  }
}

// A wall taller than the fingers: a grasp low on it would put the palm into it, so only grasps
// within the fingers' reach of its top (seen or not) pass.
TEST(SeedProposerTest, TheThinWallRuleNeedsTheTopWithinTheFingersReach) {
  const synthetic::SceneBox wall{synthetic::Pose({0.5, 0.0, 0.1}), {0.0025, 0.04, 0.1}};  // 20 cm tall
  const SceneView view = RenderWall(wall, LevelCamera(0.1));
  GeometricEvaluator evaluator;
  SeedProposerConfig config;
  config.max_approach_tilt_deg = 30.0;
  config.num_points = 256;
  const SeedProposal proposal = SeedProposer(config, evaluator).Propose(view.frame, view.mask);
  ASSERT_TRUE(proposal.found);
  for (const ProposedGrasp& g : proposal.ranked) {
    // the wall may go on at most 2 cm past the fingers' base, 4.5 cm above the TCP
    EXPECT_GT(g.T_base_grasp.translation().z(), 0.2 - 0.045 - 0.02 - 0.005) << g.T_base_grasp.translation().transpose();
  }
}

/// Rates every crop the same, so that the proposer's own tests decide what is ranked.
class ConstantEvaluator final : public GraspEvaluator {
 public:
  void Evaluate(const CropBatch& crops, std::span<float> out_quality) override {
    ASSERT_EQ(out_quality.size(), static_cast<std::size_t>(crops.num_crops));
    for (float& q : out_quality) q = 0.5f;
  }
};

// A box taller than the opening, seen level from the front: the face's points in the slab pass
// the antipodal test as caps facing the approach, whatever lies beyond the slab. Closing up
// and down, or across the face off its centre, a finger would arrive inside the box; the hand
// rule leaves only the grasps across it whose fingers clear it.
TEST(SeedProposerTest, TheHandRuleRejectsAFingerArrivingInsideTheTarget) {
  const synthetic::SceneBox box{synthetic::Pose({0.5, 0.0, 0.06}), {0.03, 0.03, 0.06}};  // 6 × 6 × 12 cm
  const SceneView view = RenderWall(box, LevelCamera(0.06));
  ConstantEvaluator evaluator;
  SeedProposerConfig config;
  config.top_down = false;
  config.num_points = 128;
  config.max_feasibility_checks = 100000;  // rank every candidate
  // (level grasps closing up and down over the face's middle, level grasps closing across,
  // the largest sideways offset of the latter from the face's centre, m)
  const auto level_grasps = [&](double hand_collision_depth_m) {
    config.hand_collision_depth_m = hand_collision_depth_m;
    const SeedProposal proposal = SeedProposer(config, evaluator).Propose(view.frame, view.mask);
    int across = 0, up_down = 0;
    double offset = 0.0;
    for (const ProposedGrasp& g : proposal.ranked) {
      const Isometry3d& T = g.T_base_grasp;
      if (std::abs(T.linear().col(2).z()) > 0.3) continue;  // not a level approach
      const double vertical = std::abs(T.linear().col(1).z());
      if (vertical > 0.95 && std::abs(T.translation().y()) < 0.01) ++up_down;  // over the face's middle
      if (vertical < 0.05) {
        ++across;
        offset = std::max(offset, std::abs(T.translation().y()));
      }
    }
    return std::tuple{up_down, across, offset};
  };
  // off: a finger in the face, closing up and down or across it off its centre
  const auto [up_down_off, across_off, offset_off] = level_grasps(0.0);
  EXPECT_GT(up_down_off, 10);
  EXPECT_GT(offset_off, 0.015);
  // on: only the grasps across it whose fingers (4 cm from the centre) clear its 3 cm half-width
  const auto [up_down_on, across_on, offset_on] = level_grasps(SeedProposerConfig{}.hand_collision_depth_m);
  EXPECT_EQ(up_down_on, 0) << "of " << up_down_off;
  EXPECT_GT(across_on, 0);
  EXPECT_LT(offset_on, 0.01 + 0.003);

  config.hand_collision_depth_m = -0.001;
  EXPECT_THROW(config.Validate(), std::invalid_argument);
}

TEST(SeedProposerTest, ProposesATopGraspOnTheBoxThatTheEvaluatorLikes) {
  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera(), 0.001);
  GeometricEvaluator evaluator;
  SeedProposer proposer(SeedProposerConfig{}, evaluator);
  const SeedProposal proposal = proposer.Propose(view.frame, view.mask);
  ASSERT_TRUE(proposal.found);
  EXPECT_GT(proposal.num_target_pixels, 500);
  EXPECT_GT(proposal.num_antipodal, 20);
  EXPECT_LT(proposal.num_antipodal, proposal.num_sampled);
  const Isometry3d& T = proposal.best.T_base_grasp;
  // centred over the box (its top centre is (0.5, 0, 0.06)), fingers around its top, from above
  EXPECT_NEAR(T.translation().x(), 0.5, 0.012);
  EXPECT_NEAR(T.translation().y(), 0.0, 0.012);
  EXPECT_NEAR(T.translation().z(), 0.04, 0.015);
  EXPECT_GT(T.linear().col(2).dot(-Vector3d::UnitZ()), std::cos(25.0 * kDeg));
  EXPECT_GT(proposal.best.quality, 0.5);
  EXPECT_DOUBLE_EQ(proposal.best.feasibility, 1.0);
  // ranked best first
  for (std::size_t i = 1; i < proposal.ranked.size(); ++i) {
    EXPECT_GE(proposal.ranked[i - 1].rank, proposal.ranked[i].rank);
  }
}

TEST(SeedProposerTest, ACalibrationErrorMovesTheProposalWithIt) {
  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera());
  GeometricEvaluator evaluator;
  SeedProposer exact(SeedProposerConfig{}, evaluator);
  const SeedProposal a = exact.Propose(view.frame, view.mask);
  // the robot believes the camera sits 1.5 cm further along base +y than it does
  SceneView believed = view;
  believed.frame.T_base_camera.pretranslate(Vector3d(0.0, 0.015, 0.0));
  SeedProposer shifted(SeedProposerConfig{}, evaluator);
  const SeedProposal b = shifted.Propose(believed.frame, believed.mask);
  ASSERT_TRUE(a.found);
  ASSERT_TRUE(b.found);
  EXPECT_NEAR(b.best.T_base_grasp.translation().y() - a.best.T_base_grasp.translation().y(), 0.015, 0.006);
}

TEST(SeedProposerTest, FeasibilityRanksAndTurnsTheGraspAboutItsApproach) {
  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera());
  GeometricEvaluator evaluator;
  SeedProposer proposer(SeedProposerConfig{}, evaluator);
  // reachable only with the hand's x axis towards base +x (the other twin is "past a joint
  // limit"), better the nearer its closing axis is to base y
  int calls = 0;
  const GraspFeasibility feasibility = [&calls](const Isometry3d& T) -> std::optional<double> {
    ++calls;
    if (T.linear().col(0).x() < 0.0) return std::nullopt;
    return std::abs(T.linear().col(1).y());
  };
  const SeedProposal proposal = proposer.Propose(view.frame, view.mask, feasibility);
  ASSERT_TRUE(proposal.found);
  EXPECT_EQ(calls, proposal.num_feasibility_checks);
  EXPECT_GT(calls, 0);
  EXPECT_GE(proposal.best.T_base_grasp.linear().col(0).x(), 0.0);
  for (const ProposedGrasp& g : proposal.ranked) {
    EXPECT_GE(g.T_base_grasp.linear().col(0).x(), 0.0);
    EXPECT_NEAR(g.rank, g.quality * (0.5 + 0.5 * g.feasibility), 1e-12);
  }
}

TEST(SeedProposerTest, NothingReachableOrNoTargetFindsNothing) {
  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera());
  GeometricEvaluator evaluator;
  SeedProposer proposer(SeedProposerConfig{}, evaluator);
  const SeedProposal unreachable =
      proposer.Propose(view.frame, view.mask, [](const Isometry3d&) { return std::optional<double>(); });
  EXPECT_FALSE(unreachable.found);
  EXPECT_TRUE(unreachable.ranked.empty());
  const cv::Mat empty(view.mask.size(), CV_8UC1, cv::Scalar(0));
  const SeedProposal none = proposer.Propose(view.frame, empty);
  EXPECT_FALSE(none.found);
  EXPECT_EQ(none.num_target_pixels, 0);
}

TEST(SeedProposerTest, SameSeedSameProposal) {
  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera(), 0.001);
  GeometricEvaluator evaluator;
  SeedProposer a(SeedProposerConfig{}, evaluator), b(SeedProposerConfig{}, evaluator);
  const SeedProposal pa = a.Propose(view.frame, view.mask), pb = b.Propose(view.frame, view.mask);
  ASSERT_TRUE(pa.found);
  EXPECT_TRUE(pa.best.T_base_grasp.isApprox(pb.best.T_base_grasp, 0.0));
  EXPECT_EQ(pa.num_antipodal, pb.num_antipodal);
}

TEST(SeedProposerTest, RejectsBadInput) {
  GeometricEvaluator evaluator;
  SeedProposerConfig config;
  config.num_points = 0;
  EXPECT_THROW(SeedProposer(config, evaluator), std::invalid_argument);
  config = {};
  config.depths_m.clear();
  EXPECT_THROW(SeedProposer(config, evaluator), std::invalid_argument);
  config = {};
  config.feasibility_weight = 1.5;
  EXPECT_THROW(SeedProposer(config, evaluator), std::invalid_argument);
  config = {};
  config.thin_wall_max_m = 0.05;  // wider than the opening's half-width
  EXPECT_THROW(SeedProposer(config, evaluator), std::invalid_argument);

  const TabletopScene scene;
  const SceneView view = RenderScene(scene, SceneCamera());
  SeedProposer proposer(SeedProposerConfig{}, evaluator);
  EXPECT_THROW(proposer.Propose(view.frame, cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(proposer.Propose(view.frame, cv::Mat(view.mask.size(), CV_32FC1, cv::Scalar(0))),
               std::invalid_argument);
  RgbdFrame no_depth = view.frame;
  no_depth.depth = cv::Mat();
  EXPECT_THROW(proposer.Propose(no_depth, view.mask), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::core
