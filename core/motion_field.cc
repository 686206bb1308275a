#include "core/motion_field.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

namespace vfas::core {
namespace {

// The flow crop is never smaller than this along either axis, pixels: DIS needs a pyramid level
// at its finest scale (at least ~91 px along the long side for the 8 px patches at 1/4
// resolution), and a crop is never worth less than the context that gives.
constexpr int kMinFlowSidePx = 128;
// Crop sizes are rounded up to multiples of this, pixels, so that OpenCV's internal pyramids keep
// their size (and their memory) while the neighbourhood drifts by a few pixels between calls.
constexpr int kFlowSizeQuantumPx = 32;

// Half side of the patch whose grey levels must match at both ends of a flow vector, pixels.
constexpr int kMismatchHalfSidePx = 2;
// Patches whose mean absolute deviation is below this (grey levels) count as this contrasted
// when their mismatch is normalised: sensor noise alone must not make a vector look wrong.
constexpr double kMinPatchContrast = 5.0;

// Farneback parameters: the pyramid, window and polynomial settings of OpenCV's samples. On the
// synthetic tests 5 levels change nothing (the crop limits the pyramid) and 21-25 px windows
// lose reach and accuracy.
constexpr double kFarnebackPyrScale = 0.5;
constexpr int kFarnebackLevels = 3;
constexpr int kFarnebackWindowPx = 15;
constexpr int kFarnebackIterations = 3;
constexpr int kFarnebackPolyN = 5;
constexpr double kFarnebackPolySigma = 1.2;

// A previous-frame pixel whose 3-D point lies within ρ of the centre.
struct NeighbourPixel {
  int u = 0;
  int v = 0;
  Eigen::Vector3d p_base_m;  // its point in the base frame, metres
};

bool IsValidDepth(float z) { return std::isfinite(z) && z > 0.f; }

// Colour CV_8UC3 and depth CV_32FC1 of one size that the intrinsics describe, a finite pose and
// a finite timestamp. Checked without throwing: bad data is an expected outcome here.
bool IsUsableFrame(const RgbdFrame& frame) {
  const CameraIntrinsics& k = frame.intrinsics;
  return !frame.color.empty() && !frame.depth.empty() && frame.color.type() == CV_8UC3 &&
         frame.depth.type() == CV_32FC1 && frame.color.size() == frame.depth.size() &&
         k.width == frame.depth.cols && k.height == frame.depth.rows && std::isfinite(k.fx) &&
         k.fx > 0 && std::isfinite(k.fy) && k.fy > 0 && std::isfinite(k.cx) &&
         std::isfinite(k.cy) && frame.T_base_camera.matrix().allFinite() &&
         std::isfinite(frame.timestamp_s);
}

bool SameIntrinsics(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy;
}

// The pixel range [*lo, *hi] (inclusive, clipped to [0, n)) that a ball of radius r at lateral
// coordinate a and depth z (camera frame, metres) covers along one image axis with focal length
// f and principal point c. Exact: the bounds are the tangents from the optical centre. False when
// the ball covers no pixel of that axis (outside the field of view, or behind the camera).
bool BallPixelRange(double a, double z, double r, double f, double c, int n, int* lo, int* hi) {
  const double d = std::hypot(a, z);
  if (d <= r) {  // the optical centre is inside the ball: it can be seen anywhere
    *lo = 0;
    *hi = n - 1;
    return true;
  }
  constexpr double kHalfPi = 0.5 * std::numbers::pi;
  const double theta = std::atan2(a, z);
  const double delta = std::asin(r / d);
  const double theta_lo = theta - delta;
  const double theta_hi = theta + delta;
  if (theta_hi <= -kHalfPi || theta_lo >= kHalfPi) return false;
  const double x_lo = theta_lo <= -kHalfPi ? -std::numeric_limits<double>::infinity()
                                           : c + f * std::tan(theta_lo);
  const double x_hi = theta_hi >= kHalfPi ? std::numeric_limits<double>::infinity()
                                          : c + f * std::tan(theta_hi);
  if (x_hi < 0.0 || x_lo > n - 1.0) return false;
  *lo = x_lo <= 0.0 ? 0 : static_cast<int>(std::floor(x_lo));
  *hi = x_hi >= n - 1.0 ? n - 1 : static_cast<int>(std::ceil(x_hi));
  return *lo <= *hi;
}

// The image window (pixels) that a ball of radius r around p_camera (metres, camera frame)
// projects to, or nothing when it is out of view.
std::optional<cv::Rect> BallWindow(const Eigen::Vector3d& p_camera, double r,
                                   const CameraIntrinsics& k) {
  int u_lo = 0, u_hi = 0, v_lo = 0, v_hi = 0;
  if (!BallPixelRange(p_camera.x(), p_camera.z(), r, k.fx, k.cx, k.width, &u_lo, &u_hi) ||
      !BallPixelRange(p_camera.y(), p_camera.z(), r, k.fy, k.cy, k.height, &v_lo, &v_hi)) {
    return std::nullopt;
  }
  return cv::Rect(u_lo, v_lo, u_hi - u_lo + 1, v_hi - v_lo + 1);
}

// [lo, lo + len) grown to at least `min_len` and rounded up to a multiple of the size quantum,
// centred where possible, kept inside [0, n).
void GrowRange(int n, int min_len, int* lo, int* len) {
  int target = std::max(*len, min_len);
  target = (target + kFlowSizeQuantumPx - 1) / kFlowSizeQuantumPx * kFlowSizeQuantumPx;
  target = std::min(target, n);
  const int start = *lo - (target - *len) / 2;
  *lo = std::clamp(start, 0, n - target);
  *len = target;
}

// Bilinear depth at (x, y) (pixels). False when a neighbour has no depth or the four neighbours
// span more than `max_step_m` (a depth edge: interpolating across it invents a surface).
bool SampleDepthBilinear(const cv::Mat& depth, double x, double y, double max_step_m,
                         double* z_m) {
  if (!(x >= 0.0 && y >= 0.0)) return false;  // also rejects NaN
  const int x0 = static_cast<int>(x);
  const int y0 = static_cast<int>(y);
  if (x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) return false;
  const float* row0 = depth.ptr<float>(y0);
  const float* row1 = depth.ptr<float>(y0 + 1);
  const float z00 = row0[x0], z01 = row0[x0 + 1], z10 = row1[x0], z11 = row1[x0 + 1];
  if (!(IsValidDepth(z00) && IsValidDepth(z01) && IsValidDepth(z10) && IsValidDepth(z11))) {
    return false;
  }
  const float z_min = std::min(std::min(z00, z01), std::min(z10, z11));
  const float z_max = std::max(std::max(z00, z01), std::max(z10, z11));
  if (z_max - z_min > max_step_m) return false;
  const double ax = x - x0;
  const double ay = y - y0;
  *z_m = (1.0 - ay) * ((1.0 - ax) * z00 + ax * z01) + ay * ((1.0 - ax) * z10 + ax * z11);
  return true;
}

// Photometric mismatch of a flow vector: the mean absolute difference between the
// (2 kMismatchHalfSidePx + 1)^2 patch of `grey0` (CV_8UC1) around integer pixel (x0, y0) and the
// bilinearly sampled patch of `grey1` around (x1, y1), each taken relative to its own mean (a
// change of brightness costs nothing), over the first patch's mean absolute deviation (its
// contrast, floored at kMinPatchContrast). About 0 for a right vector on textured surface,
// about 1 or more for a wrong one; small on textureless patches, where a vector cannot be
// judged. Nothing when a patch leaves its image.
std::optional<double> PatchMismatch(const cv::Mat& grey0, int x0, int y0, const cv::Mat& grey1,
                                    double x1, double y1) {
  constexpr int h = kMismatchHalfSidePx;
  if (x0 - h < 0 || y0 - h < 0 || x0 + h >= grey0.cols || y0 + h >= grey0.rows) {
    return std::nullopt;
  }
  if (!(x1 - h >= 0.0 && y1 - h >= 0.0)) return std::nullopt;  // also rejects NaN
  const int xi = static_cast<int>(x1);
  const int yi = static_cast<int>(y1);
  if (xi + h + 1 >= grey1.cols || yi + h + 1 >= grey1.rows) return std::nullopt;
  const double ax = x1 - xi;
  const double ay = y1 - yi;
  const double w00 = (1 - ax) * (1 - ay), w01 = ax * (1 - ay), w10 = (1 - ax) * ay, w11 = ax * ay;
  double difference[(2 * h + 1) * (2 * h + 1)];
  double level0[(2 * h + 1) * (2 * h + 1)];
  double mean = 0.0;
  double mean0 = 0.0;
  int n = 0;
  for (int dy = -h; dy <= h; ++dy) {
    const uchar* row0 = grey0.ptr<uchar>(y0 + dy);
    const uchar* row1 = grey1.ptr<uchar>(yi + dy);
    const uchar* row1_next = grey1.ptr<uchar>(yi + dy + 1);
    for (int dx = -h; dx <= h; ++dx) {
      const int x = xi + dx;
      const double level1 =
          w00 * row1[x] + w01 * row1[x + 1] + w10 * row1_next[x] + w11 * row1_next[x + 1];
      level0[n] = row0[x0 + dx];
      difference[n] = level1 - level0[n];
      mean += difference[n];
      mean0 += level0[n++];
    }
  }
  mean /= n;
  mean0 /= n;
  double sum = 0.0;
  double contrast0 = 0.0;
  for (int i = 0; i < n; ++i) {
    sum += std::abs(difference[i] - mean);
    contrast0 += std::abs(level0[i] - mean0);
  }
  return sum / std::max(contrast0, n * kMinPatchContrast);
}

// Mean of `values` without the lowest and highest `trim_fraction` of them; the median when
// that trims everything. Reorders `values`.
double TrimmedMean(std::vector<double>& values, double trim_fraction) {
  const std::size_t n = values.size();
  std::sort(values.begin(), values.end());
  const std::size_t k = static_cast<std::size_t>(trim_fraction * static_cast<double>(n));
  if (2 * k >= n) {
    return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
  }
  double sum = 0.0;
  for (std::size_t i = k; i < n - k; ++i) sum += values[i];
  return sum / static_cast<double>(n - 2 * k);
}

// A continuous `size` x `type` view into `store`, which grows (and only grows) to hold it.
// OpenCV's DIS needs continuous images, which ROI views of a full frame are not.
cv::Mat ContinuousView(cv::Mat& store, cv::Size size, int type) {
  const std::size_t bytes = static_cast<std::size_t>(size.area()) * CV_ELEM_SIZE(type);
  if (store.empty() || store.total() * store.elemSize() < bytes) {
    store.create(1, static_cast<int>(bytes), CV_8UC1);
  }
  return cv::Mat(size, type, store.data);
}

void CheckConfig(const MotionFieldConfig& c) {
  auto fail = [](const std::string& what) {
    throw std::invalid_argument("MotionFieldConfig: " + what);
  };
  std::ostringstream s;
  if (!(std::isfinite(c.radius_m) && c.radius_m > 0)) {
    s << "radius_m must be finite and positive, got " << c.radius_m;
  } else if (c.min_points < 1 || c.max_points < c.min_points) {
    s << "need 1 <= min_points <= max_points, got min_points=" << c.min_points
      << " max_points=" << c.max_points;
  } else if (!(c.trim_fraction >= 0 && c.trim_fraction <= 0.5)) {
    s << "trim_fraction must lie in [0, 0.5], got " << c.trim_fraction;
  } else if (!(std::isfinite(c.max_speed_mps) && c.max_speed_mps > 0)) {
    s << "max_speed_mps must be finite and positive, got " << c.max_speed_mps;
  } else if (c.flow_margin_px < 0) {
    s << "flow_margin_px must be >= 0, got " << c.flow_margin_px;
  } else if (!(c.max_depth_step_m > 0)) {
    s << "max_depth_step_m must be positive, got " << c.max_depth_step_m;
  } else if (!(c.max_patch_mismatch > 0)) {
    s << "max_patch_mismatch must be positive, got " << c.max_patch_mismatch;
  } else if (!(c.min_tracked_fraction >= 0 && c.min_tracked_fraction <= 1)) {
    s << "min_tracked_fraction must lie in [0, 1], got " << c.min_tracked_fraction;
  }
  if (!s.str().empty()) fail(s.str());
}

int OpenCvDisPreset(MotionFieldConfig::DisPreset preset) {
  switch (preset) {
    case MotionFieldConfig::DisPreset::kUltrafast:
      return cv::DISOpticalFlow::PRESET_ULTRAFAST;
    case MotionFieldConfig::DisPreset::kFast:
      return cv::DISOpticalFlow::PRESET_FAST;
    case MotionFieldConfig::DisPreset::kMedium:
      return cv::DISOpticalFlow::PRESET_MEDIUM;
  }
  return cv::DISOpticalFlow::PRESET_FAST;
}

}  // namespace

struct MotionField::Workspace {
  cv::Ptr<cv::DISOpticalFlow> dis;  // null when the method is Farneback
  // backing stores of the continuous crops (grey previous, grey current, flow)
  cv::Mat grey_previous_store;
  cv::Mat grey_current_store;
  cv::Mat flow_store;
  std::vector<NeighbourPixel> neighbourhood;
  std::vector<Eigen::Vector3d> velocities_mps;
  std::vector<double> axis_values;
};

MotionField::MotionField(const MotionFieldConfig& config)
    : config_(config), workspace_(std::make_unique<Workspace>()) {
  CheckConfig(config_);
  if (config_.method == MotionFieldConfig::Method::kDis) {
    workspace_->dis = cv::DISOpticalFlow::create(OpenCvDisPreset(config_.dis_preset));
  }
}

MotionField::~MotionField() = default;
MotionField::MotionField(MotionField&&) noexcept = default;
MotionField& MotionField::operator=(MotionField&&) noexcept = default;

MotionEstimate MotionField::Estimate(const RgbdFrame& previous, const RgbdFrame& current,
                                     const Eigen::Vector3d& p_base_center) {
  MotionEstimate estimate;
  if (!IsUsableFrame(previous) || !IsUsableFrame(current) ||
      !SameIntrinsics(previous.intrinsics, current.intrinsics) || !p_base_center.allFinite()) {
    return estimate;
  }
  const double dt_s = current.timestamp_s - previous.timestamp_s;
  if (!(dt_s > 0.0)) return estimate;
  estimate.dt_s = dt_s;
  const CameraIntrinsics& k = previous.intrinsics;
  if (k.width < kMinFlowSidePx || k.height < kMinFlowSidePx) return estimate;

  // (previous depth, centre) -> pixels whose point lies within ρ of the centre
  const Eigen::Vector3d p_camera_center = previous.T_base_camera.inverse() * p_base_center;
  const std::optional<cv::Rect> window = BallWindow(p_camera_center, config_.radius_m, k);
  if (!window) return estimate;
  Workspace& ws = *workspace_;
  ws.neighbourhood.clear();
  const double r2 = config_.radius_m * config_.radius_m;
  int u_min = window->x + window->width, u_max = -1, v_min = window->y + window->height, v_max = -1;
  for (int v = window->y; v < window->y + window->height; ++v) {
    const float* depth_row = previous.depth.ptr<float>(v);
    const double y_per_z = (v - k.cy) / k.fy;
    for (int u = window->x; u < window->x + window->width; ++u) {
      const float z = depth_row[u];
      if (!IsValidDepth(z)) continue;
      const Eigen::Vector3d p_camera((u - k.cx) / k.fx * z, y_per_z * z, z);
      if ((p_camera - p_camera_center).squaredNorm() > r2) continue;
      ws.neighbourhood.push_back({u, v, previous.T_base_camera * p_camera});
      u_min = std::min(u_min, u);
      u_max = std::max(u_max, u);
      v_min = std::min(v_min, v);
      v_max = std::max(v_max, v);
    }
  }
  if (static_cast<int>(ws.neighbourhood.size()) < config_.min_points) {
    estimate.num_points = static_cast<int>(ws.neighbourhood.size());
    return estimate;
  }

  // (both colour images) -> flow on a crop around the neighbourhood, grown by the margin
  const int margin = std::min(config_.flow_margin_px, std::max(k.width, k.height));
  int x = std::max(0, u_min - margin);
  int y = std::max(0, v_min - margin);
  int w = std::min(k.width, u_max + margin + 1) - x;
  int h = std::min(k.height, v_max + margin + 1) - y;
  GrowRange(k.width, kMinFlowSidePx, &x, &w);
  GrowRange(k.height, kMinFlowSidePx, &y, &h);
  const cv::Rect crop(x, y, w, h);
  cv::Mat grey_previous = ContinuousView(ws.grey_previous_store, crop.size(), CV_8UC1);
  cv::Mat grey_current = ContinuousView(ws.grey_current_store, crop.size(), CV_8UC1);
  cv::Mat flow = ContinuousView(ws.flow_store, crop.size(), CV_32FC2);
  cv::cvtColor(previous.color(crop), grey_previous, cv::COLOR_RGB2GRAY);
  cv::cvtColor(current.color(crop), grey_current, cv::COLOR_RGB2GRAY);
  if (ws.dis) {
    // DIS takes a flow of the input's size as an initial guess and, once given one, keeps
    // reading initial guesses on later calls; a zero field of the crop's size on every call
    // keeps the calls alike (and lets DIS write into our buffer).
    flow.setTo(cv::Scalar::all(0));
    ws.dis->calc(grey_previous, grey_current, flow);
  } else {
    cv::calcOpticalFlowFarneback(grey_previous, grey_current, flow, kFarnebackPyrScale,
                                 kFarnebackLevels, kFarnebackWindowPx, kFarnebackIterations,
                                 kFarnebackPolyN, kFarnebackPolySigma, 0);
  }

  // (neighbourhood, flow, current depth) -> per-point base-frame velocities
  const std::size_t n = ws.neighbourhood.size();
  const std::size_t m = std::min(n, static_cast<std::size_t>(config_.max_points));
  const double max_step_m2 = config_.max_speed_mps * dt_s * config_.max_speed_mps * dt_s;
  ws.velocities_mps.clear();
  int num_checked = 0;  // points that reached the patch check
  for (std::size_t i = 0; i < m; ++i) {
    const NeighbourPixel& pixel = ws.neighbourhood[i * n / m];  // evenly spread subsample
    const int x0 = pixel.u - crop.x;
    const int y0 = pixel.v - crop.y;
    const cv::Vec2f f = flow.at<cv::Vec2f>(y0, x0);
    const double u1 = pixel.u + static_cast<double>(f[0]);
    const double v1 = pixel.v + static_cast<double>(f[1]);
    double z1 = 0.0;
    if (!SampleDepthBilinear(current.depth, u1, v1, config_.max_depth_step_m, &z1)) continue;
    // a flow vector that does not land on the same image patch is wrong (or was not found)
    ++num_checked;
    const std::optional<double> mismatch =
        PatchMismatch(grey_previous, x0, y0, grey_current, x0 + f[0], y0 + f[1]);
    if (!mismatch || *mismatch > config_.max_patch_mismatch) continue;
    const Eigen::Vector3d p1_camera((u1 - k.cx) * z1 / k.fx, (v1 - k.cy) * z1 / k.fy, z1);
    const Eigen::Vector3d step_m = current.T_base_camera * p1_camera - pixel.p_base_m;
    if (step_m.squaredNorm() > max_step_m2) continue;
    ws.velocities_mps.push_back(step_m / dt_s);
  }
  estimate.num_points = static_cast<int>(ws.velocities_mps.size());
  // few matches among many candidates: the flow failed here (motion beyond its reach, say),
  // and the few that pass by chance say nothing
  if (estimate.num_points < config_.min_points ||
      estimate.num_points < config_.min_tracked_fraction * num_checked) {
    return estimate;
  }

  // (velocities) -> per-axis trimmed mean
  for (int axis = 0; axis < 3; ++axis) {
    ws.axis_values.clear();
    for (const Eigen::Vector3d& velocity : ws.velocities_mps) {
      ws.axis_values.push_back(velocity[axis]);
    }
    estimate.v_base_mps[axis] = TrimmedMean(ws.axis_values, config_.trim_fraction);
  }
  estimate.valid = true;
  return estimate;
}

}  // namespace vfas::core
