#include "planner/collision_world.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

namespace vfas::planner {

namespace {

using Aabb = Eigen::AlignedBox3d;

// A robot capsule resolved against the chain.
struct RobotPart {
  int link = 0;                   // index into Kinematics::link_names()
  Eigen::Vector3d c0, c1;         // sphere centres, link frame
  double radius = 0.0;
  RobotRegion region = RobotRegion::kBody;
  bool static_exempt = false;     // not checked against static boxes
  Eigen::Isometry3d T_link_capsule = Eigen::Isometry3d::Identity();  // FCL capsule frame: z along the axis
  fcl::Capsuled fcl_margin{1.0, 0.0};  // radius + margin_m, for the scene and object boxes
  fcl::Capsuled fcl_bare{1.0, 0.0};    // radius, for distances and the target
};

// A box of the scene or an object, with what the narrow phase needs.
struct EnvBox {
  int id = 0;
  Eigen::Isometry3d T_base_box = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R_box_base = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  Aabb aabb;
  fcl::Boxd fcl_box{1.0, 1.0, 1.0};
};

struct EnvCapsule {
  int id = 0;
  Eigen::Vector3d a, b;
  double radius = 0.0;
  Aabb aabb;
};

enum class Kind { kScene, kObject, kHuman, kSelf };

// the point of segment a–b nearest p
Eigen::Vector3d NearestOnSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double n = ab.squaredNorm();
  const double t = n > 0.0 ? std::clamp((p - a).dot(ab) / n, 0.0, 1.0) : 0.0;
  return a + t * ab;
}

// unit direction from `from` to `to`; zero when they coincide
Eigen::Vector3d UnitFromTo(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  const Eigen::Vector3d d = to - from;
  const double n = d.norm();
  return n > 1e-9 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::Zero();
}

// ClearanceReport::away_base for a capsule centred at c and a box
Eigen::Vector3d AwayFromBox(const EnvBox& box, const Eigen::Vector3d& c) {
  const Eigen::Vector3d local = box.R_box_base * (c - box.T_base_box.translation());
  const Eigen::Vector3d nearest = local.cwiseMax(-box.half).cwiseMin(box.half);
  if ((local - nearest).norm() > 1e-9) return UnitFromTo(box.T_base_box * nearest, c);
  return UnitFromTo(box.T_base_box.translation(), c);  // the centre inside: out from the box's centre
}

Aabb CapsuleAabb(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r) {
  return Aabb(a.cwiseMin(b).array() - r, a.cwiseMax(b).array() + r);
}

// The two boxes overlap once each is grown by `grow` / 2 (i.e. are within `grow`).
bool Near(const Aabb& x, const Aabb& y, double grow) {
  return (x.min().array() - grow <= y.max().array()).all() &&
         (y.min().array() <= x.max().array() + grow).all();
}

// Distance between two boxes' closest faces (0 when they overlap), a lower bound of the
// distance between what they bound.
double AabbGap(const Aabb& x, const Aabb& y) {
  const Eigen::Array3d gap = (x.min().array() - y.max().array()).max(y.min().array() - x.max().array());
  return gap.max(0.0).matrix().norm();
}

void CheckBox(const Box& box, const char* what) {
  CheckRigid(box.T_base_box, what);
  if (!box.size_m.allFinite() || (box.size_m.array() <= 0.0).any()) {
    std::ostringstream s;
    s << what << ": size must be positive and finite, got " << box.size_m.transpose();
    throw std::invalid_argument(s.str());
  }
}

void CheckCapsule(const Capsule& c, const char* what) {
  if (!c.p0_m.allFinite() || !c.p1_m.allFinite() || !(std::isfinite(c.radius_m) && c.radius_m > 0.0)) {
    std::ostringstream s;
    s << what << ": needs finite end points and a positive radius, got p0 (" << c.p0_m.transpose()
      << "), p1 (" << c.p1_m.transpose() << "), radius " << c.radius_m;
    throw std::invalid_argument(s.str());
  }
}

EnvBox MakeEnvBox(int id, const Box& box) {
  EnvBox e;
  e.id = id;
  e.T_base_box = box.T_base_box;
  e.R_box_base = box.T_base_box.linear().transpose();
  e.half = 0.5 * box.size_m;
  const Eigen::Vector3d extent = box.T_base_box.linear().cwiseAbs() * e.half;
  e.aabb = Aabb(box.T_base_box.translation() - extent, box.T_base_box.translation() + extent);
  e.fcl_box = fcl::Boxd(box.size_m);
  return e;
}

EnvCapsule MakeEnvCapsule(int id, const Capsule& c) {
  return {id, c.p0_m, c.p1_m, c.radius_m, CapsuleAabb(c.p0_m, c.p1_m, c.radius_m)};
}

// A rotation taking z onto `axis` (normalised).
Eigen::Matrix3d RotationZTo(const Eigen::Vector3d& axis) {
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis).toRotationMatrix();
}

}  // namespace

double SegmentSegmentDistanceSquared(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1,
                                     const Eigen::Vector3d& b0, const Eigen::Vector3d& b1) {
  // closest points a0 + s d1 and b0 + t d2 with s, t in [0, 1] (Ericson, Real-Time Collision
  // Detection, 5.1.9)
  constexpr double kEps = 1e-18;
  const Eigen::Vector3d d1 = a1 - a0;
  const Eigen::Vector3d d2 = b1 - b0;
  const Eigen::Vector3d r = a0 - b0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  double s = 0.0;
  double t = 0.0;
  if (a <= kEps && e <= kEps) return r.squaredNorm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > kEps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (a0 + s * d1 - (b0 + t * d2)).squaredNorm();
}

namespace {

// Surface distance between the capsules a0–a1 (radius ra) and b0–b1 (rb); negative when they
// overlap.
double CapsuleDistance(const Eigen::Vector3d& a0, const Eigen::Vector3d& a1, double ra, const Eigen::Vector3d& b0,
                       const Eigen::Vector3d& b1, double rb) {
  return std::sqrt(SegmentSegmentDistanceSquared(a0, a1, b0, b1)) - ra - rb;
}

}  // namespace

std::vector<RobotCapsule> PandaCapsules() {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  using R = RobotRegion;
  return {
      {"panda_link0", {-0.075, 0.0, 0.06}, x, 0.03, 0.06, R::kBody},
      {"panda_link1", {0.0, 0.0, -0.1915}, z, 0.283, 0.06, R::kBody},
      {"panda_link2", {0.0, 0.0, 0.0}, z, 0.12, 0.06, R::kBody},
      {"panda_link3", {0.0, 0.0, -0.145}, z, 0.15, 0.06, R::kBody},
      {"panda_link4", {0.0, 0.0, 0.0}, z, 0.12, 0.06, R::kBody},
      {"panda_link5", {0.0, 0.0, -0.26}, z, 0.10, 0.06, R::kBody},
      {"panda_link5", {0.0, 0.08, -0.13}, z, 0.14, 0.025, R::kBody},
      {"panda_link6", {0.0, 0.0, -0.03}, z, 0.08, 0.05, R::kBody},
      {"panda_link7", {0.0, 0.0, 0.01}, z, 0.14, 0.04, R::kBody},
      {"panda_link7", {0.06, 0.0, 0.082}, x, 0.01, 0.03, R::kBody},
      {"panda_hand", {0.0, 0.0, 0.04}, y, 0.1, 0.04, R::kPalm},
      {"panda_hand", {0.0, 0.0, 0.10}, y, 0.1, 0.02, R::kFingers},
      {"panda_hand", {-0.065, 0.0, 0.035}, z, 0.0, 0.032, R::kBody},  // wrist camera
      {"panda_hand", {0.0, 0.0, 0.0334}, y, 0.13, 0.025, R::kTargetPalm},
  };
}

std::vector<std::pair<std::string, std::string>> PandaAllowedSelfPairs() {
  return {
      // parent and child: their capsules always overlap at the joint
      {"panda_link0", "panda_link1"}, {"panda_link1", "panda_link2"}, {"panda_link2", "panda_link3"},
      {"panda_link3", "panda_link4"}, {"panda_link4", "panda_link5"}, {"panda_link5", "panda_link6"},
      {"panda_link6", "panda_link7"}, {"panda_link7", "panda_hand"},
      // across the short link2: the capsules of link1 and link3 overlap whenever the upper arm
      // is near horizontal (about a quarter of the joint box), where the real arm's joint
      // limits keep the links apart
      {"panda_link1", "panda_link3"},
      // across one joint with no reachable contact (none in 20000 uniform samples of the
      // joint box): skipped for speed
      {"panda_link0", "panda_link2"}, {"panda_link2", "panda_link4"}, {"panda_link3", "panda_link5"},
      {"panda_link4", "panda_link6"}, {"panda_link6", "panda_hand"},
  };
}

struct CollisionWorld::Scene {
  std::vector<RobotPart> parts;
  std::vector<std::pair<int, int>> self_pairs;  // indices into parts
  std::vector<EnvBox> static_boxes;
  std::vector<EnvBox> object_boxes;
  std::vector<EnvCapsule> object_capsules;
  std::vector<EnvCapsule> human;
  std::vector<Capsule> human_input;  // as given, for human_capsules()
};

struct CollisionWorld::Scratch {
  std::vector<Eigen::Isometry3d> links;
  std::vector<Eigen::Vector3d> a, b;  // placed sphere centres
  std::vector<Aabb> aabb;             // of the bare capsules
  fcl::CollisionRequestd collision_request;
  fcl::CollisionResultd collision_result;
  fcl::DistanceRequestd distance_request;
  fcl::DistanceResultd distance_result;
};

CollisionWorld::CollisionWorld(const Kinematics& kinematics, const CollisionWorldConfig& config)
    : kinematics_(kinematics), config_(config), scene_(std::make_unique<Scene>()),
      scratch_(std::make_unique<Scratch>()) {
  for (const auto& [name, value] : {std::pair<const char*, double>{"margin_m", config.margin_m},
                                    {"human_margin_m", config.human_margin_m},
                                    {"self_margin_m", config.self_margin_m}}) {
    if (!(std::isfinite(value) && value >= 0.0)) {
      throw std::invalid_argument(std::string("CollisionWorld: ") + name +
                                  " must be finite and >= 0, got " + std::to_string(value));
    }
  }
  if (!(std::isfinite(config.motion_step_m) && config.motion_step_m > 0.0)) {
    throw std::invalid_argument("CollisionWorld: motion_step_m must be positive and finite, got " +
                                std::to_string(config.motion_step_m));
  }
  // (capsule descriptions) -> parts fixed to chain links
  for (std::size_t k = 0; k < config.robot.size(); ++k) {
    const RobotCapsule& c = config.robot[k];
    const std::string what = "CollisionWorld: robot capsule " + std::to_string(k) + " (" + c.link + ")";
    RobotPart part;
    part.link = kinematics.LinkIndex(c.link);
    if (!(std::isfinite(c.radius_m) && c.radius_m > 0.0) || !(std::isfinite(c.length_m) && c.length_m >= 0.0) ||
        !c.center_m.allFinite() || !c.axis.allFinite() || c.axis.norm() < 1e-9) {
      throw std::invalid_argument(what + ": needs a positive radius, a length >= 0, a finite centre and a non-zero axis");
    }
    const Eigen::Vector3d axis = c.axis.normalized();
    part.c0 = c.center_m - 0.5 * c.length_m * axis;
    part.c1 = c.center_m + 0.5 * c.length_m * axis;
    part.radius = c.radius_m;
    part.region = c.region;
    part.static_exempt = std::find(config.static_exempt_links.begin(), config.static_exempt_links.end(),
                                   c.link) != config.static_exempt_links.end();
    part.T_link_capsule.linear() = RotationZTo(axis);
    part.T_link_capsule.translation() = c.center_m;
    part.fcl_margin = fcl::Capsuled(c.radius_m + config.margin_m, c.length_m);
    part.fcl_bare = fcl::Capsuled(c.radius_m, c.length_m);
    scene_->parts.push_back(part);
  }
  for (const std::string& link : config.static_exempt_links) kinematics.LinkIndex(link);
  // (allowed link pairs) -> the capsule pairs that are checked
  std::vector<std::pair<int, int>> allowed;
  for (const auto& [first, second] : config.allowed_self_pairs) {
    const int i = kinematics.LinkIndex(first);
    const int j = kinematics.LinkIndex(second);
    allowed.emplace_back(std::min(i, j), std::max(i, j));
  }
  const auto& parts = scene_->parts;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    for (std::size_t j = i + 1; j < parts.size(); ++j) {
      const int li = std::min(parts[i].link, parts[j].link);
      const int lj = std::max(parts[i].link, parts[j].link);
      if (li == lj || parts[i].region == RobotRegion::kTargetPalm ||
          parts[j].region == RobotRegion::kTargetPalm ||
          std::find(allowed.begin(), allowed.end(), std::pair{li, lj}) != allowed.end()) {
        continue;
      }
      scene_->self_pairs.emplace_back(static_cast<int>(i), static_cast<int>(j));
    }
  }
  // (chain geometry) -> per joint, how far any capsule surface beyond it can be from its axis:
  // the chain's offsets from the joint to the capsule's link plus the capsule's reach
  const int n = kinematics.num_joints();
  sweep_radius_m_ = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Isometry3d> zero_links;
  kinematics.LinkPoses(Eigen::VectorXd::Zero(n), &zero_links);
  const double max_margin = std::max({config.margin_m, config.human_margin_m, config.self_margin_m});
  const std::vector<int>& child_link = kinematics.joint_child_links();
  for (int j = 0; j < n; ++j) {
    for (const RobotPart& part : parts) {
      if (part.link < child_link[j]) continue;
      double reach = 0.0;  // chain length from joint j's frame (on its axis) to the part's link
      for (int l = child_link[j] + 1; l <= part.link; ++l) {
        reach += (zero_links[l - 1].inverse() * zero_links[l]).translation().norm();
      }
      reach += std::max(part.c0.norm(), part.c1.norm()) + part.radius + max_margin;
      sweep_radius_m_[j] = std::max(sweep_radius_m_[j], reach);
    }
  }
  // (capsules on links fixed to the tip) -> the tool's rigid body in the tip frame
  const int tip = static_cast<int>(kinematics.link_names().size()) - 1;
  const Eigen::Isometry3d T_tip_base = zero_links[tip].inverse();
  tool_first_link_ = n > 0 ? child_link[n - 1] : 0;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const RobotPart& part = parts[k];
    if (part.link < tool_first_link_) continue;
    if (part.region == RobotRegion::kTargetPalm) continue;
    const Eigen::Isometry3d T_tip_link = T_tip_base * zero_links[part.link];
    tool_capsules_.push_back({{T_tip_link * part.c0, T_tip_link * part.c1, part.radius},
                              T_tip_link * part.T_link_capsule,
                              static_cast<int>(k)});
  }
  scratch_->collision_request.num_max_contacts = 1;
  scratch_->collision_request.enable_contact = false;
}

template <typename Distance>
double CollisionWorld::ToolClearance(const Eigen::Isometry3d& T_base_tool, const char* what, double max_distance_m,
                                     Distance distance) const {
  CheckRigid(T_base_tool, what);
  double clearance = max_distance_m;
  for (const ToolCapsule& tool : tool_capsules_) {
    clearance = std::min(clearance,
                         distance(tool, T_base_tool * tool.capsule.p0_m, T_base_tool * tool.capsule.p1_m, clearance));
  }
  return std::max(0.0, clearance);
}

double CollisionWorld::ToolClearanceToHuman(const Eigen::Isometry3d& T_base_tool) const {
  return ToolClearance(T_base_tool, "CollisionWorld::ToolClearanceToHuman: T_base_tool",
                       std::numeric_limits<double>::infinity(),
                       [this](const ToolCapsule& tool, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double) {
                         const double r = tool.capsule.radius_m;
                         double d = std::numeric_limits<double>::infinity();
                         for (const EnvCapsule& h : scene_->human) d = std::min(d, CapsuleDistance(a, b, r, h.a, h.b, h.radius));
                         return d;
                       });
}

CollisionWorld::~CollisionWorld() = default;

int CollisionWorld::AddStaticBox(const Box& box) {
  CheckBox(box, "CollisionWorld::AddStaticBox");
  const int id = static_cast<int>(scene_->static_boxes.size());
  scene_->static_boxes.push_back(MakeEnvBox(id, box));
  return id;
}

void CollisionWorld::ClearStaticBoxes() { scene_->static_boxes.clear(); }

int CollisionWorld::num_static_boxes() const { return static_cast<int>(scene_->static_boxes.size()); }

void CollisionWorld::SetObject(int id, const Box& box) {
  CheckBox(box, "CollisionWorld::SetObject");
  RemoveObject(id);
  scene_->object_boxes.push_back(MakeEnvBox(id, box));
}

void CollisionWorld::SetObject(int id, const Capsule& capsule) {
  CheckCapsule(capsule, "CollisionWorld::SetObject");
  RemoveObject(id);
  scene_->object_capsules.push_back(MakeEnvCapsule(id, capsule));
}

void CollisionWorld::RemoveObject(int id) {
  std::erase_if(scene_->object_boxes, [id](const EnvBox& b) { return b.id == id; });
  std::erase_if(scene_->object_capsules, [id](const EnvCapsule& c) { return c.id == id; });
}

void CollisionWorld::SetHumanCapsules(std::span<const Capsule> capsules) {
  for (const Capsule& c : capsules) CheckCapsule(c, "CollisionWorld::SetHumanCapsules");
  scene_->human_input.assign(capsules.begin(), capsules.end());
  scene_->human.clear();
  for (std::size_t i = 0; i < capsules.size(); ++i) {
    scene_->human.push_back(MakeEnvCapsule(static_cast<int>(i), capsules[i]));
  }
}

std::span<const Capsule> CollisionWorld::human_capsules() const { return scene_->human_input; }

void CollisionWorld::PlaceRobot(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  Scratch& s = *scratch_;
  kinematics_.LinkPoses(q, &s.links);
  const auto& parts = scene_->parts;
  s.a.resize(parts.size());
  s.b.resize(parts.size());
  s.aabb.resize(parts.size());
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const Eigen::Isometry3d& T = s.links[parts[k].link];
    s.a[k] = T * parts[k].c0;
    s.b[k] = T * parts[k].c1;
    s.aabb[k] = CapsuleAabb(s.a[k], s.b[k], parts[k].radius);
  }
}

namespace {

// What a robot part is checked against, and with which margin, for one obstacle.
struct PairRule {
  bool check = false;
  double margin = 0.0;
};

PairRule RuleFor(RobotRegion region, bool is_target, TargetContact contact, double margin) {
  const bool between = is_target && contact == TargetContact::kBetweenFingers;
  switch (region) {
    case RobotRegion::kBody:
      return {true, between ? 0.0 : margin};
    case RobotRegion::kPalm:
    case RobotRegion::kFingers:
      return {!between, margin};
    case RobotRegion::kTargetPalm:
      return {between, 0.0};
  }
  return {};
}

// Capsule (a, b, r) against a box in its frame: the distance when the face-slab test decides
// it exactly (or a lower bound above `decide_above`), else nullopt (the narrow phase must).
// Returns 0 when an end point is inside the box.
std::optional<double> BoxQuickDistance(const EnvBox& box, const Eigen::Vector3d& a_base,
                                       const Eigen::Vector3d& b_base, double r, double decide_above) {
  const Eigen::Vector3d c = box.T_base_box.translation();
  const Eigen::Vector3d a = box.R_box_base * (a_base - c);
  const Eigen::Vector3d b = box.R_box_base * (b_base - c);
  int outside_axis = -1;
  int num_outside = 0;
  double face_gap = 0.0;
  for (int k = 0; k < 3; ++k) {
    const double h = box.half[k];
    const double lo = std::min(a[k], b[k]);
    const double hi = std::max(a[k], b[k]);
    // a separating face: both end points beyond it
    if (lo > h + r + decide_above) return lo - h - r;
    if (hi < -h - r - decide_above) return -h - hi - r;
    if (lo >= -h && hi <= h) continue;  // within the slab
    ++num_outside;
    outside_axis = k;
    if (lo > h) face_gap = lo - h;
    else if (hi < -h) face_gap = -h - hi;
    else face_gap = -1.0;  // straddles a face or the slab: undecided
  }
  if (num_outside == 0) return 0.0;  // both end points inside
  if (num_outside == 1 && face_gap >= 0.0 && outside_axis >= 0) {
    // within the slabs of the other two axes: the nearest feature is that one face
    return std::max(0.0, face_gap - r);
  }
  return std::nullopt;
}

// Surface distance (>= 0) from robot part `part`, its capsule a–b in the base frame and its FCL
// capsule at T_base_capsule, to `box`: the face-slab test where it decides (a lower bound above
// `bound`), else FCL's narrow phase.
double PartBoxDistance(const RobotPart& part, const Eigen::Isometry3d& T_base_capsule, const Eigen::Vector3d& a,
                       const Eigen::Vector3d& b, const EnvBox& box, double bound, const fcl::DistanceRequestd& request,
                       fcl::DistanceResultd* result) {
  if (const std::optional<double> quick = BoxQuickDistance(box, a, b, part.radius, std::isinf(bound) ? 1e9 : bound)) {
    return *quick;
  }
  result->clear();
  return std::max(0.0, fcl::distance(&part.fcl_bare, T_base_capsule, &box.fcl_box, box.T_base_box, request, *result));
}

}  // namespace

bool CollisionWorld::PlacedIsValid(TargetContact contact) const {
  const Scene& scene = *scene_;
  Scratch& s = *scratch_;
  const auto& parts = scene.parts;
  const std::optional<int> target = target_id_;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const RobotPart& part = parts[k];
    if (part.region == RobotRegion::kTargetPalm &&
        (contact != TargetContact::kBetweenFingers || !target)) {
      continue;
    }
    const Eigen::Vector3d& a = s.a[k];
    const Eigen::Vector3d& b = s.b[k];
    // capsules: human and objects
    for (const EnvCapsule& h : scene.human) {
      if (part.region == RobotRegion::kTargetPalm) break;
      const double m = config_.human_margin_m;
      if (!Near(s.aabb[k], h.aabb, m)) continue;
      const double reach = part.radius + h.radius + m;
      if (SegmentSegmentDistanceSquared(a, b, h.a, h.b) < reach * reach) return false;
    }
    for (const EnvCapsule& o : scene.object_capsules) {
      const PairRule rule = RuleFor(part.region, target && o.id == *target, contact, config_.margin_m);
      if (!rule.check || !Near(s.aabb[k], o.aabb, rule.margin)) continue;
      const double reach = part.radius + o.radius + rule.margin;
      if (SegmentSegmentDistanceSquared(a, b, o.a, o.b) < reach * reach) return false;
    }
    // boxes: scene and objects
    auto box_collides = [&](const EnvBox& box, const PairRule& rule) {
      if (!rule.check || !Near(s.aabb[k], box.aabb, rule.margin)) return false;
      const std::optional<double> d = BoxQuickDistance(box, a, b, part.radius, rule.margin);
      if (d) return *d <= rule.margin;
      const Eigen::Isometry3d T_base_capsule = s.links[part.link] * part.T_link_capsule;
      s.collision_result.clear();
      if (rule.margin == config_.margin_m) {
        return fcl::collide(&part.fcl_margin, T_base_capsule, &box.fcl_box, box.T_base_box,
                            s.collision_request, s.collision_result) > 0;
      }
      const fcl::Capsuled grown(part.radius + rule.margin, part.fcl_bare.lz);
      return fcl::collide(&grown, T_base_capsule, &box.fcl_box, box.T_base_box, s.collision_request,
                          s.collision_result) > 0;
    };
    for (const EnvBox& box : scene.static_boxes) {
      if (part.region == RobotRegion::kTargetPalm || part.static_exempt) break;
      if (box_collides(box, {true, config_.margin_m})) return false;
    }
    for (const EnvBox& box : scene.object_boxes) {
      if (box_collides(box, RuleFor(part.region, target && box.id == *target, contact, config_.margin_m))) {
        return false;
      }
    }
  }
  // self
  for (const auto& [i, j] : scene.self_pairs) {
    const double m = config_.self_margin_m;
    if (!Near(s.aabb[i], s.aabb[j], m)) continue;
    const double reach = parts[i].radius + parts[j].radius + m;
    if (SegmentSegmentDistanceSquared(s.a[i], s.b[i], s.a[j], s.b[j]) < reach * reach) return false;
  }
  return true;
}

bool CollisionWorld::IsValid(const Eigen::Ref<const Eigen::VectorXd>& q, TargetContact contact) const {
  PlaceRobot(q);
  return PlacedIsValid(contact);
}

int CollisionWorld::MotionSteps(const Eigen::Ref<const Eigen::VectorXd>& q0,
                                const Eigen::Ref<const Eigen::VectorXd>& q1) const {
  kinematics_.CheckJoints(q0, "CollisionWorld::MotionSteps: q0");
  kinematics_.CheckJoints(q1, "CollisionWorld::MotionSteps: q1");
  const double sweep = sweep_radius_m_.dot((q1 - q0).cwiseAbs());
  return 1 + std::max(1, static_cast<int>(std::ceil(sweep / config_.motion_step_m)));
}

bool CollisionWorld::IsMotionValid(const Eigen::Ref<const Eigen::VectorXd>& q0,
                                   const Eigen::Ref<const Eigen::VectorXd>& q1,
                                   TargetContact contact) const {
  const int intervals = MotionSteps(q0, q1) - 1;
  if (!IsValid(q1, contact) || !IsValid(q0, contact)) return false;
  // (q0, q1) -> the interior configurations, midpoints first (an early collision is found soon)
  int stride = 1;
  while (stride * 2 < intervals) stride *= 2;
  JointVector q(q0.size());
  for (; stride >= 1; stride /= 2) {
    for (int i = stride; i < intervals; i += 2 * stride) {
      const double t = static_cast<double>(i) / intervals;
      q = q0 + t * (q1 - q0);
      if (!IsValid(q, contact)) return false;
    }
  }
  return true;
}

ClearanceReport CollisionWorld::PlacedClearance(TargetContact contact, double max_distance_m, bool want_pair,
                                                bool arm_only) const {
  const Scene& scene = *scene_;
  Scratch& s = *scratch_;
  const auto& parts = scene.parts;
  const std::optional<int> target = target_id_;
  const auto& link_names = kinematics_.link_names();
  ClearanceReport best;
  best.distance_m = max_distance_m;
  // `away`: () -> ClearanceReport::away_base, asked for only when the pair is reported
  auto offer = [&](double d, int part, Kind kind, int id, const auto& away) {
    d = std::max(0.0, d);
    if (d >= best.distance_m) return;
    best.distance_m = d;
    if (!want_pair) return;
    best.robot_link = link_names[parts[part].link];
    best.away_base = away();
    best.on_tool = parts[part].link >= tool_first_link_;
    switch (kind) {
      case Kind::kScene: best.other = "box " + std::to_string(id); break;
      case Kind::kObject: best.other = "object " + std::to_string(id); break;
      case Kind::kHuman: best.other = "human " + std::to_string(id); break;
      case Kind::kSelf: best.other = "self " + link_names[parts[id].link]; break;
    }
  };
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const RobotPart& part = parts[k];
    if (arm_only && part.link >= tool_first_link_) continue;
    const int ki = static_cast<int>(k);
    const Eigen::Vector3d& a = s.a[k];
    const Eigen::Vector3d& b = s.b[k];
    const bool target_palm = part.region == RobotRegion::kTargetPalm;
    if (target_palm && (contact != TargetContact::kBetweenFingers || !target)) continue;
    const Eigen::Vector3d centre = 0.5 * (a + b);
    auto capsule_distance = [&](const EnvCapsule& o) {
      return CapsuleDistance(a, b, part.radius, o.a, o.b, o.radius);
    };
    auto away_from_capsule = [&](const EnvCapsule& o) {
      return [&] { return UnitFromTo(NearestOnSegment(o.a, o.b, centre), centre); };
    };
    auto away_from_box = [&](const EnvBox& box) { return [&] { return AwayFromBox(box, centre); }; };
    if (!target_palm && !arm_only) {
      for (const EnvCapsule& h : scene.human) {
        if (AabbGap(s.aabb[k], h.aabb) >= best.distance_m) continue;
        offer(capsule_distance(h), ki, Kind::kHuman, h.id, away_from_capsule(h));
      }
    }
    for (const EnvCapsule& o : scene.object_capsules) {
      if (!RuleFor(part.region, target && o.id == *target, contact, 0.0).check) continue;
      if (AabbGap(s.aabb[k], o.aabb) >= best.distance_m) continue;
      offer(capsule_distance(o), ki, Kind::kObject, o.id, away_from_capsule(o));
    }
    auto box_distance = [&](const EnvBox& box) {
      return PartBoxDistance(part, s.links[part.link] * part.T_link_capsule, a, b, box, best.distance_m,
                             s.distance_request, &s.distance_result);
    };
    if (!target_palm && !part.static_exempt) {
      for (const EnvBox& box : scene.static_boxes) {
        if (AabbGap(s.aabb[k], box.aabb) >= best.distance_m) continue;
        offer(box_distance(box), ki, Kind::kScene, box.id, away_from_box(box));
      }
    }
    for (const EnvBox& box : scene.object_boxes) {
      if (!RuleFor(part.region, target && box.id == *target, contact, 0.0).check) continue;
      if (AabbGap(s.aabb[k], box.aabb) >= best.distance_m) continue;
      offer(box_distance(box), ki, Kind::kObject, box.id, away_from_box(box));
    }
  }
  if (arm_only) return best;
  for (const auto& [i, j] : scene.self_pairs) {
    if (AabbGap(s.aabb[i], s.aabb[j]) >= best.distance_m) continue;
    const double d = CapsuleDistance(s.a[i], s.b[i], parts[i].radius, s.a[j], s.b[j], parts[j].radius);
    offer(d, i, Kind::kSelf, j, [&] { return UnitFromTo(0.5 * (s.a[j] + s.b[j]), 0.5 * (s.a[i] + s.b[i])); });
  }
  return best;
}

double CollisionWorld::Clearance(const Eigen::Ref<const Eigen::VectorXd>& q, TargetContact contact,
                                 double max_distance_m) const {
  PlaceRobot(q);
  return PlacedClearance(contact, max_distance_m, false, false).distance_m;
}

double CollisionWorld::ArmClearance(const Eigen::Ref<const Eigen::VectorXd>& q, double max_distance_m) const {
  PlaceRobot(q);
  return PlacedClearance(TargetContact::kForbidden, max_distance_m, false, true).distance_m;
}

ClearanceReport CollisionWorld::ClearanceWithPair(const Eigen::Ref<const Eigen::VectorXd>& q,
                                                  TargetContact contact, double max_distance_m) const {
  PlaceRobot(q);
  return PlacedClearance(contact, max_distance_m, true, false);
}

std::vector<Capsule> CollisionWorld::RobotCapsulesAt(const Eigen::Ref<const Eigen::VectorXd>& q) const {
  PlaceRobot(q);
  std::vector<Capsule> capsules;
  for (std::size_t k = 0; k < scene_->parts.size(); ++k) {
    capsules.push_back({scratch_->a[k], scratch_->b[k], scene_->parts[k].radius});
  }
  return capsules;
}

double CollisionWorld::ToolClearanceToBoxes(const Eigen::Isometry3d& T_base_tool, const char* what,
                                            double max_distance_m, bool static_boxes) const {
  const std::span<const EnvBox> boxes = static_boxes ? scene_->static_boxes : scene_->object_boxes;
  const std::span<const EnvCapsule> capsules =
      static_boxes ? std::span<const EnvCapsule>() : std::span<const EnvCapsule>(scene_->object_capsules);
  return ToolClearance(
      T_base_tool, what, max_distance_m,
      [this, &T_base_tool, boxes, capsules](const ToolCapsule& tool, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                            double best) {
        const double r = tool.capsule.radius_m;
        double d = std::numeric_limits<double>::infinity();
        for (const EnvCapsule& o : capsules) d = std::min(d, CapsuleDistance(a, b, r, o.a, o.b, o.radius));
        const Aabb aabb = CapsuleAabb(a, b, r);
        // the robot part's own FCL capsule, placed with the tool
        const RobotPart& part = scene_->parts[tool.part];
        const Eigen::Isometry3d T_base_capsule = T_base_tool * tool.T_tip_capsule;
        const fcl::DistanceRequestd request;
        fcl::DistanceResultd result;
        for (const EnvBox& box : boxes) {
          const double bound = std::min(d, best);
          if (AabbGap(aabb, box.aabb) >= bound) continue;  // cannot come nearer
          d = std::min(d, PartBoxDistance(part, T_base_capsule, a, b, box, bound, request, &result));
        }
        return d;
      });
}

double CollisionWorld::ToolClearanceToObjects(const Eigen::Isometry3d& T_base_tool, double max_distance_m) const {
  return ToolClearanceToBoxes(T_base_tool, "CollisionWorld::ToolClearanceToObjects: T_base_tool", max_distance_m,
                              false);
}

double CollisionWorld::ToolClearanceToStatic(const Eigen::Isometry3d& T_base_tool, double max_distance_m) const {
  return ToolClearanceToBoxes(T_base_tool, "CollisionWorld::ToolClearanceToStatic: T_base_tool", max_distance_m,
                              true);
}

}  // namespace vfas::planner
