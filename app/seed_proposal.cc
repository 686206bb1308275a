#include "app/seed_proposal.h"

#include <chrono>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "twin/renderer.h"
#include "twin/shape.h"

namespace vfas::app {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;
// The target is the nearest surface where its own depth is within this of the scene's, m.
constexpr float kMaskDepthToleranceM = 0.003f;

}  // namespace

Eigen::Isometry3d DrawRigidError(double translation_sigma_m, double rotation_sigma_rad,
                                 const Eigen::Vector3d& pivot, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const Eigen::Vector3d t(normal(rng), normal(rng), normal(rng));
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  if (axis.norm() < 1e-12) axis = Eigen::Vector3d::UnitZ();
  const double angle = rotation_sigma_rad * normal(rng);
  Eigen::Isometry3d E = Eigen::Isometry3d::Identity();
  E.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  E.translation() = pivot - E.linear() * pivot + translation_sigma_m * t;
  return E;
}

SeedProposalResult ProposeSeed(const SeedProposalSpec& spec, const twin::SimWorld& world,
                               const Eigen::Isometry3d& T_world_base, twin::SceneRenderer& renderer,
                               const twin::SimObject& target, const twin::RenderConfig& render,
                               core::GraspEvaluator& evaluator, const core::GraspFeasibility& feasibility,
                               std::uint64_t proposer_seed, std::uint64_t error_seed, int look) {
  if (look < 0) throw std::invalid_argument("ProposeSeed: look must be >= 0, got " + std::to_string(look));
  const auto start = std::chrono::steady_clock::now();
  // a later look: the same calibration, new depth noise and planner scatter
  const std::uint64_t look_seed = look == 0 ? error_seed : DeriveSeed(error_seed, static_cast<std::uint64_t>(look));
  SeedProposalResult r;
  r.time_s = world.time_s();
  twin::CameraView view = twin::MakeViewCamera(spec.camera);
  view.near_m = 0.5 * spec.depth.min_range_m;
  view.far_m = 4.0 * spec.depth.max_range_m;

  // (scene) -> colour, ideal depth; (target alone) -> its depth
  twin::RenderOutput scene_out, target_out;
  renderer.Render(view, &scene_out);
  twin::Renderer target_renderer(twin::RendererOptions{render.platform, render.device_index, {0.f, 0.f, 0.f, 1.f}});
  std::vector<twin::DrawItem> items;
  const Eigen::Isometry3d T_world_object = target.T_world_object();
  for (const twin::Shape& shape : target.model().visual) {
    items.push_back(
        twin::ShapeItem(target_renderer.AddMesh(twin::Tessellate(shape)), shape, T_world_object * shape.T_body_shape));
  }
  target_renderer.Render(items, view, &target_out);

  // (depths) -> the mask where the target is the nearest surface
  r.mask = cv::Mat(scene_out.depth.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < r.mask.rows; ++v) {
    const float* scene_row = scene_out.depth.ptr<float>(v);
    const float* target_row = target_out.depth.ptr<float>(v);
    std::uint8_t* mask_row = r.mask.ptr<std::uint8_t>(v);
    for (int u = 0; u < r.mask.cols; ++u) {
      if (target_row[u] > 0.f && scene_row[u] > 0.f && std::abs(scene_row[u] - target_row[u]) < kMaskDepthToleranceM) {
        mask_row[u] = 255;
        ++r.mask_pixels;
      }
    }
  }

  // (ideal depth) -> the camera's depth; (true extrinsic) -> the believed one
  cv::RNG depth_rng(look_seed ^ 0xD1B54A32D192ED03ull);
  r.frame.color = scene_out.color;
  r.frame.depth = scene_out.depth.clone();
  twin::ApplyDepthModel(spec.depth, scene_out.cos_incidence, depth_rng, &r.frame.depth);
  r.frame.intrinsics = view.intrinsics;
  r.frame.timestamp_s = r.time_s;
  r.T_base_camera_true = T_world_base.inverse() * view.T_world_camera;
  const Eigen::Vector3d pivot_base = T_world_base.inverse() * spec.camera.target_m;
  const Eigen::Isometry3d E = DrawRigidError(spec.calibration_translation_sigma_m,
                                             spec.calibration_rotation_sigma_deg * kRadPerDeg, pivot_base, error_seed);
  r.T_base_camera_believed = E * r.T_base_camera_true;
  r.frame.T_base_camera = r.T_base_camera_believed;
  r.calibration_error_m = (E * pivot_base - pivot_base).norm();
  r.calibration_error_rad = Eigen::AngleAxisd(E.linear()).angle();
  r.render_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  // (frame, mask) -> proposal -> the seed with the planner's own scatter
  core::SeedProposerConfig config = spec.proposer;
  config.seed = proposer_seed;
  core::SeedProposer proposer(config, evaluator);
  r.proposal = proposer.Propose(r.frame, r.mask, feasibility);
  if (r.proposal.found) {
    const Eigen::Isometry3d& T_best = r.proposal.best.T_base_grasp;
    const Eigen::Isometry3d G = DrawRigidError(spec.grasp_translation_sigma_m, spec.grasp_rotation_sigma_deg * kRadPerDeg,
                                               T_best.translation(), look_seed ^ 0x94D049BB133111EBull);
    r.T_base_seed = G * T_best;
  }
  return r;
}

}  // namespace vfas::app
