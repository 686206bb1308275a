#pragma once

/// @file
/// The on-disk format of labelled grasp observations for training and evaluating the learned
/// evaluator (`vfas dataset` writes it, `vfas train` and `vfas eval-evaluator` read it).
///
/// A dataset is a folder of shards `shard_NNNN.vgd` plus a human-readable `summary.json`
/// written by the generator. A shard is little-endian binary:
///
/// | field | type | |
/// |---|---|---|
/// | magic | 8 bytes | "VFASGDS1" |
/// | points_per_crop | u32 | the crop size the samples were cut for (FACTS.md §1: 1000) |
/// | num_objects | u32 | |
/// | object names | num_objects × (u16 length, bytes) | UTF-8 |
/// | samples | num_samples × record | |
/// | num_samples | u32 | |
/// | checksum | u64 | FNV-1a of every byte before it |
///
/// A sample record: object index (u32, into the shard's names), label (u8: 1 success, 0
/// failure), kind (u8, GraspSampleKind), num_closing_points (u16), the grasp pose in the
/// object frame (7 × f32: x y z in m, then the unit quaternion x y z w), num_points (u16,
/// ≤ points_per_crop), then num_points × 3 × i16: the crop's points in the grasp frame
/// (core/grasp_types.h) in units of kGraspDatasetPointScaleM (10 µm; crops span ±0.1 m).
/// Padding rows are not stored. Readers validate every field and the checksum.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

namespace vfas::core {

/// Point quantum of the shard format, m.
inline constexpr double kGraspDatasetPointScaleM = 1e-5;

/// How a sample's grasp was made.
enum class GraspSampleKind : std::uint8_t {
  kAntipodal = 0,       ///< antipodal sample on the object's surface
  kOffsetApproach = 1,  ///< hard negative: a candidate moved along its approach axis z
  kOffsetLateral = 2,   ///< hard negative: a candidate moved in x or y
  kOffsetRotation = 3,  ///< hard negative: a candidate rotated
};
inline constexpr int kNumGraspSampleKinds = 4;

/// "antipodal", "offset_approach", "offset_lateral", "offset_rotation".
std::string_view to_string(GraspSampleKind kind);

/// One labelled observation: the crop the evaluator sees at a grasp, and whether physics said
/// the grasp holds.
struct GraspSample {
  int object_index = 0;   ///< into the shard's object names
  bool success = false;   ///< the physics label
  GraspSampleKind kind = GraspSampleKind::kAntipodal;
  int num_closing_points = 0;  ///< crop points inside the closing region
  Eigen::Isometry3d T_object_grasp = Eigen::Isometry3d::Identity();  ///< grasp in the object frame
  /// The crop's real (non-padding) points in the grasp frame, x y z triples, m; at most
  /// points_per_crop of them.
  std::vector<float> points_grasp;
};

/// Writes one shard. Samples stream to disk as they are added; Close() writes the checksum.
/// Errors are std::runtime_error naming the file.
class GraspShardWriter final {
 public:
  /// Creates (truncates) `path`. Throws std::invalid_argument for points_per_crop outside
  /// [1, 65535], an empty or duplicate object name, or a name longer than 65535 bytes.
  GraspShardWriter(const std::filesystem::path& path, int points_per_crop,
                   std::vector<std::string> object_names);
  ~GraspShardWriter();  ///< closes if still open (errors then go to stderr; call Close() to get them)
  GraspShardWriter(const GraspShardWriter&) = delete;
  GraspShardWriter& operator=(const GraspShardWriter&) = delete;

  /// Appends one sample. Throws std::invalid_argument (naming the field) for an object index
  /// out of range, more points than points_per_crop, a point outside the representable
  /// ±0.327 m, or a non-finite value.
  void Add(const GraspSample& sample);
  /// Finishes the file (sample count, checksum). Idempotent.
  void Close();
  int num_samples() const { return num_samples_; }

 private:
  void Write(const void* data, std::size_t size);

  std::filesystem::path path_;
  std::ofstream out_;
  int points_per_crop_;
  int num_objects_;
  int num_samples_ = 0;
  std::uint64_t checksum_;
  bool closed_ = false;
  std::vector<char> record_;
};

/// Samples in training layout: crops padded to points_per_crop and stored contiguously, so
/// a batch can be handed to a tensor without copying each sample.
struct GraspDataset {
  int points_per_crop = 0;
  std::vector<std::string> object_names;  ///< index = object id
  std::vector<int> object_index;          ///< per sample
  std::vector<std::uint8_t> label;        ///< per sample, 1 success
  std::vector<GraspSampleKind> kind;      ///< per sample
  std::vector<int> num_points;            ///< per sample: real points; the rest are zero
  std::vector<int> num_closing_points;    ///< per sample
  std::vector<float> points_grasp;        ///< [size() × points_per_crop × 3], m
  std::vector<float> pose_object_grasp;   ///< [size() × 7]: x y z qx qy qz qw

  int size() const { return static_cast<int>(label.size()); }
  std::span<const float> crop(int i) const {
    return {points_grasp.data() + static_cast<std::size_t>(i) * points_per_crop * 3,
            static_cast<std::size_t>(points_per_crop) * 3};
  }
  /// The samples whose indices are listed, in that order (object names are kept whole).
  GraspDataset Subset(std::span<const int> indices) const;
};

/// Reads one shard and appends its samples to `dataset` (object names are merged by name;
/// the first shard sets points_per_crop). Throws std::runtime_error naming the file and the
/// problem: missing, bad magic, truncated, a field out of range, a checksum mismatch, or a
/// points_per_crop different from the dataset's.
void AppendGraspShard(const std::filesystem::path& path, GraspDataset* dataset);

/// Every `shard_*.vgd` in `dir`, in name order. Throws std::runtime_error when the folder is
/// missing or holds no shard, or as AppendGraspShard.
GraspDataset LoadGraspDataset(const std::filesystem::path& dir);

}  // namespace vfas::core
