#pragma once

/// @file
/// `vfas dataset`: labelled grasp observations for the learned evaluator, made in the twin with
/// the physics and the camera model the system runs with. Written in the shard format of
/// core/grasp_dataset.h (read back by LoadGraspDataset) plus a summary.json.
///
/// Per object (the 8 catalogue objects and/or procedural ones, twin/procedural_objects.h), in
/// one thread, from a generator seeded by (seed, object index):
///
///   (object)         -> antipodal candidates (twin/antipodal_sampler.h), each contact pair
///                       tried in up to frames_per_contact_pair approach frames until the open
///                       hand is clear of the object (twin/grasp_labeler.h HandCollisionChecker);
///                       the frames turned down are kept aside as collision candidates
///   (candidates)     -> physics labels (GraspLabeler: close, shake, still held?)
///   (positives)      -> hard negatives, labelled by physics too: the grasp moved along its
///                       approach axis z (backed off, or pushed in, by offset_approach_*), in x
///                       or y (offset_lateral_*), or turned about a random axis through the TCP
///                       (offset_rotation_*), offsets_per_positive of them, kinds in turn. They
///                       are hard negatives by construction; physics may still find one holds,
///                       and then it is stored as a positive of its kind (the label is the
///                       physics', which replaces the release's "unlike any positive" check)
///   (collisions)     -> collision_negatives_per_candidate × candidates of the frames turned
///                       down, drawn at random, stored as negatives of kind antipodal: the
///                       evaluator must score a grasp the hand cannot reach low
///   (each candidate with its offsets, each collision negative)
///                    -> one wrist-camera frame: the open hand backed off along the candidate's
///                       −z by a standoff in [standoff_min_m, standoff_max_m] (where the tracker
///                       sees objects), jittered by view_jitter_m / view_jitter_rad, on either of
///                       the grasp's two symmetric hand orientations (the camera sits on one side
///                       of the hand); the object on a table (tabletop_fraction of the views whose
///                       hand stays above the table) or floating (handover-like). Rendered by
///                       the twin's SimWristCamera (same renderer, D405 depth model: noise,
///                       range, grazing-angle dropout p = 0.7 beyond 80°); the hand's own finger
///                       tips are in view as on the robot
///   (frame, grasps)  -> back-projection and crops exactly as the tracker (core
///                       BackProjectInBounds at max_depth_samples, GraspCropper with `crop`),
///                       then the paper's training noise: N(0, point_noise_m) per axis on every
///                       stored point (so a trainer must not add it again)
///
/// Samples are written in object order, shard_size per shard (shard_0000.vgd, ...), every shard
/// carrying the full object name list; same configuration → byte-identical shards for any
/// `jobs`. summary.json: counts per kind, per outcome, per object and per family, positive
/// ratios, the configuration, timings.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/grasp_crop.h"
#include "twin/antipodal_sampler.h"
#include "twin/grasp_labeler.h"
#include "twin/object_model.h"
#include "twin/twin_config.h"

namespace vfas::app {

/// Which objects a dataset covers.
enum class DatasetObjectSet {
  kCatalogue,   ///< the first min(num_objects, 8) catalogue objects (sorted by name)
  kProcedural,  ///< num_objects procedural objects (MakeProceduralSeriesObject 0, 1, ...)
  kAll,         ///< the catalogue first, then procedural objects up to num_objects in all
};

/// Parses "catalogue", "procedural" or "all"; throws std::invalid_argument naming the value.
DatasetObjectSet ParseDatasetObjectSet(std::string_view name);
std::string_view to_string(DatasetObjectSet set);

/// Everything `vfas dataset` can be told. Defaults: the dataset of issue #8 (48 objects,
/// about 30 k samples).
struct GraspDatasetConfig {
  DatasetObjectSet objects = DatasetObjectSet::kAll;
  int num_objects = 48;
  std::uint64_t seed = 1;          ///< every random choice derives from it
  int jobs = 1;                    ///< worker threads (objects are spread over them)
  int shard_size = 4096;           ///< samples per shard file

  int grasps_per_object = 150;     ///< collision-free antipodal candidates labelled per object
  int offsets_per_positive = 3;    ///< hard negatives per positive candidate
  double collision_negatives_per_candidate = 0.8;  ///< see the file comment
  double offset_approach_min_m = 0.02;  ///< |z offset|, m
  double offset_approach_max_m = 0.04;
  double offset_lateral_min_m = 0.02;   ///< |x or y offset|, m
  double offset_lateral_max_m = 0.04;
  double offset_rotation_min_rad = 0.05;  ///< rotation angle, rad
  double offset_rotation_max_rad = 0.10;

  /// Share of views drawn with the object standing on a table; a view whose hand would be in
  /// the table (grasps from below or low at the side) floats instead, so fewer views end up on
  /// the table (about 40 % with 0.7).
  double tabletop_fraction = 0.7;
  double standoff_min_m = 0.10;    ///< TCP behind the grasp along −z when rendering, m
  double standoff_max_m = 0.35;
  double view_jitter_m = 0.02;     ///< viewing TCP moved by up to this in x and y, m
  double view_jitter_rad = 0.17;   ///< ... and turned by up to this about a random axis, rad
  double point_noise_m = 0.002;    ///< N(0, this) per axis on stored points (FACTS.md §1), m

  twin::AntipodalSamplerConfig sampler;
  twin::GraspLabelerConfig labeler;
  core::GraspCropConfig crop;      ///< defaults: FACTS.md §1, as the tracker
  int max_depth_samples = 20000;   ///< as VfasTrackerConfig::max_depth_samples
  twin::WristCameraConfig camera;  ///< the twin's D405 model
  twin::RenderConfig render;

  /// Throws std::invalid_argument naming the offending field and value.
  void Validate() const;
};

/// One dataset object and the family it belongs to ("catalogue", or a procedural kind).
struct DatasetObject {
  twin::ObjectModel model;
  std::string family;
};

/// The objects `config` covers, in dataset order. Throws as GraspDatasetConfig::Validate.
std::vector<DatasetObject> DatasetObjects(const GraspDatasetConfig& config);

/// Reported after each object is written.
struct DatasetProgress {
  int objects_done = 0;
  int objects_total = 0;
  std::string last_object;
  long samples = 0;
  long positives = 0;
  double elapsed_s = 0.0;
};

/// Builds the dataset into `out_dir` (created if missing). Refuses (std::invalid_argument) a
/// folder that already holds shards or a summary.json unless `overwrite`, which deletes them
/// first. Returns the summary also written to out_dir/summary.json. Throws
/// std::invalid_argument for a bad configuration, std::runtime_error for I/O or rendering
/// failures (naming the file or the object).
nlohmann::json BuildGraspDataset(const GraspDatasetConfig& config, const std::filesystem::path& out_dir,
                                 bool overwrite = false,
                                 const std::function<void(const DatasetProgress&)>& progress = {});

}  // namespace vfas::app
