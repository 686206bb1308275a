#include "hw/tum_recording.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <sstream>
#include <string_view>
#include <system_error>
#include <tuple>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

namespace vfas::hw {
namespace {

namespace fs = std::filesystem;

std::string Quote(const std::string& text) { return "'" + text + "'"; }

std::string Format17(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.17g", x);
  return buffer;
}

// A whole token as a finite double, or nullopt.
std::optional<double> ParseDouble(std::string_view token) {
  if (token.empty()) return std::nullopt;
  const std::string text(token);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(text.c_str(), &end);
  if (errno == ERANGE || end != text.c_str() + text.size() || !std::isfinite(value)) return std::nullopt;
  return value;
}

// ---- camera.yaml: strict reading in the scenario's style (FILE:LINE:COLUMN: KEY: problem) ----

class CameraYaml final {
 public:
  explicit CameraYaml(const fs::path& path) : name_(path.string()) {}

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& key, const std::string& problem) const {
    std::ostringstream s;
    s << name_;
    if (mark.line >= 0) s << ":" << mark.line + 1 << ":" << mark.column + 1;
    s << ": " << (key.empty() ? "" : key + ": ") << problem;
    throw RecordingError(s.str());
  }

  double Number(const YAML::Node& node, const std::string& key) const {
    if (!node.IsScalar() || node.Tag() != "?") Fail(node.Mark(), key, "expected a number");
    const std::optional<double> value = ParseDouble(node.Scalar());
    if (!value) Fail(node.Mark(), key, "expected a finite number, got " + Quote(node.Scalar()));
    return *value;
  }

  int Integer(const YAML::Node& node, const std::string& key, int lo, int hi) const {
    if (!node.IsScalar() || node.Tag() != "?") Fail(node.Mark(), key, "expected an integer");
    const std::string& text = node.Scalar();
    if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) {
      Fail(node.Mark(), key, "expected an integer, got " + Quote(text));
    }
    const int value = std::stoi(text);
    if (value < lo || value > hi) {
      Fail(node.Mark(), key, text + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return value;
  }

  std::vector<double> Numbers(const YAML::Node& node, const std::string& key, std::size_t min_size,
                              std::size_t max_size) const {
    if (!node.IsSequence() || node.size() < min_size || node.size() > max_size) {
      const std::string sizes = min_size == max_size
                                    ? std::to_string(min_size)
                                    : std::to_string(min_size) + " to " + std::to_string(max_size);
      Fail(node.Mark(), key, "expected a sequence of " + sizes + " numbers");
    }
    std::vector<double> values;
    for (std::size_t i = 0; i < node.size(); ++i) {
      values.push_back(Number(node[i], key + "[" + std::to_string(i) + "]"));
    }
    return values;
  }

  // The map's entries, each key checked against `allowed`.
  std::vector<std::pair<std::string, YAML::Node>> Map(const YAML::Node& node, const std::string& key,
                                                      const std::vector<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node.Mark(), key, "expected a map");
    std::vector<std::pair<std::string, YAML::Node>> entries;
    for (const auto& entry : node) {
      const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : std::string();
      const std::string path = key.empty() ? name : key + "." + name;
      if (std::find(allowed.begin(), allowed.end(), name) == allowed.end()) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(entry.first.Mark(), path, "unknown key (allowed: " + list + ")");
      }
      for (const auto& [seen, unused] : entries) {
        if (seen == name) Fail(entry.first.Mark(), path, "duplicate key");
      }
      entries.emplace_back(name, entry.second);
    }
    return entries;
  }

 private:
  std::string name_;
};

const YAML::Node* Find(const std::vector<std::pair<std::string, YAML::Node>>& entries, const std::string& key) {
  for (const auto& [name, node] : entries) {
    if (name == key) return &node;
  }
  return nullptr;
}

// ---- text lists ----

// Reads a text file's lines; throws RecordingError naming it when it cannot be opened.
std::vector<std::string> ReadLines(const fs::path& path) {
  std::ifstream in(path);
  if (!in) {
    throw RecordingError(path.string() + ": cannot open (" +
                         (fs::exists(path) ? "unreadable" : "no such file") + ")");
  }
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

bool IsBlankOrComment(const std::string& line) {
  const std::size_t first = line.find_first_not_of(" \t");
  return first == std::string::npos || line[first] == '#';
}

std::vector<std::string> Tokens(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> tokens;
  for (std::string token; in >> token;) tokens.push_back(token);
  return tokens;
}

[[noreturn]] void FailLine(const fs::path& path, std::size_t line_index, const std::string& problem) {
  throw RecordingError(path.string() + ":" + std::to_string(line_index + 1) + ": " + problem);
}

struct ListedImage {
  double t_s = 0.0;
  fs::path path;
};

// rgb.txt / depth.txt: "timestamp filename", filenames relative to the recording.
std::vector<ListedImage> ReadImageList(const fs::path& dir, const char* file) {
  const fs::path path = dir / file;
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<ListedImage> images;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (IsBlankOrComment(lines[i])) continue;
    const std::vector<std::string> tokens = Tokens(lines[i]);
    const std::optional<double> t = tokens.empty() ? std::nullopt : ParseDouble(tokens[0]);
    if (tokens.size() != 2 || !t) {
      FailLine(path, i, "expected 'timestamp filename', got " + Quote(lines[i]));
    }
    if (!images.empty() && *t <= images.back().t_s) {
      FailLine(path, i, "timestamp " + tokens[0] + " does not increase over the previous line's");
    }
    const fs::path image = dir / tokens[1];
    std::error_code error;
    if (!fs::is_regular_file(image, error)) FailLine(path, i, "image " + Quote(image.string()) + " does not exist");
    images.push_back({*t, image});
  }
  return images;
}

struct PoseSample {
  double t_s = 0.0;
  TumPose pose;
};

// camera_poses.txt (TUM trajectory): "timestamp tx ty tz qx qy qz qw".
std::vector<PoseSample> ReadPoses(const fs::path& path) {
  const std::vector<std::string> lines = ReadLines(path);
  std::vector<PoseSample> poses;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (IsBlankOrComment(lines[i])) continue;
    const std::vector<std::string> tokens = Tokens(lines[i]);
    double v[8];
    bool ok = tokens.size() == 8;
    for (std::size_t k = 0; ok && k < 8; ++k) {
      const std::optional<double> x = ParseDouble(tokens[k]);
      ok = x.has_value();
      if (ok) v[k] = *x;
    }
    if (!ok) FailLine(path, i, "expected 'timestamp tx ty tz qx qy qz qw' (8 numbers), got " + Quote(lines[i]));
    PoseSample sample;
    sample.t_s = v[0];
    sample.pose.t = {v[1], v[2], v[3]};
    sample.pose.q = Eigen::Quaterniond(v[7], v[4], v[5], v[6]);
    if (std::abs(sample.pose.q.norm() - 1.0) > 1e-3) {
      FailLine(path, i, "quaternion (qx qy qz qw) has norm " + Format17(sample.pose.q.norm()) + ", expected 1");
    }
    if (!poses.empty() && sample.t_s <= poses.back().t_s) {
      FailLine(path, i, "timestamp " + tokens[0] + " does not increase over the previous line's");
    }
    poses.push_back(sample);
  }
  return poses;
}

// The pose at t_s (RecordingReaderConfig's rules), or nullopt.
std::optional<Eigen::Isometry3d> PoseAt(const std::vector<PoseSample>& poses, double t_s,
                                        const RecordingReaderConfig& config) {
  if (poses.empty()) return std::nullopt;
  const auto after = std::lower_bound(poses.begin(), poses.end(), t_s,
                                      [](const PoseSample& p, double t) { return p.t_s < t; });
  if (after != poses.end() && after->t_s == t_s) return DecodePose(after->pose);
  if (after != poses.begin() && after != poses.end()) {
    const PoseSample& a = *(after - 1);
    const PoseSample& b = *after;
    if (b.t_s - a.t_s <= config.max_pose_interpolation_gap_s) {
      const double s = (t_s - a.t_s) / (b.t_s - a.t_s);
      TumPose p;
      p.t = (1.0 - s) * a.pose.t + s * b.pose.t;
      p.q = a.pose.q.normalized().slerp(s, b.pose.q.normalized());
      return DecodePose(p);
    }
  }
  const PoseSample* nearest = nullptr;
  if (after != poses.end()) nearest = &*after;
  if (after != poses.begin() && (!nearest || t_s - (after - 1)->t_s < nearest->t_s - t_s)) nearest = &*(after - 1);
  if (std::abs(nearest->t_s - t_s) <= config.max_association_difference_s) return DecodePose(nearest->pose);
  return std::nullopt;
}

// (rgb, depth) -> pairs, as TUM's associate.py: the closest pairs within the tolerance first,
// each image used once; returned in colour order.
std::vector<std::pair<std::size_t, std::size_t>> Associate(const std::vector<ListedImage>& rgb,
                                                           const std::vector<ListedImage>& depth,
                                                           double max_difference_s) {
  std::vector<std::tuple<double, std::size_t, std::size_t>> candidates;
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    auto j = std::lower_bound(depth.begin(), depth.end(), rgb[i].t_s - max_difference_s,
                              [](const ListedImage& d, double t) { return d.t_s < t; });
    for (; j != depth.end() && j->t_s <= rgb[i].t_s + max_difference_s; ++j) {
      candidates.emplace_back(std::abs(j->t_s - rgb[i].t_s), i, static_cast<std::size_t>(j - depth.begin()));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> rgb_used(rgb.size(), false), depth_used(depth.size(), false);
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  for (const auto& [difference, i, j] : candidates) {
    if (rgb_used[i] || depth_used[j]) continue;
    rgb_used[i] = depth_used[j] = true;
    pairs.emplace_back(i, j);
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

// joint_states.csv: a header naming the columns, then one row per state.
struct JointColumns {
  int timestamp = -1;
  std::vector<int> q, qd, tau;
  int gripper = -1;
};

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    const std::size_t a = field.find_first_not_of(" \t");
    const std::size_t b = field.find_last_not_of(" \t");
    fields.push_back(a == std::string::npos ? std::string() : field.substr(a, b - a + 1));
  }
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

std::vector<RecordedJointState> ReadJointStates(const fs::path& path, int* num_joints) {
  const std::vector<std::string> lines = ReadLines(path);
  std::size_t i = 0;
  while (i < lines.size() && IsBlankOrComment(lines[i])) ++i;
  if (i == lines.size()) throw RecordingError(path.string() + ": no header line");
  // (header) -> columns: timestamp_s, q<k>_rad, qd<k>_radps, tau<k>_nm (k = 1..N), gripper_width_m
  const std::vector<std::string> header = SplitCsv(lines[i]);
  std::map<int, int> q, qd, tau;
  JointColumns columns;
  for (std::size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    const int column = static_cast<int>(c);
    auto indexed = [&](const std::string& prefix, const std::string& suffix, std::map<int, int>* into) {
      if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
        return false;
      }
      const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
      if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 3 || digits[0] == '0') {
        return false;
      }
      if (!into->emplace(std::stoi(digits), column).second) FailLine(path, i, "duplicate column " + Quote(name));
      return true;
    };
    if (name == "timestamp_s") {
      if (columns.timestamp >= 0) FailLine(path, i, "duplicate column 'timestamp_s'");
      columns.timestamp = column;
    } else if (name == "gripper_width_m") {
      if (columns.gripper >= 0) FailLine(path, i, "duplicate column 'gripper_width_m'");
      columns.gripper = column;
    } else if (!indexed("q", "_rad", &q) && !indexed("qd", "_radps", &qd) && !indexed("tau", "_nm", &tau)) {
      FailLine(path, i, "unknown column " + Quote(name) +
                            " (known: timestamp_s, q<i>_rad, qd<i>_radps, tau<i>_nm with i = 1..N, gripper_width_m)");
    }
  }
  if (columns.timestamp < 0) FailLine(path, i, "missing column 'timestamp_s'");
  if (q.empty()) FailLine(path, i, "missing columns q1_rad, q2_rad, ...");
  const int n = static_cast<int>(q.size());
  auto contiguous = [&](const std::map<int, int>& m, const char* prefix, const char* suffix, std::vector<int>* out) {
    if (m.empty()) return;
    for (int k = 1; k <= n; ++k) {
      const auto it = m.find(k);
      if (it == m.end() || static_cast<int>(m.size()) != n) {
        FailLine(path, i, std::string("columns ") + prefix + "<i>" + suffix + " must be i = 1.." + std::to_string(n) +
                              " like the q<i>_rad columns");
      }
      out->push_back(it->second);
    }
  };
  contiguous(q, "q", "_rad", &columns.q);
  contiguous(qd, "qd", "_radps", &columns.qd);
  contiguous(tau, "tau", "_nm", &columns.tau);
  *num_joints = n;

  std::vector<RecordedJointState> states;
  for (++i; i < lines.size(); ++i) {
    if (IsBlankOrComment(lines[i])) continue;
    const std::vector<std::string> fields = SplitCsv(lines[i]);
    if (fields.size() != header.size()) {
      FailLine(path, i, "expected " + std::to_string(header.size()) + " fields like the header, got " +
                            std::to_string(fields.size()));
    }
    auto number = [&](int column) {
      const std::optional<double> v = ParseDouble(fields[static_cast<std::size_t>(column)]);
      if (!v) {
        FailLine(path, i, "column " + Quote(header[static_cast<std::size_t>(column)]) + ": expected a finite number, got " +
                              Quote(fields[static_cast<std::size_t>(column)]));
      }
      return *v;
    };
    RecordedJointState s;
    s.state.timestamp_s = number(columns.timestamp);
    s.state.q.resize(n);
    s.state.qd = Eigen::VectorXd::Zero(n);
    s.state.tau = Eigen::VectorXd::Zero(n);
    for (int k = 0; k < n; ++k) {
      s.state.q[k] = number(columns.q[static_cast<std::size_t>(k)]);
      if (!columns.qd.empty()) s.state.qd[k] = number(columns.qd[static_cast<std::size_t>(k)]);
      if (!columns.tau.empty()) s.state.tau[k] = number(columns.tau[static_cast<std::size_t>(k)]);
    }
    if (columns.gripper >= 0 && !fields[static_cast<std::size_t>(columns.gripper)].empty()) {
      s.gripper_width_m = number(columns.gripper);
    }
    if (!states.empty() && s.state.timestamp_s <= states.back().state.timestamp_s) {
      FailLine(path, i, "timestamp_s " + fields[static_cast<std::size_t>(columns.timestamp)] +
                            " does not increase over the previous row's");
    }
    states.push_back(std::move(s));
  }
  return states;
}

std::ofstream OpenForWriting(const fs::path& path) {
  std::ofstream out(path, std::ios::out | std::ios::trunc);
  if (!out) throw RecordingError(path.string() + ": cannot open for writing");
  return out;
}

void CheckWritten(std::ostream& out, const fs::path& path) {
  out.flush();
  if (!out) throw RecordingError(path.string() + ": write failed");
}

void WriteListHeader(std::ostream& out, const char* what, const std::string& source, const char* columns) {
  out << "# " << what << "\n# file: '" << (source.empty() ? "vfas" : source) << "'\n# " << columns << "\n";
}

// A TUM trajectory line: "timestamp tx ty tz qx qy qz qw" (17 significant digits).
void WritePoseLine(std::ostream& out, const std::string& stamp, const Eigen::Isometry3d& T) {
  const TumPose p = EncodePose(T);
  out << stamp << " " << Format17(p.t.x()) << " " << Format17(p.t.y()) << " " << Format17(p.t.z()) << " "
      << Format17(p.q.x()) << " " << Format17(p.q.y()) << " " << Format17(p.q.z()) << " " << Format17(p.q.w()) << "\n";
}

}  // namespace

// ---- camera ----

void RecordingCamera::Validate() const {
  intrinsics.Validate();
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw std::invalid_argument("RecordingCamera: depth_scale must be a positive number of units per metre, got " +
                                Format17(depth_scale));
  }
  if (!distortion.empty() && distortion.size() != 4 && distortion.size() != 5 && distortion.size() != 8) {
    throw std::invalid_argument("RecordingCamera: distortion takes 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                                std::to_string(distortion.size()));
  }
  for (double d : distortion) {
    if (!std::isfinite(d)) throw std::invalid_argument("RecordingCamera: distortion coefficients must be finite");
  }
  if (poses_file.empty()) throw std::invalid_argument("RecordingCamera: poses_file must not be empty");
}

RecordingCamera ReadRecordingCamera(const fs::path& camera_yaml) {
  const CameraYaml yaml(camera_yaml);
  std::error_code error;
  if (!fs::is_regular_file(camera_yaml, error)) throw RecordingError(camera_yaml.string() + ": no such file");
  YAML::Node root;
  try {
    root = YAML::LoadFile(camera_yaml.string());
  } catch (const YAML::ParserException& e) {
    yaml.Fail(e.mark, "", "malformed YAML: " + e.msg);
  } catch (const YAML::BadFile&) {
    throw RecordingError(camera_yaml.string() + ": cannot open");
  }
  if (!root.IsMap()) yaml.Fail(root.Mark(), "", "expected a map of camera parameters");
  const auto entries = yaml.Map(root, "", {"width", "height", "fx", "fy", "cx", "cy", "depth_scale", "distortion",
                                           "T_base_camera", "poses"});
  auto required = [&](const char* key) -> const YAML::Node& {
    const YAML::Node* node = Find(entries, key);
    if (!node) yaml.Fail(root.Mark(), "", std::string("missing key '") + key + "'");
    return *node;
  };
  RecordingCamera camera;
  core::CameraIntrinsics& k = camera.intrinsics;
  k.width = yaml.Integer(required("width"), "width", 1, 16384);
  k.height = yaml.Integer(required("height"), "height", 1, 16384);
  auto positive = [&](const char* key) {
    const YAML::Node& node = required(key);
    const double v = yaml.Number(node, key);
    if (v <= 0.0) yaml.Fail(node.Mark(), key, Format17(v) + " must be positive");
    return v;
  };
  k.fx = positive("fx");
  k.fy = positive("fy");
  k.cx = yaml.Number(required("cx"), "cx");
  k.cy = yaml.Number(required("cy"), "cy");
  camera.depth_scale = positive("depth_scale");
  if (const YAML::Node* node = Find(entries, "distortion")) {
    camera.distortion = yaml.Numbers(*node, "distortion", 4, 8);
    if (camera.distortion.size() == 6 || camera.distortion.size() == 7) {
      yaml.Fail(node->Mark(), "distortion", "expected 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]])");
    }
  }
  if (const YAML::Node* node = Find(entries, "T_base_camera")) {
    const auto pose = yaml.Map(*node, "T_base_camera", {"xyz", "quat_xyzw"});
    const YAML::Node* xyz = Find(pose, "xyz");
    const YAML::Node* quat = Find(pose, "quat_xyzw");
    if (!xyz || !quat) yaml.Fail(node->Mark(), "T_base_camera", "expected both 'xyz' (m) and 'quat_xyzw'");
    const std::vector<double> t = yaml.Numbers(*xyz, "T_base_camera.xyz", 3, 3);
    const std::vector<double> q = yaml.Numbers(*quat, "T_base_camera.quat_xyzw", 4, 4);
    TumPose p;
    p.t = {t[0], t[1], t[2]};
    p.q = Eigen::Quaterniond(q[3], q[0], q[1], q[2]);
    if (std::abs(p.q.norm() - 1.0) > 1e-3) {
      yaml.Fail(quat->Mark(), "T_base_camera.quat_xyzw", "has norm " + Format17(p.q.norm()) + ", expected 1");
    }
    camera.T_base_camera = DecodePose(p);
  }
  if (const YAML::Node* node = Find(entries, "poses")) {
    if (!node->IsScalar() || node->Scalar().empty()) yaml.Fail(node->Mark(), "poses", "expected a file name");
    camera.poses_file = node->Scalar();
  }
  try {
    camera.Validate();
  } catch (const std::invalid_argument& e) {
    yaml.Fail(root.Mark(), "", e.what());
  }
  return camera;
}

void WriteRecordingCamera(const RecordingCamera& camera, const fs::path& camera_yaml) {
  camera.Validate();
  std::ofstream out = OpenForWriting(camera_yaml);
  const core::CameraIntrinsics& k = camera.intrinsics;
  out << "# vfas recording: the camera of rgb/ and depth/ (docs/hardware.md)\n"
      << "width: " << k.width << "\nheight: " << k.height << "\n"
      << "fx: " << Format17(k.fx) << "  # pixels\nfy: " << Format17(k.fy) << "\n"
      << "cx: " << Format17(k.cx) << "\ncy: " << Format17(k.cy) << "\n"
      << "depth_scale: " << Format17(camera.depth_scale) << "  # depth PNG units per metre\n";
  if (!camera.distortion.empty()) {
    out << "distortion: [";
    for (std::size_t i = 0; i < camera.distortion.size(); ++i) out << (i ? ", " : "") << Format17(camera.distortion[i]);
    out << "]  # k1, k2, p1, p2[, k3...] (OpenCV)\n";
  }
  if (camera.T_base_camera) {
    const TumPose p = EncodePose(*camera.T_base_camera);
    out << "T_base_camera:  # fixed camera pose in the robot base frame\n"
        << "  xyz: [" << Format17(p.t.x()) << ", " << Format17(p.t.y()) << ", " << Format17(p.t.z()) << "]\n"
        << "  quat_xyzw: [" << Format17(p.q.x()) << ", " << Format17(p.q.y()) << ", " << Format17(p.q.z()) << ", "
        << Format17(p.q.w()) << "]\n";
  }
  if (camera.poses_file != kCameraPosesFile) out << "poses: " << camera.poses_file << "\n";
  CheckWritten(out, camera_yaml);
}

// ---- conversions ----

TumPose EncodePose(const Eigen::Isometry3d& T) {
  TumPose p;
  p.t = T.translation();
  p.q = Eigen::Quaterniond(Eigen::Matrix3d(T.linear()));
  if (p.q.w() < 0.0) p.q.coeffs() = -p.q.coeffs();
  return p;
}

Eigen::Isometry3d DecodePose(const TumPose& pose) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = pose.q.normalized().toRotationMatrix();
  T.translation() = pose.t;
  return T;
}

std::string FormatTimestamp(double t_s) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.6f", t_s);
  return buffer;
}

Eigen::Isometry3d QuantizePose(const Eigen::Isometry3d& T) {
  return DecodePose(EncodePose(T));  // the 17-digit text of the recording reads back exactly
}

double QuantizeTimestamp(double t_s) { return std::strtod(FormatTimestamp(t_s).c_str(), nullptr); }

cv::Mat DepthToUnits(const cv::Mat& depth_m, double depth_scale, std::int64_t* out_of_range) {
  if (depth_m.type() != CV_32FC1) throw std::invalid_argument("DepthToUnits: depth must be CV_32FC1 metres");
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw std::invalid_argument("DepthToUnits: depth_scale must be positive, got " + Format17(depth_scale));
  }
  cv::Mat units(depth_m.size(), CV_16UC1);
  std::int64_t lost = 0;
  for (int v = 0; v < depth_m.rows; ++v) {
    const float* in = depth_m.ptr<float>(v);
    std::uint16_t* out = units.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth_m.cols; ++u) {
      const float z = in[u];
      out[u] = 0;
      if (!(std::isfinite(z) && z > 0.f)) continue;
      const double value = std::round(static_cast<double>(z) * depth_scale);
      if (value < 1.0 || value > 65535.0) {
        ++lost;
        continue;
      }
      out[u] = static_cast<std::uint16_t>(value);
    }
  }
  if (out_of_range) *out_of_range += lost;
  return units;
}

cv::Mat DepthFromUnits(const cv::Mat& depth_units, double depth_scale) {
  if (depth_units.type() != CV_16UC1) throw std::invalid_argument("DepthFromUnits: depth units must be CV_16UC1");
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw std::invalid_argument("DepthFromUnits: depth_scale must be positive, got " + Format17(depth_scale));
  }
  cv::Mat depth_m(depth_units.size(), CV_32FC1);
  for (int v = 0; v < depth_units.rows; ++v) {
    const std::uint16_t* in = depth_units.ptr<std::uint16_t>(v);
    float* out = depth_m.ptr<float>(v);
    for (int u = 0; u < depth_units.cols; ++u) {
      out[u] = in[u] == 0 ? 0.f : static_cast<float>(static_cast<double>(in[u]) / depth_scale);
    }
  }
  return depth_m;
}

core::RgbdFrame QuantizeFrame(const core::RgbdFrame& frame, double depth_scale) {
  core::RgbdFrame q;
  q.color = frame.color.clone();
  q.depth = DepthFromUnits(DepthToUnits(frame.depth, depth_scale), depth_scale);
  q.intrinsics = frame.intrinsics;
  q.T_base_camera = QuantizePose(frame.T_base_camera);
  q.timestamp_s = QuantizeTimestamp(frame.timestamp_s);
  return q;
}

// ---- writer ----

void RecordingWriterConfig::Validate() const {
  if (!(std::isfinite(depth_scale) && depth_scale > 0.0)) {
    throw std::invalid_argument("RecordingWriterConfig: depth_scale must be positive, got " + Format17(depth_scale));
  }
  RecordingCamera camera;
  camera.intrinsics = core::CameraIntrinsics{1, 1, 1.0, 1.0, 0.0, 0.0};
  camera.distortion = distortion;
  try {
    camera.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("RecordingWriterConfig: ") + e.what());
  }
}

RecordingWriter::RecordingWriter(const fs::path& dir, const core::CameraIntrinsics& intrinsics,
                                 const RecordingWriterConfig& config)
    : dir_(dir), intrinsics_(intrinsics), config_(config) {
  intrinsics_.Validate();
  config_.Validate();
  std::error_code error;
  if (fs::exists(dir_ / kRgbListFile, error)) {
    throw RecordingError(dir_.string() + ": already holds a recording (" + kRgbListFile + "); choose another folder");
  }
  fs::create_directories(dir_ / "rgb", error);
  if (!error) fs::create_directories(dir_ / "depth", error);
  if (error) throw RecordingError(dir_.string() + ": cannot create the recording folder: " + error.message());

  RecordingCamera camera;
  camera.intrinsics = intrinsics_;
  camera.depth_scale = config_.depth_scale;
  camera.distortion = config_.distortion;
  camera.T_base_camera = config_.fixed_T_base_camera;
  WriteRecordingCamera(camera, dir_ / kCameraFile);

  rgb_list_ = OpenForWriting(dir_ / kRgbListFile);
  WriteListHeader(rgb_list_, "color images", config_.source, "timestamp filename");
  depth_list_ = OpenForWriting(dir_ / kDepthListFile);
  WriteListHeader(depth_list_, "depth maps", config_.source, "timestamp filename");
  if (!config_.fixed_T_base_camera) {
    poses_ = OpenForWriting(dir_ / kCameraPosesFile);
    WriteListHeader(poses_, "camera poses T_base_camera (camera optical frame in the robot base frame)",
                    config_.source, "timestamp tx ty tz qx qy qz qw");
  }
  CheckWritten(rgb_list_, dir_ / kRgbListFile);
  CheckWritten(depth_list_, dir_ / kDepthListFile);
}

void RecordingWriter::WriteFrame(const core::RgbdFrame& frame) {
  const core::CameraIntrinsics& k = frame.intrinsics;
  if (k.width != intrinsics_.width || k.height != intrinsics_.height || k.fx != intrinsics_.fx ||
      k.fy != intrinsics_.fy || k.cx != intrinsics_.cx || k.cy != intrinsics_.cy) {
    throw std::invalid_argument("RecordingWriter: the frame's intrinsics differ from the recording's");
  }
  const cv::Size size(k.width, k.height);
  if (frame.color.type() != CV_8UC3 || frame.color.size() != size) {
    throw std::invalid_argument("RecordingWriter: colour must be CV_8UC3 RGB of " + std::to_string(k.width) + " x " +
                                std::to_string(k.height));
  }
  if (frame.depth.type() != CV_32FC1 || frame.depth.size() != size) {
    throw std::invalid_argument("RecordingWriter: depth must be CV_32FC1 metres of " + std::to_string(k.width) + " x " +
                                std::to_string(k.height));
  }
  if (!std::isfinite(frame.timestamp_s)) throw std::invalid_argument("RecordingWriter: frame timestamp is not finite");
  const double t_s = QuantizeTimestamp(frame.timestamp_s);
  if (frames_ > 0 && t_s <= last_frame_t_s_) {
    throw std::invalid_argument("RecordingWriter: frame timestamp " + FormatTimestamp(frame.timestamp_s) +
                                " does not increase over the last frame's " + FormatTimestamp(last_frame_t_s_));
  }
  if (!frame.T_base_camera.matrix().allFinite()) {
    throw std::invalid_argument("RecordingWriter: frame T_base_camera is not finite");
  }
  if (config_.fixed_T_base_camera &&
      (frame.T_base_camera.matrix() - config_.fixed_T_base_camera->matrix()).cwiseAbs().maxCoeff() > 1e-9) {
    throw std::invalid_argument("RecordingWriter: the frame's T_base_camera differs from the fixed camera pose; "
                                "record per-frame poses (no fixed_T_base_camera) for a moving camera");
  }
  const std::string stamp = FormatTimestamp(frame.timestamp_s);
  const std::string rgb_name = "rgb/" + stamp + ".png";
  const std::string depth_name = "depth/" + stamp + ".png";
  cv::Mat bgr;
  cv::cvtColor(frame.color, bgr, cv::COLOR_RGB2BGR);
  if (!cv::imwrite((dir_ / rgb_name).string(), bgr)) throw RecordingError((dir_ / rgb_name).string() + ": write failed");
  const cv::Mat units = DepthToUnits(frame.depth, config_.depth_scale, &depth_out_of_range_);
  if (!cv::imwrite((dir_ / depth_name).string(), units)) {
    throw RecordingError((dir_ / depth_name).string() + ": write failed");
  }
  rgb_list_ << stamp << " " << rgb_name << "\n";
  depth_list_ << stamp << " " << depth_name << "\n";
  CheckWritten(rgb_list_, dir_ / kRgbListFile);
  CheckWritten(depth_list_, dir_ / kDepthListFile);
  if (!config_.fixed_T_base_camera) {
    WritePoseLine(poses_, stamp, frame.T_base_camera);
    CheckWritten(poses_, dir_ / kCameraPosesFile);
  }
  if (joints_.is_open()) CheckWritten(joints_, dir_ / kJointStatesFile);
  last_frame_t_s_ = t_s;
  ++frames_;
}

void RecordingWriter::WriteJointState(const core::JointState& state, std::optional<double> gripper_width_m) {
  const int n = static_cast<int>(state.q.size());
  if (n == 0) throw std::invalid_argument("RecordingWriter: joint state without positions");
  if (!state.q.allFinite() || !state.qd.allFinite() || !state.tau.allFinite() || !std::isfinite(state.timestamp_s) ||
      (gripper_width_m && !std::isfinite(*gripper_width_m))) {
    throw std::invalid_argument("RecordingWriter: joint state has non-finite values");
  }
  const bool has_qd = state.qd.size() > 0;
  const bool has_tau = state.tau.size() > 0;
  if ((has_qd && state.qd.size() != n) || (has_tau && state.tau.size() != n)) {
    throw std::invalid_argument("RecordingWriter: joint state q, qd and tau sizes differ");
  }
  const double t_s = QuantizeTimestamp(state.timestamp_s);
  if (num_joints_ < 0) {
    joints_ = OpenForWriting(dir_ / kJointStatesFile);
    joints_ << "timestamp_s";
    for (int k = 1; k <= n; ++k) joints_ << ",q" << k << "_rad";
    if (has_qd) for (int k = 1; k <= n; ++k) joints_ << ",qd" << k << "_radps";
    if (has_tau) for (int k = 1; k <= n; ++k) joints_ << ",tau" << k << "_nm";
    joints_ << ",gripper_width_m\n";
    num_joints_ = n;
    has_qd_ = has_qd;
    has_tau_ = has_tau;
  } else {
    if (n != num_joints_ || has_qd != has_qd_ || has_tau != has_tau_) {
      throw std::invalid_argument("RecordingWriter: joint state has " + std::to_string(n) +
                                  " joints or other columns than the first row (" + std::to_string(num_joints_) + ")");
    }
    if (t_s <= last_joint_t_s_) {
      throw std::invalid_argument("RecordingWriter: joint state timestamp " + FormatTimestamp(state.timestamp_s) +
                                  " does not increase over the last one's " + FormatTimestamp(last_joint_t_s_));
    }
  }
  joints_ << FormatTimestamp(state.timestamp_s);
  for (int k = 0; k < n; ++k) joints_ << "," << Format17(state.q[k]);
  if (has_qd) for (int k = 0; k < n; ++k) joints_ << "," << Format17(state.qd[k]);
  if (has_tau) for (int k = 0; k < n; ++k) joints_ << "," << Format17(state.tau[k]);
  joints_ << "," << (gripper_width_m ? Format17(*gripper_width_m) : std::string()) << "\n";
  if (!joints_) throw RecordingError((dir_ / kJointStatesFile).string() + ": write failed");
  last_joint_t_s_ = t_s;
  ++joint_states_;
}

void RecordingWriter::WriteTrackerSeed(double timestamp_s, const Eigen::Isometry3d& T_base_seed) {
  if (!std::isfinite(timestamp_s)) throw std::invalid_argument("RecordingWriter: tracker seed timestamp is not finite");
  const Eigen::Matrix3d R = T_base_seed.linear();
  if (!T_base_seed.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-6 ||
      R.determinant() < 0.0) {
    throw std::invalid_argument("RecordingWriter: tracker seed is not a finite rigid pose");
  }
  const double t_s = QuantizeTimestamp(timestamp_s);
  if (!seeds_.is_open()) {
    seeds_ = OpenForWriting(dir_ / kTrackerSeedsFile);
    WriteListHeader(seeds_, "tracker seeds T_base_seed (the seed given to VfasTracker::Step with the frame)",
                    config_.source, "timestamp tx ty tz qx qy qz qw");
  } else if (t_s <= last_seed_t_s_) {
    throw std::invalid_argument("RecordingWriter: tracker seed timestamp " + FormatTimestamp(timestamp_s) +
                                " does not increase over the last one's " + FormatTimestamp(last_seed_t_s_));
  }
  WritePoseLine(seeds_, FormatTimestamp(timestamp_s), T_base_seed);
  CheckWritten(seeds_, dir_ / kTrackerSeedsFile);
  last_seed_t_s_ = t_s;
}

// ---- reader ----

void RecordingReaderConfig::Validate() const {
  if (!(std::isfinite(max_association_difference_s) && max_association_difference_s >= 0.0)) {
    throw std::invalid_argument("RecordingReaderConfig: max_association_difference_s must be >= 0, got " +
                                Format17(max_association_difference_s));
  }
  if (!(std::isfinite(max_pose_interpolation_gap_s) && max_pose_interpolation_gap_s >= 0.0)) {
    throw std::invalid_argument("RecordingReaderConfig: max_pose_interpolation_gap_s must be >= 0, got " +
                                Format17(max_pose_interpolation_gap_s));
  }
}

RecordingReader::RecordingReader(const fs::path& dir, const RecordingReaderConfig& config)
    : dir_(dir), config_(config) {
  config_.Validate();
  std::error_code error;
  if (!fs::is_directory(dir_, error)) throw RecordingError(dir_.string() + ": no such recording folder");
  camera_ = ReadRecordingCamera(dir_ / kCameraFile);

  const std::vector<ListedImage> rgb = ReadImageList(dir_, kRgbListFile);
  const std::vector<ListedImage> depth = ReadImageList(dir_, kDepthListFile);
  stats_.rgb_images = static_cast<int>(rgb.size());
  stats_.depth_images = static_cast<int>(depth.size());

  // poses: the named file, else camera_poses.txt when present, else the fixed pose or the origin
  std::vector<PoseSample> poses;
  const fs::path poses_path = dir_ / camera_.poses_file;
  const bool poses_named = camera_.poses_file != kCameraPosesFile;
  if (fs::exists(poses_path, error)) {
    if (camera_.T_base_camera) {
      throw RecordingError((dir_ / kCameraFile).string() + ": T_base_camera (a fixed camera) and the poses file " +
                           Quote(poses_path.string()) + " are both given; keep one");
    }
    poses = ReadPoses(poses_path);
    if (poses.empty()) throw RecordingError(poses_path.string() + ": no poses");
    stats_.has_poses = true;
  } else if (poses_named) {
    throw RecordingError(poses_path.string() + ": no such file (named by " + (dir_ / kCameraFile).string() +
                         " key 'poses')");
  }
  const Eigen::Isometry3d fixed = camera_.T_base_camera.value_or(Eigen::Isometry3d::Identity());

  const auto pairs = Associate(rgb, depth, config_.max_association_difference_s);
  stats_.unpaired_rgb = stats_.rgb_images - static_cast<int>(pairs.size());
  stats_.unpaired_depth = stats_.depth_images - static_cast<int>(pairs.size());
  for (const auto& [i, j] : pairs) {
    RecordedFrame frame;
    frame.timestamp_s = rgb[i].t_s;
    frame.depth_timestamp_s = depth[j].t_s;
    frame.rgb_path = rgb[i].path;
    frame.depth_path = depth[j].path;
    if (stats_.has_poses) {
      const std::optional<Eigen::Isometry3d> T = PoseAt(poses, frame.timestamp_s, config_);
      if (!T) {
        ++stats_.frames_without_pose;
        continue;
      }
      frame.T_base_camera = *T;
    } else {
      frame.T_base_camera = fixed;
    }
    frames_.push_back(std::move(frame));
  }
  if (frames_.empty()) {
    std::ostringstream s;
    s << dir_.string() << ": no usable frame (" << stats_.rgb_images << " colour and " << stats_.depth_images
      << " depth images, " << pairs.size() << " paired within " << config_.max_association_difference_s << " s, "
      << stats_.frames_without_pose << " without a pose)";
    throw RecordingError(s.str());
  }

  if (fs::exists(dir_ / kJointStatesFile, error)) {
    joint_states_ = ReadJointStates(dir_ / kJointStatesFile, &num_joints_);
  }
  if (fs::exists(dir_ / kTrackerSeedsFile, error)) {
    for (const PoseSample& sample : ReadPoses(dir_ / kTrackerSeedsFile)) tracker_seeds_.emplace_back(sample.t_s, sample.pose);
  }

  bool distorted = false;
  for (double d : camera_.distortion) distorted = distorted || d != 0.0;
  if (distorted) {
    const core::CameraIntrinsics& k = camera_.intrinsics;
    const cv::Matx33d K(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
    cv::initUndistortRectifyMap(K, camera_.distortion, cv::noArray(), K, cv::Size(k.width, k.height), CV_32FC1,
                                undistort_map_x_, undistort_map_y_);
  }
}

core::RgbdFrame RecordingReader::ReadFrame(int index) const {
  if (index < 0 || index >= num_frames()) {
    throw std::out_of_range("RecordingReader: frame " + std::to_string(index) + " of " + std::to_string(num_frames()));
  }
  const RecordedFrame& info = frames_[static_cast<std::size_t>(index)];
  const core::CameraIntrinsics& k = camera_.intrinsics;
  const cv::Size size(k.width, k.height);
  auto check_size = [&](const cv::Mat& image, const fs::path& path) {
    if (image.size() != size) {
      throw RecordingError(path.string() + ": image is " + std::to_string(image.cols) + " x " +
                           std::to_string(image.rows) + ", " + (dir_ / kCameraFile).string() + " says " +
                           std::to_string(k.width) + " x " + std::to_string(k.height));
    }
  };
  core::RgbdFrame frame;
  const cv::Mat color = cv::imread(info.rgb_path.string(), cv::IMREAD_UNCHANGED);
  if (color.empty()) throw RecordingError(info.rgb_path.string() + ": cannot read the image");
  if (color.depth() != CV_8U) throw RecordingError(info.rgb_path.string() + ": colour images must be 8-bit");
  check_size(color, info.rgb_path);
  switch (color.channels()) {
    case 1: cv::cvtColor(color, frame.color, cv::COLOR_GRAY2RGB); break;
    case 3: cv::cvtColor(color, frame.color, cv::COLOR_BGR2RGB); break;
    case 4: cv::cvtColor(color, frame.color, cv::COLOR_BGRA2RGB); break;
    default:
      throw RecordingError(info.rgb_path.string() + ": colour images need 1, 3 or 4 channels, got " +
                           std::to_string(color.channels()));
  }
  const cv::Mat units = cv::imread(info.depth_path.string(), cv::IMREAD_UNCHANGED);
  if (units.empty()) throw RecordingError(info.depth_path.string() + ": cannot read the image");
  if (units.type() != CV_16UC1) {
    throw RecordingError(info.depth_path.string() + ": depth images must be 16-bit with one channel");
  }
  check_size(units, info.depth_path);
  if (undistort_map_x_.empty()) {
    frame.depth = DepthFromUnits(units, camera_.depth_scale);
  } else {
    cv::Mat undistorted_color, undistorted_units;
    cv::remap(frame.color, undistorted_color, undistort_map_x_, undistort_map_y_, cv::INTER_LINEAR,
              cv::BORDER_CONSTANT);
    // nearest neighbour: depth must not blend across edges
    cv::remap(units, undistorted_units, undistort_map_x_, undistort_map_y_, cv::INTER_NEAREST, cv::BORDER_CONSTANT);
    frame.color = undistorted_color;
    frame.depth = DepthFromUnits(undistorted_units, camera_.depth_scale);
  }
  frame.intrinsics = k;
  frame.T_base_camera = info.T_base_camera;
  frame.timestamp_s = info.timestamp_s;
  return frame;
}

std::optional<Eigen::Isometry3d> RecordingReader::TrackerSeedAt(double t_s) const {
  const double t = QuantizeTimestamp(t_s);
  const auto it = std::lower_bound(tracker_seeds_.begin(), tracker_seeds_.end(), t,
                                   [](const std::pair<double, TumPose>& s, double x) { return s.first < x; });
  if (it == tracker_seeds_.end() || it->first != t) return std::nullopt;
  return DecodePose(it->second);
}

std::optional<RecordedJointState> RecordingReader::JointStateAt(double t_s) const {
  if (joint_states_.empty()) return std::nullopt;
  const auto after = std::lower_bound(joint_states_.begin(), joint_states_.end(), t_s,
                                      [](const RecordedJointState& s, double t) { return s.state.timestamp_s < t; });
  if (after == joint_states_.begin()) return *after;
  if (after == joint_states_.end()) return joint_states_.back();
  if (after->state.timestamp_s == t_s) return *after;
  const RecordedJointState& a = *(after - 1);
  const RecordedJointState& b = *after;
  const double s = (t_s - a.state.timestamp_s) / (b.state.timestamp_s - a.state.timestamp_s);
  RecordedJointState r;
  r.state.timestamp_s = t_s;
  r.state.q = (1.0 - s) * a.state.q + s * b.state.q;
  r.state.qd = (1.0 - s) * a.state.qd + s * b.state.qd;
  r.state.tau = (1.0 - s) * a.state.tau + s * b.state.tau;
  if (a.gripper_width_m && b.gripper_width_m) {
    r.gripper_width_m = (1.0 - s) * *a.gripper_width_m + s * *b.gripper_width_m;
  } else {
    r.gripper_width_m = s < 0.5 ? (a.gripper_width_m ? a.gripper_width_m : b.gripper_width_m)
                                : (b.gripper_width_m ? b.gripper_width_m : a.gripper_width_m);
  }
  return r;
}

}  // namespace vfas::hw
