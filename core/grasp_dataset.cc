#include "core/grasp_dataset.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <stdexcept>

#include <iostream>

namespace vfas::core {
namespace {

constexpr char kMagic[8] = {'V', 'F', 'A', 'S', 'G', 'D', 'S', '1'};
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

std::uint64_t Fnv1a(std::uint64_t hash, const void* data, std::size_t size) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * kFnvPrime;
  return hash;
}

template <typename T>
void Put(std::vector<char>* buffer, T value) {
  const std::size_t at = buffer->size();
  buffer->resize(at + sizeof(T));
  std::memcpy(buffer->data() + at, &value, sizeof(T));
}

// Reads a whole shard into memory and walks it with bounds checks.
class ShardReader {
 public:
  explicit ShardReader(const std::filesystem::path& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::runtime_error(path.string() + ": cannot open grasp shard");
    bytes_.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (bytes_.size() < sizeof(kMagic) + 8 || std::memcmp(bytes_.data(), kMagic, sizeof(kMagic)) != 0) {
      Fail("not a grasp shard (bad magic)");
    }
    std::uint64_t stored = 0;
    std::memcpy(&stored, bytes_.data() + bytes_.size() - 8, 8);
    if (Fnv1a(kFnvOffset, bytes_.data(), bytes_.size() - 8) != stored) {
      Fail("checksum mismatch (the file is corrupt or truncated)");
    }
    if (bytes_.size() < sizeof(kMagic) + 12) Fail("truncated");
    end_ = bytes_.size() - 12;  // before the trailer: num_samples u32, checksum u64
    std::memcpy(&num_samples_, bytes_.data() + end_, 4);
    pos_ = sizeof(kMagic);
  }

  template <typename T>
  T Get(const char* what) {
    if (pos_ + sizeof(T) > end_) Fail(std::string("truncated while reading ") + what);
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string GetString(std::size_t size, const char* what) {
    if (pos_ + size > end_) Fail(std::string("truncated while reading ") + what);
    std::string s(bytes_.data() + pos_, size);
    pos_ += size;
    return s;
  }
  bool at_end() const { return pos_ == end_; }
  std::uint32_t num_samples() const { return num_samples_; }
  [[noreturn]] void Fail(const std::string& problem) const {
    throw std::runtime_error(path_.string() + ": " + problem);
  }

 private:
  std::filesystem::path path_;
  std::vector<char> bytes_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  std::uint32_t num_samples_ = 0;
};

}  // namespace

std::string_view to_string(GraspSampleKind kind) {
  switch (kind) {
    case GraspSampleKind::kAntipodal: return "antipodal";
    case GraspSampleKind::kOffsetApproach: return "offset_approach";
    case GraspSampleKind::kOffsetLateral: return "offset_lateral";
    case GraspSampleKind::kOffsetRotation: return "offset_rotation";
  }
  return "unknown";
}

GraspShardWriter::GraspShardWriter(const std::filesystem::path& path, int points_per_crop,
                                   std::vector<std::string> object_names)
    : path_(path), points_per_crop_(points_per_crop), num_objects_(static_cast<int>(object_names.size())),
      checksum_(kFnvOffset) {
  if (points_per_crop < 1 || points_per_crop > 65535) {
    throw std::invalid_argument("GraspShardWriter: points_per_crop = " + std::to_string(points_per_crop) +
                                " is outside [1, 65535]");
  }
  std::vector<std::string> sorted = object_names;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    if (sorted[i].empty() || sorted[i].size() > 65535) {
      throw std::invalid_argument("GraspShardWriter: object name '" + sorted[i] + "' is empty or too long");
    }
    if (i > 0 && sorted[i] == sorted[i - 1]) {
      throw std::invalid_argument("GraspShardWriter: object name '" + sorted[i] + "' appears twice");
    }
  }
  out_.open(path, std::ios::binary | std::ios::trunc);
  if (!out_) throw std::runtime_error(path.string() + ": cannot create grasp shard");
  Write(kMagic, sizeof(kMagic));
  const auto ppc = static_cast<std::uint32_t>(points_per_crop);
  Write(&ppc, 4);
  const auto num_objects = static_cast<std::uint32_t>(object_names.size());
  Write(&num_objects, 4);
  for (const std::string& name : object_names) {
    const auto size = static_cast<std::uint16_t>(name.size());
    Write(&size, 2);
    Write(name.data(), name.size());
  }
}

GraspShardWriter::~GraspShardWriter() {
  try {
    Close();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
  }
}

void GraspShardWriter::Write(const void* data, std::size_t size) {
  out_.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
  checksum_ = Fnv1a(checksum_, data, size);
}

void GraspShardWriter::Add(const GraspSample& sample) {
  if (closed_) throw std::logic_error(path_.string() + ": Add() after Close()");
  auto fail = [&](const std::string& problem) {
    throw std::invalid_argument(path_.string() + ": sample " + std::to_string(num_samples_) + ": " + problem);
  };
  if (sample.object_index < 0 || sample.object_index >= num_objects_) {
    fail("object_index " + std::to_string(sample.object_index) + " is outside [0, " + std::to_string(num_objects_) + ")");
  }
  if (sample.points_grasp.size() % 3 != 0) fail("points_grasp size is not a multiple of 3");
  const auto num_points = static_cast<int>(sample.points_grasp.size() / 3);
  if (num_points > points_per_crop_) {
    fail(std::to_string(num_points) + " points exceed points_per_crop " + std::to_string(points_per_crop_));
  }
  if (sample.num_closing_points < 0 || sample.num_closing_points > num_points) {
    fail("num_closing_points " + std::to_string(sample.num_closing_points) + " is outside [0, num points]");
  }
  const Eigen::Vector3d p = sample.T_object_grasp.translation();
  const Eigen::Quaterniond q(sample.T_object_grasp.rotation());
  if (!p.allFinite() || !q.coeffs().allFinite()) fail("T_object_grasp is not finite");

  record_.clear();
  Put<std::uint32_t>(&record_, static_cast<std::uint32_t>(sample.object_index));
  Put<std::uint8_t>(&record_, sample.success ? 1 : 0);
  Put<std::uint8_t>(&record_, static_cast<std::uint8_t>(sample.kind));
  Put<std::uint16_t>(&record_, static_cast<std::uint16_t>(sample.num_closing_points));
  for (int i = 0; i < 3; ++i) Put<float>(&record_, static_cast<float>(p[i]));
  for (int i = 0; i < 4; ++i) Put<float>(&record_, static_cast<float>(q.coeffs()[i]));  // x y z w
  Put<std::uint16_t>(&record_, static_cast<std::uint16_t>(num_points));
  constexpr double kMax = std::numeric_limits<std::int16_t>::max() * kGraspDatasetPointScaleM;
  for (float v : sample.points_grasp) {
    if (!std::isfinite(v) || std::abs(v) > kMax) fail("point coordinate " + std::to_string(v) + " is not finite or beyond ±0.327 m");
    Put<std::int16_t>(&record_, static_cast<std::int16_t>(std::lround(v / kGraspDatasetPointScaleM)));
  }
  Write(record_.data(), record_.size());
  if (!out_) throw std::runtime_error(path_.string() + ": write failed");
  ++num_samples_;
}

void GraspShardWriter::Close() {
  if (closed_) return;
  closed_ = true;
  const auto count = static_cast<std::uint32_t>(num_samples_);
  Write(&count, 4);
  const std::uint64_t checksum = checksum_;
  out_.write(reinterpret_cast<const char*>(&checksum), 8);
  out_.close();
  if (!out_) throw std::runtime_error(path_.string() + ": write failed");
}
GraspDataset GraspDataset::Subset(std::span<const int> indices) const {
  GraspDataset out;
  out.points_per_crop = points_per_crop;
  out.object_names = object_names;
  const std::size_t crop_floats = static_cast<std::size_t>(points_per_crop) * 3;
  out.points_grasp.resize(indices.size() * crop_floats);
  out.pose_object_grasp.resize(indices.size() * 7);
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int i = indices[k];
    if (i < 0 || i >= size()) throw std::out_of_range("GraspDataset::Subset: index " + std::to_string(i) + " out of range");
    out.object_index.push_back(object_index[i]);
    out.label.push_back(label[i]);
    out.kind.push_back(kind[i]);
    out.num_points.push_back(num_points[i]);
    out.num_closing_points.push_back(num_closing_points[i]);
    std::copy_n(points_grasp.begin() + static_cast<std::ptrdiff_t>(i * crop_floats), crop_floats,
                out.points_grasp.begin() + static_cast<std::ptrdiff_t>(k * crop_floats));
    std::copy_n(pose_object_grasp.begin() + static_cast<std::ptrdiff_t>(i) * 7, 7,
                out.pose_object_grasp.begin() + static_cast<std::ptrdiff_t>(k) * 7);
  }
  return out;
}

void AppendGraspShard(const std::filesystem::path& path, GraspDataset* dataset) {
  ShardReader reader(path);
  const auto ppc = static_cast<int>(reader.Get<std::uint32_t>("points_per_crop"));
  if (ppc < 1 || ppc > 65535) reader.Fail("points_per_crop " + std::to_string(ppc) + " is outside [1, 65535]");
  if (dataset->points_per_crop == 0) dataset->points_per_crop = ppc;
  if (ppc != dataset->points_per_crop) {
    reader.Fail("points_per_crop " + std::to_string(ppc) + " differs from the dataset's " +
                std::to_string(dataset->points_per_crop));
  }
  const auto num_objects = reader.Get<std::uint32_t>("num_objects");
  std::vector<int> global_index(num_objects);
  for (std::uint32_t o = 0; o < num_objects; ++o) {
    const auto size = reader.Get<std::uint16_t>("object name length");
    const std::string name = reader.GetString(size, "object name");
    auto it = std::find(dataset->object_names.begin(), dataset->object_names.end(), name);
    if (it == dataset->object_names.end()) {
      dataset->object_names.push_back(name);
      it = dataset->object_names.end() - 1;
    }
    global_index[o] = static_cast<int>(it - dataset->object_names.begin());
  }
  const std::uint32_t num_samples = reader.num_samples();
  if (num_samples > (1u << 24)) reader.Fail("num_samples " + std::to_string(num_samples) + " is implausible");
  const std::size_t crop_floats = static_cast<std::size_t>(ppc) * 3;
  const std::size_t first = dataset->label.size();
  dataset->points_grasp.resize((first + num_samples) * crop_floats, 0.0f);
  dataset->pose_object_grasp.reserve((first + num_samples) * 7);
  for (std::uint32_t s = 0; s < num_samples; ++s) {
    const auto object = reader.Get<std::uint32_t>("object index");
    if (object >= num_objects) reader.Fail("sample " + std::to_string(s) + ": object index " + std::to_string(object) + " out of range");
    const auto label = reader.Get<std::uint8_t>("label");
    if (label > 1) reader.Fail("sample " + std::to_string(s) + ": label " + std::to_string(label) + " is not 0 or 1");
    const auto kind = reader.Get<std::uint8_t>("kind");
    if (kind >= kNumGraspSampleKinds) reader.Fail("sample " + std::to_string(s) + ": unknown kind " + std::to_string(kind));
    const auto closing = reader.Get<std::uint16_t>("num_closing_points");
    for (int i = 0; i < 7; ++i) dataset->pose_object_grasp.push_back(reader.Get<float>("pose"));
    const auto count = reader.Get<std::uint16_t>("num_points");
    if (count > ppc || closing > count) reader.Fail("sample " + std::to_string(s) + ": point counts out of range");
    float* dst = dataset->points_grasp.data() + (first + s) * crop_floats;
    for (int i = 0; i < 3 * count; ++i) {
      dst[i] = static_cast<float>(reader.Get<std::int16_t>("points") * kGraspDatasetPointScaleM);
    }
    dataset->object_index.push_back(global_index[object]);
    dataset->label.push_back(label);
    dataset->kind.push_back(static_cast<GraspSampleKind>(kind));
    dataset->num_points.push_back(count);
    dataset->num_closing_points.push_back(closing);
  }
  if (!reader.at_end()) reader.Fail("trailing bytes after the last sample");
}

GraspDataset LoadGraspDataset(const std::filesystem::path& dir) {
  if (!std::filesystem::is_directory(dir)) throw std::runtime_error(dir.string() + ": no such dataset folder");
  std::vector<std::filesystem::path> shards;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.starts_with("shard_") && name.ends_with(".vgd")) shards.push_back(entry.path());
  }
  if (shards.empty()) throw std::runtime_error(dir.string() + ": no shard_*.vgd files");
  std::sort(shards.begin(), shards.end());
  GraspDataset dataset;
  for (const auto& shard : shards) AppendGraspShard(shard, &dataset);
  return dataset;
}

}  // namespace vfas::core
