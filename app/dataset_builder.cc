#include "app/dataset_builder.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/grasp_dataset.h"
#include "core/vfas_tracker.h"
#include "twin/procedural_objects.h"
#include "twin/sim_camera.h"
#include "twin/sim_robot.h"
#include "twin/sim_world.h"

namespace vfas::app {

namespace {

namespace fs = std::filesystem;
using core::GraspSampleKind;
using Eigen::Isometry3d;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

constexpr char kTcpLink[] = "panda_hand_tcp";
constexpr int kCatalogueSize = 8;
// Views drawn for a tabletop frame before falling back to a floating object.
constexpr int kTabletopViewTries = 8;
// A hand point this close above the table top (object frame z) counts as in the table, m.
constexpr double kTableClearanceM = 0.002;
// Where objects not in view are parked (beyond any camera's far plane), m.
const Vector3d kParked(0.0, 0.0, 1000.0);

double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

template <typename T>
void Require(bool ok, const char* field, T value, const char* rule) {
  if (ok) return;
  std::ostringstream s;
  s << "GraspDatasetConfig: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

void RequireRange(double lo, double hi, const char* lo_field, const char* hi_field, double bound) {
  Require(std::isfinite(lo) && lo >= 0.0, lo_field, lo, "finite and >= 0");
  Require(std::isfinite(hi) && hi >= lo && hi <= bound, hi_field, hi, "in [its min, bound]");
}

/// A grasp to observe, with its physics label.
struct Candidate {
  Isometry3d T_object_grasp = Isometry3d::Identity();
  GraspSampleKind kind = GraspSampleKind::kAntipodal;
  twin::GraspOutcome outcome = twin::GraspOutcome::kCollision;
};

/// Candidates cropped from one frame; the camera backs off from the first.
using ViewGroup = std::vector<Candidate>;

/// What one object produced.
struct ObjectResult {
  std::vector<core::GraspSample> samples;
  int candidates = 0;           // collision-free antipodal candidates labelled
  int screened_collisions = 0;  // frames the collision screen turned down
  int labels = 0;               // physics labels computed (candidates and offsets)
  std::array<int, 4> outcomes{};                            // per GraspOutcome, over samples
  std::array<int, core::kNumGraspSampleKinds> kind_samples{};
  std::array<int, core::kNumGraspSampleKinds> kind_positives{};
  int tabletop_views = 0;
  int floating_views = 0;
  long crop_points = 0;
  int empty_crops = 0;
  double sample_s = 0.0, label_s = 0.0, render_s = 0.0, total_s = 0.0;
};

twin::RobotConfig HandRobotConfig(const std::string& urdf_path) {
  twin::RobotConfig config;
  config.urdf_path = urdf_path;
  config.q_initial = {};
  config.acceleration_limits = {};
  config.gripper_width_initial_m = 0.08;
  return config;
}

Isometry3d Translation(const Vector3d& p) { return Isometry3d(Eigen::Translation3d(p)); }

/// A unit vector uniformly on the sphere.
Vector3d RandomAxis(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (;;) {
    const Vector3d v(n(rng), n(rng), n(rng));
    if (v.norm() > 1e-6) return v.normalized();
  }
}

double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

double RandomSign(std::mt19937_64& rng) { return Uniform(rng, 0.0, 1.0) < 0.5 ? -1.0 : 1.0; }

/// A hard negative of `kind` made from `T_object_grasp` (offsets in the grasp frame).
Isometry3d Offset(const GraspDatasetConfig& c, GraspSampleKind kind, const Isometry3d& T_object_grasp,
                  std::mt19937_64& rng) {
  switch (kind) {
    case GraspSampleKind::kOffsetApproach:
      return T_object_grasp *
             Translation(Vector3d(0, 0, RandomSign(rng) * Uniform(rng, c.offset_approach_min_m, c.offset_approach_max_m)));
    case GraspSampleKind::kOffsetLateral: {
      Vector3d d = Vector3d::Zero();
      d[Uniform(rng, 0.0, 1.0) < 0.5 ? 0 : 1] = RandomSign(rng) * Uniform(rng, c.offset_lateral_min_m, c.offset_lateral_max_m);
      return T_object_grasp * Translation(d);
    }
    case GraspSampleKind::kOffsetRotation: {
      const Vector3d axis = RandomAxis(rng);
      const double angle = RandomSign(rng) * Uniform(rng, c.offset_rotation_min_rad, c.offset_rotation_max_rad);
      return T_object_grasp * Isometry3d(Eigen::AngleAxisd(angle, axis));
    }
    case GraspSampleKind::kAntipodal:
      break;
  }
  throw std::logic_error("Offset: not an offset kind");
}

/// Corners of the open hand's bodies (fingers, palm), in the TCP frame (core's PandaHandGeometry).
std::vector<Vector3d> HandCorners() {
  const core::PandaHandGeometry h;
  std::vector<Vector3d> corners;
  for (const double sx : {-1.0, 1.0}) {
    for (const double sy : {-1.0, 1.0}) {
      for (const double z : {h.finger_z_min_m, h.finger_z_max_m}) {
        corners.emplace_back(sx * h.finger_half_width_x_m, sy * (h.opening_half_width_m + h.finger_thickness_m), z);
      }
      for (const double z : {h.palm_z_min_m, h.palm_z_max_m}) {
        corners.emplace_back(sx * h.palm_half_x_m, sy * h.palm_half_y_m, z);
      }
    }
  }
  return corners;
}

/// The table drawn under tabletop views: a 1.0 × 1.2 × 0.05 m box whose frame is its top's centre.
twin::ObjectModel TableModel() {
  const twin::TableConfig table;
  twin::ObjectModel model;
  model.name = "table";
  const twin::Shape box = twin::Shape::Box(0.5 * table.size_m, Translation(Vector3d(0, 0, -0.5 * table.size_m.z())),
                                           table.color);
  model.visual = {box};
  model.collision = {box};
  model.mass_kg = 10.0;
  return model;
}

/// Renders wrist-camera frames of one object and crops them as the tracker does. The hand is
/// fixed at the world origin; the object and the table are placed relative to it (nothing is
/// ever stepped).
class Observer final {
 public:
  Observer(const GraspDatasetConfig& config, const twin::ObjectModel& model)
      : config_(config),
        world_(twin::PhysicsConfig{}),
        hand_(world_, HandRobotConfig(config.labeler.hand_urdf_path.empty() ? twin::DefaultHandUrdfPath()
                                                                            : config.labeler.hand_urdf_path)),
        object_(world_.AddObject("object", model, Translation(kParked))),
        table_(world_.AddObject("table", TableModel(), Translation(kParked + Vector3d(0, 0, 10)))),
        renderer_(world_, config.render),
        cropper_(config.crop),
        hand_corners_(HandCorners()) {
    T_world_tcp_ = hand_.T_world_link(kTcpLink);
    T_tcp_camera_ = T_world_tcp_.inverse() * hand_.T_world_link(config.camera.frame);
  }

  /// Renders one frame for `group` and appends one sample per member to `out`.
  void Observe(const ViewGroup& group, int object_index, std::mt19937_64& rng, ObjectResult* out) {
    // (group) -> viewing pose of the TCP, and whether the object stands on a table
    const Isometry3d& T_object_base = group.front().T_object_grasp;
    const bool want_table = Uniform(rng, 0.0, 1.0) < config_.tabletop_fraction;
    bool on_table = false;
    Isometry3d T_object_view = DrawView(T_object_base, rng);
    if (want_table) {
      for (int attempt = 0; attempt < kTabletopViewTries && !on_table; ++attempt) {
        if (attempt > 0) T_object_view = DrawView(T_object_base, rng);
        on_table = AboveTable(T_object_base) && AboveTable(T_object_view) &&
                   (T_object_view * T_tcp_camera_).translation().z() > 0.02;
      }
    }
    (on_table ? out->tabletop_views : out->floating_views) += 1;

    // (view) -> scene placed around the fixed hand -> frame
    const Isometry3d T_world_object = T_world_tcp_ * T_object_view.inverse();
    object_.SetPose(T_world_object);
    if (on_table) {
      const Vector3d shift(Uniform(rng, -0.3, 0.3), Uniform(rng, -0.3, 0.3), 0.0);
      const double yaw = Uniform(rng, -std::numbers::pi, std::numbers::pi);
      table_.SetPose(T_world_object * Translation(shift) * Isometry3d(Eigen::AngleAxisd(yaw, Vector3d::UnitZ())));
    } else {
      table_.SetPose(Translation(kParked + Vector3d(0, 0, 10)));
    }
    twin::SimWristCamera camera(renderer_, world_, hand_, config_.camera, rng());
    const core::RgbdFrame frame = camera.Capture();

    // (frame, grasps) -> crops, as the tracker: bounded back-projection, then GraspCropper
    poses_.clear();
    for (const Candidate& c : group) poses_.push_back(T_world_object * c.T_object_grasp);
    core::BackProjectInBounds(frame, core::CropBoxesBounds(config_.crop, poses_), config_.max_depth_samples,
                              &scene_);
    cropper_.Crop(scene_, poses_, &batch_);

    // (crops) -> samples with the training noise
    std::normal_distribution<double> noise(0.0, 1.0);
    for (std::size_t k = 0; k < group.size(); ++k) {
      const Candidate& c = group[k];
      core::GraspSample s;
      s.object_index = object_index;
      s.success = c.outcome == twin::GraspOutcome::kSuccess;
      s.kind = c.kind;
      s.num_closing_points = batch_.num_closing_points[k];
      s.T_object_grasp = c.T_object_grasp;
      const int n = batch_.num_points[k];
      const std::span<const float> crop = batch_.crop(static_cast<int>(k));
      s.points_grasp.assign(crop.begin(), crop.begin() + 3 * n);
      if (config_.point_noise_m > 0.0) {
        for (float& v : s.points_grasp) v += static_cast<float>(config_.point_noise_m * noise(rng));
      }
      out->crop_points += n;
      if (n == 0) ++out->empty_crops;
      out->samples.push_back(std::move(s));
    }
  }

 private:
  /// The TCP backed off from `T_object_grasp` along −z, jittered, on either symmetric side.
  Isometry3d DrawView(const Isometry3d& T_object_grasp, std::mt19937_64& rng) const {
    const double standoff = Uniform(rng, config_.standoff_min_m, config_.standoff_max_m);
    const Vector3d shift(Uniform(rng, -config_.view_jitter_m, config_.view_jitter_m),
                         Uniform(rng, -config_.view_jitter_m, config_.view_jitter_m), -standoff);
    const Vector3d axis = RandomAxis(rng);
    const double angle = Uniform(rng, 0.0, config_.view_jitter_rad);
    const double flip = Uniform(rng, 0.0, 1.0) < 0.5 ? 0.0 : std::numbers::pi;
    return T_object_grasp * Translation(shift) * Isometry3d(Eigen::AngleAxisd(angle, axis)) *
           Isometry3d(Eigen::AngleAxisd(flip, Vector3d::UnitZ()));
  }

  /// Whether the open hand with its TCP at `T_object_tcp` stays above a table at object z = 0.
  bool AboveTable(const Isometry3d& T_object_tcp) const {
    return std::all_of(hand_corners_.begin(), hand_corners_.end(), [&](const Vector3d& p) {
      return (T_object_tcp * p).z() > kTableClearanceM;
    });
  }

  const GraspDatasetConfig& config_;
  twin::SimWorld world_;
  twin::SimRobot hand_;
  twin::SimObject& object_;
  twin::SimObject& table_;
  twin::SceneRenderer renderer_;
  core::GraspCropper cropper_;
  std::vector<Vector3d> hand_corners_;
  Isometry3d T_world_tcp_ = Isometry3d::Identity();
  Isometry3d T_tcp_camera_ = Isometry3d::Identity();
  // workspace
  std::vector<Isometry3d> poses_;
  std::vector<Eigen::Vector3f> scene_;
  core::CropBatch batch_;
};

/// The generator of object `index`: depends on the seed and the index only.
std::mt19937_64 ObjectRng(std::uint64_t seed, int index) {
  std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                    static_cast<std::uint32_t>(index), 0x76676473u};
  return std::mt19937_64(seq);
}

ObjectResult ProcessObject(const GraspDatasetConfig& config, const DatasetObject& object, int index) {
  const Clock::time_point t_start = Clock::now();
  ObjectResult r;
  std::mt19937_64 rng = ObjectRng(config.seed, index);

  // (object) -> collision-free antipodal candidates; the frames turned down kept aside
  Clock::time_point t = Clock::now();
  const twin::AntipodalSampler sampler(object.model, config.sampler);
  const twin::GraspLabeler labeler(object.model, config.labeler);
  twin::HandCollisionChecker checker(labeler);
  std::vector<Isometry3d> collisions;
  const std::vector<twin::AntipodalGrasp> grasps =
      sampler.Sample(config.grasps_per_object, &rng, [&](const twin::AntipodalGrasp& g) {
        if (!checker.InCollision(g.T_object_grasp)) return true;
        collisions.push_back(g.T_object_grasp);
        return false;
      });
  r.candidates = static_cast<int>(grasps.size());
  r.screened_collisions = static_cast<int>(collisions.size());
  r.sample_s = SecondsSince(t);

  // (candidates) -> labels; positives get their hard negatives, labelled too
  t = Clock::now();
  constexpr std::array<GraspSampleKind, 3> kOffsetKinds = {
      GraspSampleKind::kOffsetApproach, GraspSampleKind::kOffsetLateral, GraspSampleKind::kOffsetRotation};
  std::vector<ViewGroup> groups;
  for (const twin::AntipodalGrasp& g : grasps) {
    ViewGroup group = {{g.T_object_grasp, GraspSampleKind::kAntipodal, labeler.Label(g.T_object_grasp).outcome}};
    ++r.labels;
    if (group.front().outcome == twin::GraspOutcome::kSuccess) {
      const auto first = static_cast<std::size_t>(Uniform(rng, 0.0, 1.0) * kOffsetKinds.size()) % kOffsetKinds.size();
      for (int k = 0; k < config.offsets_per_positive; ++k) {
        const GraspSampleKind kind = kOffsetKinds[(first + static_cast<std::size_t>(k)) % kOffsetKinds.size()];
        const Isometry3d T = Offset(config, kind, g.T_object_grasp, rng);
        group.push_back({T, kind, labeler.Label(T).outcome});
        ++r.labels;
      }
    }
    groups.push_back(std::move(group));
  }
  // (collisions) -> a random subset as negatives, each in its own frame
  const auto num_collisions = std::min<std::size_t>(
      collisions.size(),
      static_cast<std::size_t>(std::llround(config.collision_negatives_per_candidate * static_cast<double>(grasps.size()))));
  for (std::size_t i = 0; i < num_collisions; ++i) {
    const auto j = i + static_cast<std::size_t>(Uniform(rng, 0.0, 1.0) * static_cast<double>(collisions.size() - i));
    std::swap(collisions[i], collisions[std::min(j, collisions.size() - 1)]);
    groups.push_back({{collisions[i], GraspSampleKind::kAntipodal, twin::GraspOutcome::kCollision}});
  }
  r.label_s = SecondsSince(t);

  // (groups) -> frames -> crops -> samples
  t = Clock::now();
  Observer observer(config, object.model);
  for (const ViewGroup& group : groups) observer.Observe(group, index, rng, &r);
  for (std::size_t i = 0, k = 0; i < groups.size(); ++i) {
    for (const Candidate& c : groups[i]) {
      const core::GraspSample& s = r.samples[k++];
      ++r.outcomes[static_cast<std::size_t>(c.outcome)];
      ++r.kind_samples[static_cast<std::size_t>(s.kind)];
      if (s.success) ++r.kind_positives[static_cast<std::size_t>(s.kind)];
    }
  }
  r.render_s = SecondsSince(t);
  r.total_s = SecondsSince(t_start);
  return r;
}

nlohmann::json ConfigJson(const GraspDatasetConfig& c) {
  const twin::AntipodalSamplerConfig& s = c.sampler;
  const twin::GraspLabelerConfig& l = c.labeler;
  const core::GraspCropConfig& k = c.crop;
  const twin::WristCameraConfig& w = c.camera;
  return {
      {"objects", to_string(c.objects)},
      {"num_objects", c.num_objects},
      {"seed", c.seed},
      {"jobs", c.jobs},
      {"shard_size", c.shard_size},
      {"grasps_per_object", c.grasps_per_object},
      {"offsets_per_positive", c.offsets_per_positive},
      {"collision_negatives_per_candidate", c.collision_negatives_per_candidate},
      {"offset_approach_m", {c.offset_approach_min_m, c.offset_approach_max_m}},
      {"offset_lateral_m", {c.offset_lateral_min_m, c.offset_lateral_max_m}},
      {"offset_rotation_rad", {c.offset_rotation_min_rad, c.offset_rotation_max_rad}},
      {"tabletop_fraction", c.tabletop_fraction},
      {"standoff_m", {c.standoff_min_m, c.standoff_max_m}},
      {"view_jitter_m", c.view_jitter_m},
      {"view_jitter_rad", c.view_jitter_rad},
      {"point_noise_m", c.point_noise_m},
      {"max_depth_samples", c.max_depth_samples},
      {"sampler",
       {{"friction_coefficient", s.friction_coefficient},
        {"width_m", {s.min_width_m, s.max_width_m}},
        {"depth_m", {s.min_depth_m, s.max_depth_m}},
        {"frames_per_contact_pair", s.frames_per_contact_pair},
        {"max_attempts_per_grasp", s.max_attempts_per_grasp},
        {"round_segments", s.round_segments}}},
      {"labeler",
       {{"time_step_s", l.time_step_s},
        {"solver_iterations", l.solver_iterations},
        {"gravity_mps2", l.gravity_mps2},
        {"hang_s", l.hang_s},
        {"max_slip_m", std::isfinite(l.max_slip_m) ? nlohmann::json(l.max_slip_m) : nlohmann::json()},
        {"collision_tolerance_m", l.collision_tolerance_m},
        {"preclose_clearance_m", l.preclose_clearance_m},
        {"grasp_speed_mps", l.grasp_speed_mps},
        {"grasp_force_n", l.grasp_force_n},
        {"close_timeout_s", l.close_timeout_s},
        {"shake_linear_mps2", l.shake_linear_mps2},
        {"shake_angular_radps2", l.shake_angular_radps2},
        {"shake_period_s", l.shake_period_s},
        {"settle_s", l.settle_s},
        {"contact_distance_m", l.contact_distance_m}}},
      {"crop",
       {{"box_half_x_m", k.box_half_x_m},
        {"box_half_y_m", k.box_half_y_m},
        {"box_z_m", {k.box_z_min_m, k.box_z_max_m}},
        {"points_per_crop", k.points_per_crop},
        {"closing_half_x_m", k.closing_half_x_m},
        {"closing_half_y_m", k.closing_half_y_m},
        {"closing_z_m", {k.closing_z_min_m, k.closing_z_max_m}},
        {"max_union_points", k.max_union_points}}},
      {"camera",
       {{"size", {w.width, w.height}},
        {"fov_deg", {w.hfov_deg, w.vfov_deg}},
        {"range_m", {w.min_range_m, w.max_range_m}},
        {"frame", w.frame},
        {"noise", w.noise},
        {"depth_noise_base_m", w.depth_noise_base_m},
        {"depth_noise_quadratic_per_m", w.depth_noise_quadratic_per_m},
        {"grazing_angle_deg", w.grazing_angle_deg},
        {"grazing_dropout", w.grazing_dropout}}},
  };
}

/// Running totals for the summary.
struct Tally {
  long samples = 0, positives = 0;
  void Add(long n, long p) {
    samples += n;
    positives += p;
  }
  nlohmann::json Json() const {
    return {{"samples", samples},
            {"positive", positives},
            {"positive_ratio", samples > 0 ? static_cast<double>(positives) / static_cast<double>(samples) : 0.0}};
  }
};

void PrepareOutDir(const fs::path& out_dir, bool overwrite) {
  std::error_code ec;
  if (fs::exists(out_dir) && !fs::is_directory(out_dir)) {
    throw std::invalid_argument("dataset: '" + out_dir.string() + "' exists and is not a folder");
  }
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("dataset: cannot create '" + out_dir.string() + "': " + ec.message());
  std::vector<fs::path> existing;
  for (const fs::directory_entry& e : fs::directory_iterator(out_dir)) {
    const std::string name = e.path().filename().string();
    if (name == "summary.json" || (name.rfind("shard_", 0) == 0 && e.path().extension() == ".vgd")) {
      existing.push_back(e.path());
    }
  }
  if (existing.empty()) return;
  if (!overwrite) {
    throw std::invalid_argument("dataset: '" + out_dir.string() + "' already holds a dataset (" +
                                existing.front().filename().string() + ", ...); pick another folder or overwrite it");
  }
  for (const fs::path& p : existing) fs::remove(p);
}

}  // namespace

DatasetObjectSet ParseDatasetObjectSet(std::string_view name) {
  if (name == "catalogue") return DatasetObjectSet::kCatalogue;
  if (name == "procedural") return DatasetObjectSet::kProcedural;
  if (name == "all") return DatasetObjectSet::kAll;
  throw std::invalid_argument("unknown object set '" + std::string(name) + "'; known: catalogue, procedural, all");
}

std::string_view to_string(DatasetObjectSet set) {
  switch (set) {
    case DatasetObjectSet::kCatalogue: return "catalogue";
    case DatasetObjectSet::kProcedural: return "procedural";
    case DatasetObjectSet::kAll: return "all";
  }
  return "unknown";
}

void GraspDatasetConfig::Validate() const {
  Require(num_objects >= 1 && num_objects <= 100000, "num_objects", num_objects, "in [1, 100000]");
  Require(objects != DatasetObjectSet::kCatalogue || num_objects <= kCatalogueSize, "num_objects", num_objects,
          "at most 8 with the catalogue objects only");
  Require(jobs >= 1 && jobs <= 256, "jobs", jobs, "in [1, 256]");
  Require(shard_size >= 1 && shard_size <= 10000000, "shard_size", shard_size, "in [1, 10000000]");
  Require(grasps_per_object >= 1 && grasps_per_object <= 1000000, "grasps_per_object", grasps_per_object,
          "in [1, 1000000]");
  Require(offsets_per_positive >= 0 && offsets_per_positive <= 100, "offsets_per_positive", offsets_per_positive,
          "in [0, 100]");
  Require(std::isfinite(collision_negatives_per_candidate) && collision_negatives_per_candidate >= 0.0 &&
              collision_negatives_per_candidate <= 100.0,
          "collision_negatives_per_candidate", collision_negatives_per_candidate, "in [0, 100]");
  RequireRange(offset_approach_min_m, offset_approach_max_m, "offset_approach_min_m", "offset_approach_max_m", 0.2);
  RequireRange(offset_lateral_min_m, offset_lateral_max_m, "offset_lateral_min_m", "offset_lateral_max_m", 0.2);
  RequireRange(offset_rotation_min_rad, offset_rotation_max_rad, "offset_rotation_min_rad", "offset_rotation_max_rad",
               std::numbers::pi);
  Require(std::isfinite(tabletop_fraction) && tabletop_fraction >= 0.0 && tabletop_fraction <= 1.0,
          "tabletop_fraction", tabletop_fraction, "in [0, 1]");
  Require(std::isfinite(standoff_min_m) && standoff_min_m > 0.0, "standoff_min_m", standoff_min_m, "> 0");
  Require(std::isfinite(standoff_max_m) && standoff_max_m >= standoff_min_m && standoff_max_m <= 2.0,
          "standoff_max_m", standoff_max_m, "in [standoff_min_m, 2]");
  Require(std::isfinite(view_jitter_m) && view_jitter_m >= 0.0 && view_jitter_m <= 0.2, "view_jitter_m",
          view_jitter_m, "in [0, 0.2]");
  Require(std::isfinite(view_jitter_rad) && view_jitter_rad >= 0.0 && view_jitter_rad <= std::numbers::pi,
          "view_jitter_rad", view_jitter_rad, "in [0, pi]");
  Require(std::isfinite(point_noise_m) && point_noise_m >= 0.0 && point_noise_m <= 0.02, "point_noise_m",
          point_noise_m, "in [0, 0.02]");
  Require(max_depth_samples >= 1, "max_depth_samples", max_depth_samples, ">= 1");
  sampler.Validate();
  labeler.Validate();
  crop.Validate();
}

std::vector<DatasetObject> DatasetObjects(const GraspDatasetConfig& config) {
  config.Validate();
  std::vector<DatasetObject> objects;
  if (config.objects != DatasetObjectSet::kProcedural) {
    for (const std::string& name : twin::CatalogObjectNames()) {
      if (static_cast<int>(objects.size()) == config.num_objects) break;
      objects.push_back({twin::MakeCatalogObject(name), "catalogue"});
    }
  }
  if (config.objects != DatasetObjectSet::kCatalogue) {
    for (int i = 0; static_cast<int>(objects.size()) < config.num_objects; ++i) {
      twin::ObjectModel model = twin::MakeProceduralSeriesObject(i, config.seed);
      const auto kind = static_cast<twin::ProceduralKind>(i % twin::kNumProceduralKinds);
      objects.push_back({std::move(model), std::string(twin::to_string(kind))});
    }
  }
  return objects;
}

nlohmann::json BuildGraspDataset(const GraspDatasetConfig& config, const fs::path& out_dir, bool overwrite,
                                 const std::function<void(const DatasetProgress&)>& progress) {
  const Clock::time_point t_start = Clock::now();
  const std::vector<DatasetObject> objects = DatasetObjects(config);
  PrepareOutDir(out_dir, overwrite);
  std::vector<std::string> names;
  for (const DatasetObject& o : objects) names.push_back(o.model.name);

  // (objects) -> results, on config.jobs threads, handed to this thread in object order
  std::vector<std::optional<ObjectResult>> results(objects.size());
  std::mutex mutex;
  std::condition_variable ready;
  std::exception_ptr error;
  std::atomic<int> next{0};
  std::atomic<bool> failed{false};
  auto work = [&] {
    for (int i = next++; i < static_cast<int>(objects.size()) && !failed; i = next++) {
      try {
        ObjectResult r = ProcessObject(config, objects[static_cast<std::size_t>(i)], i);
        const std::lock_guard<std::mutex> lock(mutex);
        results[static_cast<std::size_t>(i)] = std::move(r);
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(mutex);
        if (!failed.exchange(true)) {
          const std::string what = "dataset: object '" + objects[static_cast<std::size_t>(i)].model.name + "': " + e.what();
          if (dynamic_cast<const std::invalid_argument*>(&e)) {
            error = std::make_exception_ptr(std::invalid_argument(what));
          } else {
            error = std::make_exception_ptr(std::runtime_error(what));
          }
        }
      }
      ready.notify_all();
    }
  };
  std::vector<std::thread> threads;
  const int num_threads = std::min<int>(config.jobs, static_cast<int>(objects.size()));
  for (int t = 0; t < num_threads; ++t) threads.emplace_back(work);
  const auto join = [&] {
    for (std::thread& t : threads) {
      if (t.joinable()) t.join();
    }
  };

  // (results, in order) -> shards and tallies
  std::unique_ptr<core::GraspShardWriter> writer;
  nlohmann::json shards = nlohmann::json::array();
  const auto close_shard = [&] {
    if (!writer) return;
    writer->Close();
    shards.back()["samples"] = writer->num_samples();
    writer.reset();
  };
  Tally total;
  std::array<Tally, core::kNumGraspSampleKinds> kinds;
  std::array<long, 4> outcomes{};
  std::map<std::string, Tally> families;
  nlohmann::json per_object = nlohmann::json::array();
  long labels = 0, tabletop = 0, floating = 0, crop_points = 0, empty_crops = 0;
  double sample_s = 0.0, label_s = 0.0, render_s = 0.0;
  try {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      ObjectResult r;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return results[i].has_value() || failed.load(); });
        if (!results[i]) break;
        r = std::move(*results[i]);
        results[i].reset();
      }
      long positives = 0;
      for (const core::GraspSample& s : r.samples) {
        if (!writer || writer->num_samples() >= config.shard_size) {
          close_shard();
          char file[32];
          std::snprintf(file, sizeof(file), "shard_%04d.vgd", static_cast<int>(shards.size()));
          writer = std::make_unique<core::GraspShardWriter>(out_dir / file, config.crop.points_per_crop, names);
          shards.push_back({{"file", file}, {"samples", 0}});
        }
        writer->Add(s);
        positives += s.success ? 1 : 0;
      }
      const long n = static_cast<long>(r.samples.size());
      total.Add(n, positives);
      families[objects[i].family].Add(n, positives);
      for (int k = 0; k < core::kNumGraspSampleKinds; ++k) {
        kinds[static_cast<std::size_t>(k)].Add(r.kind_samples[static_cast<std::size_t>(k)],
                                               r.kind_positives[static_cast<std::size_t>(k)]);
      }
      for (std::size_t k = 0; k < outcomes.size(); ++k) outcomes[k] += r.outcomes[k];
      labels += r.labels;
      tabletop += r.tabletop_views;
      floating += r.floating_views;
      crop_points += r.crop_points;
      empty_crops += r.empty_crops;
      sample_s += r.sample_s;
      label_s += r.label_s;
      render_s += r.render_s;
      nlohmann::json o = Tally{n, positives}.Json();
      o["name"] = objects[i].model.name;
      o["family"] = objects[i].family;
      o["mass_kg"] = objects[i].model.mass_kg;
      o["antipodal_candidates"] = r.candidates;
      o["collision_screened_frames"] = r.screened_collisions;
      o["kinds"] = nlohmann::json::object();
      for (int k = 0; k < core::kNumGraspSampleKinds; ++k) {
        o["kinds"][std::string(core::to_string(static_cast<GraspSampleKind>(k)))] =
            Tally{r.kind_samples[static_cast<std::size_t>(k)], r.kind_positives[static_cast<std::size_t>(k)]}.Json();
      }
      o["outcomes"] = nlohmann::json::object();
      for (std::size_t k = 0; k < outcomes.size(); ++k) {
        o["outcomes"][std::string(twin::to_string(static_cast<twin::GraspOutcome>(k)))] = r.outcomes[k];
      }
      o["views"] = {{"tabletop", r.tabletop_views}, {"floating", r.floating_views}};
      o["seconds"] = {{"sample", r.sample_s}, {"label", r.label_s}, {"render", r.render_s}, {"total", r.total_s}};
      per_object.push_back(std::move(o));
      if (progress) {
        progress({static_cast<int>(i) + 1, static_cast<int>(objects.size()), objects[i].model.name, total.samples,
                  total.positives, SecondsSince(t_start)});
      }
    }
    close_shard();
  } catch (...) {
    failed = true;
    ready.notify_all();
    join();
    throw;
  }
  join();
  if (error) std::rethrow_exception(error);
  if (total.samples == 0) throw std::runtime_error("dataset: no samples were produced");

  // (tallies) -> summary.json
  const double wall_s = SecondsSince(t_start);
  nlohmann::json summary;
  summary["format"] = "VFASGDS1 shards (core/grasp_dataset.h)";
  summary["points_per_crop"] = config.crop.points_per_crop;
  summary["num_objects"] = objects.size();
  summary["totals"] = total.Json();
  summary["kinds"] = nlohmann::json::object();
  for (int k = 0; k < core::kNumGraspSampleKinds; ++k) {
    summary["kinds"][std::string(core::to_string(static_cast<GraspSampleKind>(k)))] = kinds[static_cast<std::size_t>(k)].Json();
  }
  summary["outcomes"] = nlohmann::json::object();
  for (std::size_t k = 0; k < outcomes.size(); ++k) {
    summary["outcomes"][std::string(twin::to_string(static_cast<twin::GraspOutcome>(k)))] = outcomes[k];
  }
  summary["families"] = nlohmann::json::object();
  for (const auto& [family, tally] : families) summary["families"][family] = tally.Json();
  summary["views"] = {{"tabletop", tabletop}, {"floating", floating}};
  summary["crops"] = {{"mean_points", static_cast<double>(crop_points) / static_cast<double>(total.samples)},
                      {"empty", empty_crops}};
  summary["augmentation"] = {
      {"point_noise_m", config.point_noise_m},
      {"note", "stored points already carry N(0, point_noise_m) per axis and the D405 depth model (noise, "
               "grazing-angle dropout); do not add the point noise again when training"}};
  summary["objects"] = std::move(per_object);
  summary["shards"] = std::move(shards);
  summary["config"] = ConfigJson(config);
  summary["timing"] = {{"wall_s", wall_s},
                       {"samples_per_s", static_cast<double>(total.samples) / wall_s},
                       {"jobs", config.jobs},
                       {"physics_labels", labels},
                       {"frames_rendered", tabletop + floating},
                       {"thread_seconds", {{"sample", sample_s}, {"label", label_s}, {"render", render_s}}}};
  const fs::path summary_path = out_dir / "summary.json";
  std::ofstream out(summary_path);
  out << summary.dump(2) << "\n";
  if (!out) throw std::runtime_error("dataset: cannot write '" + summary_path.string() + "'");
  return summary;
}

}  // namespace vfas::app
