#include "core/grasp_crop.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vfas::core {
namespace {

void Require(bool ok, const char* type, const std::string& field, double value,
             const std::string& rule) {
  if (ok) return;
  std::ostringstream s;
  s << type << ": " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(s.str());
}

/// An axis-aligned box [lo, hi] to sample the surface of.
struct SurfaceBox {
  Eigen::Vector3d lo;
  Eigen::Vector3d hi;
};

/// One rectangular face: corner + u · edge_u + v · edge_v, u, v in [0, 1].
struct Face {
  Eigen::Vector3d corner;
  Eigen::Vector3d edge_u;
  Eigen::Vector3d edge_v;
  double area() const { return edge_u.cross(edge_v).norm(); }
};

void AppendFaces(const SurfaceBox& box, std::vector<Face>* faces) {
  const Eigen::Vector3d d = box.hi - box.lo;
  const Eigen::Vector3d ex(d.x(), 0, 0), ey(0, d.y(), 0), ez(0, 0, d.z());
  faces->push_back({box.lo, ey, ez});                    // x = lo
  faces->push_back({box.lo + ex, ey, ez});               // x = hi
  faces->push_back({box.lo, ex, ez});                    // y = lo
  faces->push_back({box.lo + ey, ex, ez});               // y = hi
  faces->push_back({box.lo, ex, ey});                    // z = lo
  faces->push_back({box.lo + ez, ex, ey});               // z = hi
}

// Farthest-point sampling keeps kLeafSlots slots per k-d tree leaf (padded when it holds fewer
// points), so that a leaf is one fixed-size, vectorised update.
constexpr int kLeafSlots = 32;

/// Reorders order[begin, end) into k-d tree leaves of at most kLeafSlots points (median splits
/// along the longest axis of each range) and appends each leaf as its [begin, end).
void SplitIntoLeaves(const float* x, const float* y, const float* z, int begin, int end,
                     std::vector<int>* order, std::vector<std::pair<int, int>>* leaves) {
  if (end - begin <= kLeafSlots) {
    leaves->emplace_back(begin, end);
    return;
  }
  Eigen::AlignedBox3f box;
  for (int k = begin; k < end; ++k) {
    const int i = (*order)[k];
    box.extend(Eigen::Vector3f(x[i], y[i], z[i]));
  }
  int axis = 0;
  box.sizes().maxCoeff(&axis);
  const float* c = axis == 0 ? x : (axis == 1 ? y : z);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(order->begin() + begin, order->begin() + mid, order->begin() + end,
                   [c](int l, int r) { return c[l] < c[r] || (c[l] == c[r] && l < r); });
  SplitIntoLeaves(x, y, z, begin, mid, order, leaves);
  SplitIntoLeaves(x, y, z, mid, end, order, leaves);
}

/// For the kLeafSlots slots from `s`: min_d2 = min(min_d2, |p - q|^2); returns the largest
/// min_d2 and stores the first slot holding it in *arg. (Eigen's packet math keeps this
/// vectorised at any optimisation level.)
float UpdateLeaf(const float* x, const float* y, const float* z, float* min_d2, int s,
                 const Eigen::Vector3f& q, int* arg) {
  using Leaf = Eigen::Array<float, kLeafSlots, 1>;
  Eigen::Map<Leaf> m(min_d2 + s);
  m = m.min((Eigen::Map<const Leaf>(x + s) - q.x()).square() +
            (Eigen::Map<const Leaf>(y + s) - q.y()).square() +
            (Eigen::Map<const Leaf>(z + s) - q.z()).square());
  const float best = m.maxCoeff();
  for (int l = 0; l < kLeafSlots; ++l) {
    if (m[l] == best) {
      *arg = s + l;
      break;
    }
  }
  return best;
}

/// Squared distance from `q` to each of `n` boxes given as structure of arrays.
void BoxDistances(const float* lo_x, const float* lo_y, const float* lo_z, const float* hi_x,
                  const float* hi_y, const float* hi_z, int n, const Eigen::Vector3f& q,
                  float* out) {
  using Map = Eigen::Map<const Eigen::ArrayXf>;
  // lo <= hi, so at most one of lo - q and q - hi is positive: their positive parts add up
  // to the distance outside the box along that axis
  const auto axis = [n](const float* lo, const float* hi, float c) {
    return ((Map(lo, n) - c).max(0.f) + (c - Map(hi, n)).max(0.f)).square();
  };
  Eigen::Map<Eigen::ArrayXf>(out, n) =
      axis(lo_x, hi_x, q.x()) + axis(lo_y, hi_y, q.y()) + axis(lo_z, hi_z, q.z());
}

/// The grasp-frame map p_grasp = A p_base + b of one candidate, in float.
struct GraspFromBase {
  std::array<float, 9> a;  // row-major R^T
  std::array<float, 3> b;  // -R^T t
};

GraspFromBase MakeGraspFromBase(const Eigen::Isometry3d& T_base_grasp) {
  const Eigen::Matrix3d Rt = T_base_grasp.linear().transpose();
  const Eigen::Vector3d b = -Rt * T_base_grasp.translation();
  GraspFromBase g;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) g.a[3 * r + c] = static_cast<float>(Rt(r, c));
    g.b[r] = static_cast<float>(b(r));
  }
  return g;
}

}  // namespace

void PandaHandGeometry::Validate() const {
  constexpr const char* kType = "PandaHandGeometry";
  const auto positive = [&](double v, const char* name) {
    Require(std::isfinite(v) && v > 0.0, kType, name, v, "finite and > 0");
  };
  Require(std::isfinite(opening_half_width_m) && opening_half_width_m >= 0.0, kType,
          "opening_half_width_m", opening_half_width_m, "finite and >= 0");
  positive(finger_half_width_x_m, "finger_half_width_x_m");
  positive(finger_thickness_m, "finger_thickness_m");
  positive(palm_half_x_m, "palm_half_x_m");
  positive(palm_half_y_m, "palm_half_y_m");
  Require(std::isfinite(finger_z_min_m) && std::isfinite(finger_z_max_m) &&
              finger_z_max_m > finger_z_min_m,
          kType, "finger_z_max_m", finger_z_max_m, "finite and > finger_z_min_m");
  Require(std::isfinite(palm_z_min_m) && std::isfinite(palm_z_max_m) &&
              palm_z_max_m > palm_z_min_m,
          kType, "palm_z_max_m", palm_z_max_m, "finite and > palm_z_min_m");
}

double HandCollisionDepth(const PandaHandGeometry& hand, double x, double y, double z) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double a = hand.opening_half_width_m, t = hand.finger_thickness_m;
  const double w = hand.finger_half_width_x_m, z_tip = hand.finger_z_max_m;
  double depth = 0.0;
  if (z <= z_tip && ax <= w && ay >= a && ay <= a + t) {
    depth = std::min({w - ax, ay - a, a + t - ay, z_tip - z});
  }
  if (z <= hand.palm_z_max_m && ax <= hand.palm_half_x_m && ay <= hand.palm_half_y_m) {
    depth = std::max(depth, std::min({hand.palm_half_x_m - ax, hand.palm_half_y_m - ay,
                                      hand.palm_z_max_m - z}));
  }
  return depth;
}

std::vector<float> PandaGripperSurfacePoints(int count, const PandaHandGeometry& hand) {
  if (count < 0) {
    throw std::invalid_argument("PandaGripperSurfacePoints: count must be >= 0, got " +
                                std::to_string(count));
  }
  hand.Validate();
  const double a = hand.opening_half_width_m, t = hand.finger_thickness_m;
  const double fx = hand.finger_half_width_x_m;
  const std::array<SurfaceBox, 3> boxes = {{
      {{-fx, a, hand.finger_z_min_m}, {fx, a + t, hand.finger_z_max_m}},     // left finger
      {{-fx, -a - t, hand.finger_z_min_m}, {fx, -a, hand.finger_z_max_m}},   // right finger
      {{-hand.palm_half_x_m, -hand.palm_half_y_m, hand.palm_z_min_m},
       {hand.palm_half_x_m, hand.palm_half_y_m, hand.palm_z_max_m}},         // palm block
  }};
  std::vector<Face> faces;
  for (const SurfaceBox& box : boxes) AppendFaces(box, &faces);

  // points per face in proportion to area, by largest remainder (ties: lower face index)
  double total_area = 0.0;
  for (const Face& f : faces) total_area += f.area();
  std::vector<int> per_face(faces.size());
  std::vector<std::pair<double, int>> remainders;
  int assigned = 0;
  for (std::size_t i = 0; i < faces.size(); ++i) {
    const double quota = count * faces[i].area() / total_area;
    per_face[i] = static_cast<int>(std::floor(quota));
    assigned += per_face[i];
    remainders.emplace_back(quota - per_face[i], static_cast<int>(i));
  }
  std::stable_sort(remainders.begin(), remainders.end(),
                   [](const auto& l, const auto& r) { return l.first > r.first; });
  for (int k = 0; assigned < count; ++k, ++assigned) ++per_face[remainders[k].second];

  // R2 low-discrepancy sequence on each face (Roberts 2018: the plastic number's powers)
  constexpr double kPlastic = 1.32471795724474602596;
  constexpr double kA1 = 1.0 / kPlastic, kA2 = 1.0 / (kPlastic * kPlastic);
  std::vector<float> points;
  points.reserve(static_cast<std::size_t>(count) * 3);
  for (std::size_t i = 0; i < faces.size(); ++i) {
    for (int k = 0; k < per_face[i]; ++k) {
      const double u = std::fmod(0.5 + kA1 * (k + 1), 1.0);
      const double v = std::fmod(0.5 + kA2 * (k + 1), 1.0);
      const Eigen::Vector3d p = faces[i].corner + u * faces[i].edge_u + v * faces[i].edge_v;
      points.push_back(static_cast<float>(p.x()));
      points.push_back(static_cast<float>(p.y()));
      points.push_back(static_cast<float>(p.z()));
    }
  }
  return points;
}

void GraspCropConfig::Validate() const {
  constexpr const char* kType = "GraspCropConfig";
  const auto positive = [&](double v, const char* name) {
    Require(std::isfinite(v) && v > 0.0, kType, name, v, "finite and > 0");
  };
  positive(box_half_x_m, "box_half_x_m");
  positive(box_half_y_m, "box_half_y_m");
  Require(std::isfinite(box_z_min_m) && std::isfinite(box_z_max_m) && box_z_max_m > box_z_min_m,
          kType, "box_z_max_m", box_z_max_m, "finite and > box_z_min_m");
  positive(closing_half_x_m, "closing_half_x_m");
  positive(closing_half_y_m, "closing_half_y_m");
  Require(std::isfinite(closing_z_min_m) && std::isfinite(closing_z_max_m) &&
              closing_z_max_m > closing_z_min_m,
          kType, "closing_z_max_m", closing_z_max_m, "finite and > closing_z_min_m");
  Require(points_per_crop >= 1, kType, "points_per_crop", points_per_crop, ">= 1");
  Require(max_union_points >= points_per_crop, kType, "max_union_points", max_union_points,
          ">= points_per_crop");
}

void CropBatch::Resize(int crops, int points) {
  if (crops < 0 || points < 0) {
    std::ostringstream s;
    s << "CropBatch::Resize: sizes must be >= 0, got " << crops << " crops x " << points
      << " points";
    throw std::invalid_argument(s.str());
  }
  num_crops = crops;
  points_per_crop = points;
  points_grasp.resize(static_cast<std::size_t>(crops) * points * 3);
  num_points.resize(static_cast<std::size_t>(crops));
  num_closing_points.resize(static_cast<std::size_t>(crops));
}

Eigen::AlignedBox3d CropBoxesBounds(const GraspCropConfig& config,
                                    std::span<const Eigen::Isometry3d> T_base_candidates) {
  if (T_base_candidates.empty()) {
    throw std::invalid_argument("CropBoxesBounds: no candidates");
  }
  const Eigen::Vector3d lo(-config.box_half_x_m, -config.box_half_y_m, config.box_z_min_m);
  const Eigen::Vector3d hi(config.box_half_x_m, config.box_half_y_m, config.box_z_max_m);
  const Eigen::Vector3d center = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Isometry3d& T : T_base_candidates) {
    // a rotated box's extent along each base axis is |R| · half
    const Eigen::Vector3d c = T * center;
    const Eigen::Vector3d e = T.linear().cwiseAbs() * half;
    bounds.extend(c - e);
    bounds.extend(c + e);
  }
  return bounds;
}

GraspCropper::GraspCropper(const GraspCropConfig& config) : config_(config) {
  config_.Validate();
}

CropStats GraspCropper::Crop(std::span<const Eigen::Vector3f> p_base_scene,
                             std::span<const Eigen::Isometry3d> T_base_candidates,
                             CropBatch* out) {
  if (out == nullptr) throw std::invalid_argument("GraspCropper::Crop: out is null");
  if (T_base_candidates.empty()) throw std::invalid_argument("GraspCropper::Crop: no candidates");
  words_ = (static_cast<int>(T_base_candidates.size()) + 63) / 64;
  CropStats stats;
  // (scene) -> pre-filtered points -> membership bits -> union of the boxes -> picks -> crops
  stats.num_prefiltered = PreFilter(p_base_scene, CropBoxesBounds(config_, T_base_candidates));
  MarkMembership(T_base_candidates);
  stats.num_union = CollectUnion();
  stats.num_used = num_used_;
  const int remaining = PickSmallCrops(static_cast<int>(T_base_candidates.size()));
  if (remaining > 0) {
    PickFarthestPoints(T_base_candidates[0].translation().cast<float>(),
                       static_cast<int>(T_base_candidates.size()), remaining);
  }
  WriteCrops(T_base_candidates, out);
  return stats;
}

int GraspCropper::PreFilter(std::span<const Eigen::Vector3f> p_base_scene,
                            const Eigen::AlignedBox3d& bounds) {
  const Eigen::Vector3f lo = bounds.min().cast<float>(), hi = bounds.max().cast<float>();
  x_.clear();
  y_.clear();
  z_.clear();
  for (const Eigen::Vector3f& p : p_base_scene) {
    // NaN fails every comparison
    if (p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y() &&
        p.z() >= lo.z() && p.z() <= hi.z()) {
      x_.push_back(p.x());
      y_.push_back(p.y());
      z_.push_back(p.z());
    }
  }
  return static_cast<int>(x_.size());
}

void GraspCropper::MarkMembership(std::span<const Eigen::Isometry3d> T_base_candidates) {
  // word w of point i at masks_[w * num_pre + i]
  const std::size_t num_pre = x_.size();
  masks_.assign(static_cast<std::size_t>(words_) * num_pre, 0);
  const float hx = static_cast<float>(config_.box_half_x_m);
  const float hy = static_cast<float>(config_.box_half_y_m);
  const float z_lo = static_cast<float>(config_.box_z_min_m);
  const float z_hi = static_cast<float>(config_.box_z_max_m);
  for (std::size_t n = 0; n < T_base_candidates.size(); ++n) {
    const GraspFromBase g = MakeGraspFromBase(T_base_candidates[n]);
    std::uint64_t* mask = masks_.data() + (n / 64) * num_pre;
    const std::uint64_t bit = std::uint64_t{1} << (n % 64);
    for (std::size_t i = 0; i < num_pre; ++i) {
      const float gx = g.a[0] * x_[i] + g.a[1] * y_[i] + g.a[2] * z_[i] + g.b[0];
      const float gy = g.a[3] * x_[i] + g.a[4] * y_[i] + g.a[5] * z_[i] + g.b[1];
      const float gz = g.a[6] * x_[i] + g.a[7] * y_[i] + g.a[8] * z_[i] + g.b[2];
      const bool inside = std::abs(gx) <= hx && std::abs(gy) <= hy && gz > z_lo && gz < z_hi;
      mask[i] |= inside ? bit : 0;
    }
  }
}

int GraspCropper::CollectUnion() {
  const std::size_t num_pre = x_.size();
  ux_.clear();
  uy_.clear();
  uz_.clear();
  umasks_.clear();
  for (std::size_t i = 0; i < num_pre; ++i) {
    std::uint64_t any = 0;
    for (int w = 0; w < words_; ++w) any |= masks_[w * num_pre + i];
    if (any == 0) continue;
    ux_.push_back(x_[i]);
    uy_.push_back(y_[i]);
    uz_.push_back(z_[i]);
    for (int w = 0; w < words_; ++w) umasks_.push_back(masks_[w * num_pre + i]);
  }
  const int num_union = static_cast<int>(ux_.size());
  // bound the work: an evenly spaced subset, in input order
  num_used_ = std::min(num_union, config_.max_union_points);
  if (num_used_ < num_union) {
    for (int j = 0; j < num_used_; ++j) {
      const int i = static_cast<int>(static_cast<std::int64_t>(j) * num_union / num_used_);
      ux_[j] = ux_[i];
      uy_[j] = uy_[i];
      uz_[j] = uz_[i];
      for (int w = 0; w < words_; ++w) umasks_[j * words_ + w] = umasks_[i * words_ + w];
    }
  }
  return num_union;
}

bool GraspCropper::InBox(int j, int n) const {
  return (umasks_[static_cast<std::size_t>(j) * words_ + n / 64] >> (n % 64)) & 1u;
}

int GraspCropper::PickSmallCrops(int num_candidates) {
  const int per_crop = config_.points_per_crop;
  counts_.assign(num_candidates, 0);
  taken_.assign(num_candidates, 0);
  picks_.resize(static_cast<std::size_t>(num_candidates) * per_crop);
  int large = 0;
  for (int n = 0; n < num_candidates; ++n) {
    for (int j = 0; j < num_used_; ++j) counts_[n] += InBox(j, n) ? 1 : 0;
    if (counts_[n] > per_crop) {
      ++large;
      continue;
    }
    for (int j = 0; j < num_used_; ++j) {
      if (InBox(j, n)) picks_[static_cast<std::size_t>(n) * per_crop + taken_[n]++] = j;
    }
  }
  return large;
}

void GraspCropper::PickFarthestPoints(const Eigen::Vector3f& p_base_start, int num_candidates,
                                      int remaining) {
  const int per_crop = config_.points_per_crop;
  // (union) -> k-d tree leaves of padded slots
  LeafSampler& f = fps_;
  f.order.resize(num_used_);
  for (int j = 0; j < num_used_; ++j) f.order[j] = j;
  leaves_.clear();
  SplitIntoLeaves(ux_.data(), uy_.data(), uz_.data(), 0, num_used_, &f.order, &leaves_);
  const int num_leaves = static_cast<int>(leaves_.size());
  const std::size_t slots = static_cast<std::size_t>(num_leaves) * kLeafSlots;
  f.x.resize(slots);
  f.y.resize(slots);
  f.z.resize(slots);
  f.min_d2.resize(slots);
  f.slot_point.resize(slots);
  for (std::vector<float>* v : {&f.lo_x, &f.lo_y, &f.lo_z, &f.hi_x, &f.hi_y, &f.hi_z}) {
    v->resize(num_leaves);
  }
  f.bound.resize(num_leaves);
  f.leaf_max.assign(num_leaves, std::numeric_limits<float>::max());
  f.leaf_arg.resize(num_leaves);
  for (int l = 0; l < num_leaves; ++l) {
    const auto [begin, end] = leaves_[l];
    Eigen::AlignedBox3f box;
    for (int k = 0; k < kLeafSlots; ++k) {
      const int s = l * kLeafSlots + k;
      const bool real = begin + k < end;
      const int j = f.order[real ? begin + k : begin];  // padding repeats the first point
      f.x[s] = ux_[j];
      f.y[s] = uy_[j];
      f.z[s] = uz_[j];
      f.min_d2[s] = real ? std::numeric_limits<float>::max() : -1.f;
      f.slot_point[s] = real ? j : -1;
      box.extend(Eigen::Vector3f(ux_[j], uy_[j], uz_[j]));
    }
    f.lo_x[l] = box.min().x();
    f.lo_y[l] = box.min().y();
    f.lo_z[l] = box.min().z();
    f.hi_x[l] = box.max().x();
    f.hi_y[l] = box.max().y();
    f.hi_z[l] = box.max().z();
    f.leaf_arg[l] = l * kLeafSlots;
  }

  // the first point: the one nearest p_base_start
  int q = 0;
  float q_d2 = std::numeric_limits<float>::max();
  for (int j = 0; j < num_used_; ++j) {
    const float d2 = (Eigen::Vector3f(ux_[j], uy_[j], uz_[j]) - p_base_start).squaredNorm();
    if (d2 < q_d2) {
      q_d2 = d2;
      q = j;
    }
  }
  // (leaves) -> farthest-point order, until every large crop is full
  while (true) {
    for (int n = 0; n < num_candidates; ++n) {
      if (counts_[n] <= per_crop || taken_[n] == per_crop || !InBox(q, n)) continue;
      picks_[static_cast<std::size_t>(n) * per_crop + taken_[n]++] = q;
      if (taken_[n] == per_crop) --remaining;
    }
    if (remaining == 0) return;
    const Eigen::Vector3f p(ux_[q], uy_[q], uz_[q]);
    BoxDistances(f.lo_x.data(), f.lo_y.data(), f.lo_z.data(), f.hi_x.data(), f.hi_y.data(),
                 f.hi_z.data(), num_leaves, p, f.bound.data());
    for (int l = 0; l < num_leaves; ++l) {
      // no point of the leaf comes nearer than its box: skip it when that cannot lower its max
      if (f.bound[l] < f.leaf_max[l]) {
        f.leaf_max[l] = UpdateLeaf(f.x.data(), f.y.data(), f.z.data(), f.min_d2.data(),
                                   l * kLeafSlots, p, &f.leaf_arg[l]);
      }
    }
    const float best = Eigen::Map<const Eigen::ArrayXf>(f.leaf_max.data(), num_leaves).maxCoeff();
    if (!(best > 0.f)) return;  // every point taken (left: duplicates)
    int best_leaf = 0;
    while (f.leaf_max[best_leaf] != best) ++best_leaf;
    q = f.slot_point[f.leaf_arg[best_leaf]];
  }
}

void GraspCropper::WriteCrops(std::span<const Eigen::Isometry3d> T_base_candidates,
                              CropBatch* out) const {
  const int num_candidates = static_cast<int>(T_base_candidates.size());
  const int per_crop = config_.points_per_crop;
  out->Resize(num_candidates, per_crop);
  const float cx = static_cast<float>(config_.closing_half_x_m);
  const float cy = static_cast<float>(config_.closing_half_y_m);
  const float cz_lo = static_cast<float>(config_.closing_z_min_m);
  const float cz_hi = static_cast<float>(config_.closing_z_max_m);
  for (int n = 0; n < num_candidates; ++n) {
    const GraspFromBase g = MakeGraspFromBase(T_base_candidates[n]);
    float* dst = out->mutable_crop(n).data();
    const int* picks = picks_.data() + static_cast<std::size_t>(n) * per_crop;
    int closing = 0;
    for (int k = 0; k < taken_[n]; ++k) {
      const int j = picks[k];
      const float gx = g.a[0] * ux_[j] + g.a[1] * uy_[j] + g.a[2] * uz_[j] + g.b[0];
      const float gy = g.a[3] * ux_[j] + g.a[4] * uy_[j] + g.a[5] * uz_[j] + g.b[1];
      const float gz = g.a[6] * ux_[j] + g.a[7] * uy_[j] + g.a[8] * uz_[j] + g.b[2];
      dst[3 * k] = gx;
      dst[3 * k + 1] = gy;
      dst[3 * k + 2] = gz;
      closing += static_cast<int>(std::abs(gx) <= cx && std::abs(gy) <= cy && gz > cz_lo &&
                                  gz < cz_hi);
    }
    std::fill(dst + 3 * taken_[n], dst + 3 * per_crop, 0.f);
    out->num_points[n] = taken_[n];
    out->num_closing_points[n] = closing;
  }
}

}  // namespace vfas::core
