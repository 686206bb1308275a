#include "humansim/human_hand.h"

#include <BulletDynamics/ConstraintSolver/btFixedConstraint.h>
#include <BulletDynamics/ConstraintSolver/btGeneric6DofSpring2Constraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>

#include "twin/bullet_conversions.h"

namespace vfas::humansim {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using twin::internal::ToBullet;
using twin::internal::ToEigen;

namespace {

// ---------------------------------------------------------------------------------------------
// Geometry of the right hand at hand_scale 1 (adult), hand frame, m and rad.

constexpr double kPalmLength = 0.09;      // along x
constexpr double kPalmWidth = 0.08;       // along y
constexpr double kPalmThickness = 0.025;  // along z: the palm capsules' diameter
constexpr int kPalmCapsules = 4;
// The wrist sits this far behind the heel of the palm.
constexpr double kWristBehindHeel = 0.01;
// Grip: the object's end towards the wrist may pass the heel of the palm by this much.
constexpr double kGripPastHeel = 0.02;
// Grip search: joint angle step, rad.
constexpr double kGripAngleStep = 0.05;

// One digit: a chain of three capsules from its base joint.
struct DigitSpec {
  double base_x, base_y;  // base joint in the palm plane (knuckle; the thumb's carpometacarpal joint)
  double splay;           // rest direction in the palm plane, from +x towards +y
  double pre_flexion;     // fixed bend of the rest direction towards +z
  double radius;
  std::array<double, kSegmentsPerFinger> length;
  std::array<double, kSegmentsPerFinger> min_flexion;
  std::array<double, kSegmentsPerFinger> max_flexion;
  std::array<double, kSegmentsPerFinger> relaxed;
};

// thumb, index, middle, ring, little; the thumb on -y, opposed: it leaves the palm plane
// towards the palmar side
// clang-format off
constexpr std::array<DigitSpec, kNumFingers> kDigits = {{
  // base_x  base_y   splay  pre   radius  length                 min_flexion        max_flexion      relaxed
  {-0.020, -0.024,  -1.0,  0.45, 0.0105, {0.040, 0.032, 0.027}, {-0.45, 0.0, 0.0}, {0.6, 0.9, 1.2}, {0.1, 0.15, 0.15}},
  {0.035,  -0.0275, -0.06, 0.0,  0.0095, {0.042, 0.025, 0.019}, {0.0, 0.0, 0.0},   {1.4, 1.6, 1.2}, {0.2, 0.3, 0.2}},
  {0.037,  -0.0092, 0.0,   0.0,  0.0095, {0.046, 0.029, 0.020}, {0.0, 0.0, 0.0},   {1.4, 1.6, 1.2}, {0.2, 0.3, 0.2}},
  {0.035,  0.0092,  0.05,  0.0,  0.0090, {0.043, 0.027, 0.019}, {0.0, 0.0, 0.0},   {1.4, 1.6, 1.2}, {0.25, 0.35, 0.2}},
  {0.030,  0.0275,  0.12,  0.0,  0.0080, {0.034, 0.020, 0.017}, {0.0, 0.0, 0.0},   {1.4, 1.6, 1.2}, {0.3, 0.4, 0.25}},
}};
// clang-format on

// y -> -y: the mirror between right and left hands.
const Matrix3d kMirror = Eigen::Vector3d(1.0, -1.0, 1.0).asDiagonal();

}  // namespace

// A capsule in some frame: placement (its axis is z, centred) and size.
struct internal::CapsulePart {
  Isometry3d T_frame_capsule = Isometry3d::Identity();
  double length = 0.0;  // between the sphere centres
  double radius = 0.0;
};

namespace {

using internal::CapsulePart;

WorldCapsule Endpoints(const Isometry3d& T_frame_part, const CapsulePart& c) {
  const Isometry3d T = T_frame_part * c.T_frame_capsule;
  return {T * Vector3d(0, 0, -0.5 * c.length), T * Vector3d(0, 0, 0.5 * c.length), c.radius};
}

void CheckScale(double scale) {
  if (!(std::isfinite(scale) && scale >= 0.5 && scale <= 2.0)) {
    throw std::invalid_argument("HumanHandConfig: hand_scale must be in [0.5, 2], got " +
                                std::to_string(scale));
  }
}

void CheckConfig(const HumanHandConfig& c) {
  CheckScale(c.hand_scale);
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.upper_arm_length_m) || !positive(c.forearm_length_m) || !positive(c.upper_arm_radius_m) ||
      !positive(c.forearm_radius_m)) {
    std::ostringstream s;
    s << "HumanHandConfig: arm lengths and radii must be > 0, got upper arm " << c.upper_arm_length_m
      << " m (radius " << c.upper_arm_radius_m << "), forearm " << c.forearm_length_m << " m (radius "
      << c.forearm_radius_m << ")";
    throw std::invalid_argument(s.str());
  }
  if (!(c.grip_stiffness_npm > 0.0) || !(std::isfinite(c.grip_damping_nspm) && c.grip_damping_nspm >= 0.0)) {
    std::ostringstream s;
    s << "HumanHandConfig: grip_stiffness_npm must be > 0 (infinity: rigid) and grip_damping_nspm >= 0, got "
      << c.grip_stiffness_npm << " N/m and " << c.grip_damping_nspm << " N s/m";
    throw std::invalid_argument(s.str());
  }
  if (!c.p_world_shoulder_m.allFinite()) {
    std::ostringstream s;
    s << "HumanHandConfig: p_world_shoulder_m must be finite, got (" << c.p_world_shoulder_m.transpose()
      << ")";
    throw std::invalid_argument(s.str());
  }
  if (!c.elbow_direction_world.allFinite() || c.elbow_direction_world.norm() < 1e-9) {
    std::ostringstream s;
    s << "HumanHandConfig: elbow_direction_world must be finite and non-zero, got ("
      << c.elbow_direction_world.transpose() << ")";
    throw std::invalid_argument(s.str());
  }
  if (!(std::isfinite(c.friction) && c.friction >= 0.0)) {
    throw std::invalid_argument("HumanHandConfig: friction must be >= 0, got " + std::to_string(c.friction));
  }
}

double PalmRadius(double scale) { return 0.5 * kPalmThickness * scale; }

// The palm's capsules in the hand frame (along x, side by side across y).
std::vector<CapsulePart> PalmParts(double scale) {
  const double r = PalmRadius(scale);
  const double y_outer = 0.5 * kPalmWidth * scale - r;
  std::vector<CapsulePart> parts;
  for (int i = 0; i < kPalmCapsules; ++i) {
    CapsulePart c;
    c.T_frame_capsule.linear() =
        Eigen::AngleAxisd(0.5 * std::numbers::pi, Vector3d::UnitY()).toRotationMatrix();
    c.T_frame_capsule.translation() = Vector3d(0.0, -y_outer + 2.0 * y_outer * i / (kPalmCapsules - 1), 0.0);
    c.length = kPalmLength * scale - 2.0 * r;
    c.radius = r;
    parts.push_back(c);
  }
  return parts;
}

// The joint points of a right-hand digit (base, then the end of each segment) and each segment's
// frame rotation (z along it, x the bending axis), hand frame.
struct DigitChain {
  std::array<Vector3d, kSegmentsPerFinger + 1> joints;
  std::array<Matrix3d, kSegmentsPerFinger> R_hand_segment;
};

DigitChain RightDigitChain(const DigitSpec& d, double scale,
                           const std::array<double, kSegmentsPerFinger>& flexion) {
  const Vector3d u_plane(std::cos(d.splay), std::sin(d.splay), 0.0);
  const Vector3d n = u_plane.cross(Vector3d::UnitZ());  // bending axis: turns u_plane towards +z
  DigitChain chain;
  chain.joints[0] = scale * Vector3d(d.base_x, d.base_y, 0.0);
  double angle = d.pre_flexion;
  for (int j = 0; j < kSegmentsPerFinger; ++j) {
    angle += flexion[static_cast<std::size_t>(j)];
    const Vector3d u = std::cos(angle) * u_plane + std::sin(angle) * Vector3d::UnitZ();
    chain.joints[static_cast<std::size_t>(j + 1)] =
        chain.joints[static_cast<std::size_t>(j)] + scale * d.length[static_cast<std::size_t>(j)] * u;
    Matrix3d R;
    R.col(0) = n;
    R.col(2) = u;
    R.col(1) = u.cross(n);
    chain.R_hand_segment[static_cast<std::size_t>(j)] = R;
  }
  return chain;
}

// The digits' capsules in the hand frame, thumb to little finger, base to tip, into `parts`
// (cleared first; its capacity is kept).
void DigitParts(const HumanHandConfig& config, const FingerPosture& posture,
                std::vector<CapsulePart>* parts) {
  const double s = config.hand_scale;
  const bool left = config.handedness == Handedness::kLeft;
  parts->clear();
  for (int f = 0; f < kNumFingers; ++f) {
    const DigitSpec& d = kDigits[static_cast<std::size_t>(f)];
    const DigitChain chain = RightDigitChain(d, s, posture.flexion_rad[static_cast<std::size_t>(f)]);
    for (int j = 0; j < kSegmentsPerFinger; ++j) {
      const auto k = static_cast<std::size_t>(j);
      CapsulePart c;
      c.T_frame_capsule.linear() = chain.R_hand_segment[k];
      c.T_frame_capsule.translation() = 0.5 * (chain.joints[k] + chain.joints[k + 1]);
      if (left) {
        c.T_frame_capsule.linear() = kMirror * chain.R_hand_segment[k] * kMirror;
        c.T_frame_capsule.translation() = kMirror * c.T_frame_capsule.translation();
      }
      c.length = s * d.length[k];
      c.radius = s * d.radius;
      parts->push_back(c);
    }
  }
}

// Distance from a point to a box (0 inside).
double PointBoxDistance(const Vector3d& p, const Eigen::AlignedBox3d& box) {
  return (box.min() - p).cwiseMax(p - box.max()).cwiseMax(0.0).norm();
}

// Distance from a segment to a box: the distance is convex along the segment, so a ternary
// search finds its minimum.
double SegmentBoxDistance(const Vector3d& a, const Vector3d& b, const Eigen::AlignedBox3d& box) {
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 60; ++it) {
    const double m1 = lo + (hi - lo) / 3.0, m2 = hi - (hi - lo) / 3.0;
    if (PointBoxDistance(a + m1 * (b - a), box) <= PointBoxDistance(a + m2 * (b - a), box)) {
      hi = m2;
    } else {
      lo = m1;
    }
  }
  return std::min(
      {PointBoxDistance(a, box), PointBoxDistance(b, box), PointBoxDistance(a + lo * (b - a), box)});
}

// Bends a right-hand digit around `box` (right-hand frame): of the joint angles on a grid over
// their ranges, the set with the largest total flexion whose segments keep clear of the box by
// radius + clearance and whose joints stay at or below z_limit, found depth first a segment at a
// time (a branch stops once it cannot beat the best). With no clear set, the joints stay at their
// minima.
std::array<double, kSegmentsPerFinger> HugDigit(const DigitSpec& d, double scale,
                                                const Eigen::AlignedBox3d& box, double clearance,
                                                double z_limit) {
  const double keep_out = scale * d.radius + clearance;
  const Vector3d u_plane(std::cos(d.splay), std::sin(d.splay), 0.0);
  std::array<double, kSegmentsPerFinger> most_after{};  // the largest total flexion of the joints after j
  for (std::size_t j = kSegmentsPerFinger - 1; j-- > 0;)
    most_after[j] = most_after[j + 1] + d.max_flexion[j + 1];
  std::array<double, kSegmentsPerFinger> best = d.min_flexion, current{};
  double best_sum = -std::numeric_limits<double>::infinity();
  auto search = [&](auto&& self, std::size_t j, const Vector3d& from, double angle, double sum) -> void {
    if (j == kSegmentsPerFinger) {
      best_sum = sum;
      best = current;
      return;
    }
    for (double theta = d.max_flexion[j]; theta >= d.min_flexion[j] - 1e-12; theta -= kGripAngleStep) {
      if (sum + theta + most_after[j] <= best_sum) break;  // smaller angles cannot do better
      const double a = angle + theta;
      const Vector3d to =
          from + scale * d.length[j] * (std::cos(a) * u_plane + std::sin(a) * Vector3d::UnitZ());
      if (to.z() > z_limit || SegmentBoxDistance(from, to, box) < keep_out) continue;
      current[j] = theta;
      self(self, j + 1, to, a, sum + theta);
    }
  };
  search(search, 0, scale * Vector3d(d.base_x, d.base_y, 0.0), d.pre_flexion, 0.0);
  return best;
}

// Bounds of one shape placed by T_F_shape.
Eigen::AlignedBox3d ShapeBounds(const twin::Shape& shape, const Isometry3d& T_F_shape) {
  Eigen::AlignedBox3d box;
  const Vector3d c = T_F_shape.translation();
  const Matrix3d R = T_F_shape.linear();
  switch (shape.kind) {
    case twin::ShapeKind::kBox: {
      const Vector3d half = R.cwiseAbs() * shape.half_extents_m;
      box.extend(c - half);
      box.extend(c + half);
      break;
    }
    case twin::ShapeKind::kSphere:
      box.extend(c - Vector3d::Constant(shape.radius_m));
      box.extend(c + Vector3d::Constant(shape.radius_m));
      break;
    case twin::ShapeKind::kCylinder:
    case twin::ShapeKind::kCapsule: {
      const Vector3d axis = R.col(2);
      Vector3d half;
      for (int i = 0; i < 3; ++i) {
        const double along = std::abs(axis[i]) * 0.5 * shape.length_m;
        const double across = shape.kind == twin::ShapeKind::kCapsule
                                  ? shape.radius_m
                                  : shape.radius_m * std::sqrt(std::max(0.0, 1.0 - axis[i] * axis[i]));
        half[i] = along + across;
      }
      box.extend(c - half);
      box.extend(c + half);
      break;
    }
    case twin::ShapeKind::kMesh:
      for (const Eigen::Vector3f& v : shape.mesh->vertices) box.extend(T_F_shape * v.cast<double>());
      break;
  }
  return box;
}

Isometry3d Pose(const Matrix3d& R, const Vector3d& p) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

}  // namespace

// ---------------------------------------------------------------------------------------------

const char* HandednessName(Handedness handedness) {
  return handedness == Handedness::kRight ? "right" : "left";
}

FingerPosture FingerPosture::Relaxed() {
  FingerPosture p;
  for (int f = 0; f < kNumFingers; ++f)
    p.flexion_rad[static_cast<std::size_t>(f)] = kDigits[static_cast<std::size_t>(f)].relaxed;
  return p;
}

FingerPosture FingerPosture::Interpolate(const FingerPosture& a, const FingerPosture& b, double s) {
  FingerPosture p;
  for (std::size_t f = 0; f < kNumFingers; ++f) {
    for (std::size_t j = 0; j < kSegmentsPerFinger; ++j) {
      p.flexion_rad[f][j] = (1.0 - s) * a.flexion_rad[f][j] + s * b.flexion_rad[f][j];
    }
  }
  return p;
}

Eigen::AlignedBox3d CollisionBounds(const twin::ObjectModel& object, const Isometry3d& T_F_object) {
  if (object.collision.empty()) {
    throw std::invalid_argument("CollisionBounds: object '" + object.name + "' has no collision parts");
  }
  Eigen::AlignedBox3d box;
  for (const twin::Shape& part : object.collision)
    box.extend(ShapeBounds(part, T_F_object * part.T_body_shape));
  return box;
}

Vector3d WristInHandFrame(const HumanHandConfig& hand) {
  CheckScale(hand.hand_scale);
  const double s = hand.hand_scale;
  // the forearm's palmar surface flush with the palm's
  return {-(0.5 * kPalmLength + kWristBehindHeel) * s, 0.0, PalmRadius(s) - hand.forearm_radius_m};
}

std::vector<WorldCapsule> HandCapsulesInHandFrame(const HumanHandConfig& hand, const FingerPosture& posture) {
  CheckScale(hand.hand_scale);
  std::vector<CapsulePart> digits;
  DigitParts(hand, posture, &digits);
  std::vector<WorldCapsule> out;
  for (const CapsulePart& c : PalmParts(hand.hand_scale)) out.push_back(Endpoints(Isometry3d::Identity(), c));
  for (const CapsulePart& c : digits) out.push_back(Endpoints(Isometry3d::Identity(), c));
  return out;
}

Grip ComputeGrip(const HumanHandConfig& hand, const twin::ObjectModel& object, const Matrix3d& R_hand_object,
                 double clearance_m) {
  CheckScale(hand.hand_scale);
  if (!R_hand_object.allFinite() || !(R_hand_object.transpose() * R_hand_object).isIdentity(1e-6) ||
      R_hand_object.determinant() < 0.0) {
    std::ostringstream s;
    s << "ComputeGrip: R_hand_object is not a rotation:\n" << R_hand_object;
    throw std::invalid_argument(s.str());
  }
  if (!(std::isfinite(clearance_m) && clearance_m >= 0.0)) {
    throw std::invalid_argument("ComputeGrip: clearance_m must be >= 0, got " + std::to_string(clearance_m));
  }
  const double s = hand.hand_scale;
  // (object bounds) -> placement on the palm
  const Eigen::AlignedBox3d turned = CollisionBounds(object, Pose(R_hand_object, Vector3d::Zero()));
  const Vector3d half = 0.5 * turned.sizes();
  const Vector3d centre(std::max(0.0, half.x() - (0.5 * kPalmLength + kGripPastHeel) * s), 0.0,
                        PalmRadius(s) + clearance_m + half.z());
  Grip grip;
  grip.T_hand_object = Pose(R_hand_object, centre - turned.center());
  // (bounds on the palm) -> digits bent around them, in the right hand's frame
  Eigen::AlignedBox3d box(centre - half, centre + half);
  if (hand.handedness == Handedness::kLeft) {
    box = Eigen::AlignedBox3d(kMirror * Vector3d(box.min().x(), box.max().y(), box.min().z()),
                              kMirror * Vector3d(box.max().x(), box.min().y(), box.max().z()));
  }
  for (int f = 0; f < kNumFingers; ++f) {
    grip.posture.flexion_rad[static_cast<std::size_t>(f)] =
        HugDigit(kDigits[static_cast<std::size_t>(f)], s, box, clearance_m, centre.z());
  }
  return grip;
}

// ---------------------------------------------------------------------------------------------
// HumanHand

struct HumanHand::Body {
  std::unique_ptr<btDefaultMotionState> motion_state;
  std::unique_ptr<btRigidBody> rigid;
};

HumanHand::HumanHand(twin::SimWorld& world, const HumanHandConfig& config, const Isometry3d& T_world_hand)
    : world_(world), config_(config), T_world_hand_(T_world_hand), posture_(FingerPosture::Relaxed()) {
  CheckConfig(config_);
  CheckPose(T_world_hand);
  config_.elbow_direction_world.normalize();

  auto add_body = [&](std::unique_ptr<btCollisionShape> shape, const std::vector<CapsulePart>& visuals) {
    auto body = std::make_unique<Body>();
    body->motion_state = std::make_unique<btDefaultMotionState>();
    btRigidBody::btRigidBodyConstructionInfo info(0.0, body->motion_state.get(), shape.get());
    info.m_friction = config_.friction;
    body->rigid = std::make_unique<btRigidBody>(info);
    body->rigid->setCollisionFlags(body->rigid->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    body->rigid->setActivationState(DISABLE_DEACTIVATION);
    world_.bullet().addRigidBody(body->rigid.get(), twin::kGroupHuman,
                                 twin::kGroupRobot | twin::kGroupObject);
    for (const CapsulePart& v : visuals) {
      world_.AddVisual({body->rigid.get(), v.T_frame_capsule,
                        twin::Shape::Capsule(v.radius, v.length, v.T_frame_capsule, config_.skin_color)});
    }
    collision_objects_.push_back(body->rigid.get());
    shapes_.push_back(std::move(shape));
    bodies_.push_back(std::move(body));
  };
  auto capsule = [](const CapsulePart& c) { return std::make_unique<btCapsuleShapeZ>(c.radius, c.length); };

  // palm: one compound body in the hand frame
  palm_parts_ = PalmParts(config_.hand_scale);
  auto compound = std::make_unique<btCompoundShape>(false, kPalmCapsules);
  for (const CapsulePart& c : palm_parts_) {
    shapes_.push_back(capsule(c));
    compound->addChildShape(ToBullet(c.T_frame_capsule), shapes_.back().get());
  }
  add_body(std::move(compound), palm_parts_);
  // digits and arm: one body per capsule, in the capsule's own frame
  DigitParts(config_, posture_, &digit_parts_);
  for (const CapsulePart& c : digit_parts_) {
    CapsulePart at_origin = c;
    at_origin.T_frame_capsule = Isometry3d::Identity();
    add_body(capsule(c), {at_origin});
  }
  for (const auto& [length, radius] : {std::pair{config_.forearm_length_m, config_.forearm_radius_m},
                                       std::pair{config_.upper_arm_length_m, config_.upper_arm_radius_m}}) {
    CapsulePart c;
    c.length = length;
    c.radius = radius;
    add_body(capsule(c), {c});
  }
  Place(/*teleport=*/true);
}

HumanHand::~HumanHand() {
  Release();
  for (auto& body : bodies_) {
    world_.RemoveVisuals(body->rigid.get());
    world_.bullet().removeRigidBody(body->rigid.get());
  }
}

void HumanHand::CheckPose(const Isometry3d& T_world_hand) const {
  if (!T_world_hand.matrix().allFinite()) {
    std::ostringstream s;
    s << "HumanHand: T_world_hand is not finite:\n" << T_world_hand.matrix();
    throw std::invalid_argument(s.str());
  }
}

const btCollisionObject* HumanHand::palm_collider() const { return bodies_.front()->rigid.get(); }

Vector3d HumanHand::p_world_wrist() const { return T_world_hand_ * WristInHandFrame(config_); }

void HumanHand::SetPose(const Isometry3d& T_world_hand) {
  CheckPose(T_world_hand);
  T_world_hand_ = T_world_hand;
  Place(/*teleport=*/false);
  UpdateGripRest();
  CollideWithReleased(/*all=*/false);
}

void HumanHand::SetPose(const Isometry3d& T_world_hand, const FingerPosture& posture) {
  posture_ = posture;
  SetPose(T_world_hand);
}

void HumanHand::Teleport(const Isometry3d& T_world_hand) {
  CheckPose(T_world_hand);
  T_world_hand_ = T_world_hand;
  Place(/*teleport=*/true);
  UpdateGripRest();
  CollideWithReleased(/*all=*/false);
}

void HumanHand::Place(bool teleport) {
  std::size_t next = 0;
  auto put = [&](const Isometry3d& T_world_body) {
    const btTransform T = ToBullet(T_world_body);
    Body& body = *bodies_[next++];
    body.motion_state->setWorldTransform(T);
    if (teleport) {
      body.rigid->setWorldTransform(T);
      body.rigid->setInterpolationWorldTransform(T);
      body.rigid->setLinearVelocity(btVector3(0, 0, 0));
      body.rigid->setAngularVelocity(btVector3(0, 0, 0));
      body.rigid->setInterpolationLinearVelocity(btVector3(0, 0, 0));
      body.rigid->setInterpolationAngularVelocity(btVector3(0, 0, 0));
    }
  };
  put(T_world_hand_);
  DigitParts(config_, posture_, &digit_parts_);
  for (const CapsulePart& c : digit_parts_) put(T_world_hand_ * c.T_frame_capsule);

  // arm: two-link IK from the shoulder to the wrist, the elbow swivelled towards the preferred
  // direction (elbow_direction_world) about the shoulder-wrist line
  const double l1 = config_.upper_arm_length_m, l2 = config_.forearm_length_m;
  const Vector3d& S = config_.p_world_shoulder_m;
  const Vector3d to_wrist = p_world_wrist() - S;
  const double d = to_wrist.norm();
  const Vector3d a = d > 1e-9 ? Vector3d(to_wrist / d) : Vector3d(-Vector3d::UnitZ());
  const double reach = std::clamp(d, std::abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6);
  overreach_m_ = std::max(0.0, d - (l1 + l2));
  const double along = (l1 * l1 - l2 * l2 + reach * reach) / (2.0 * reach);
  const double radial = std::sqrt(std::max(0.0, l1 * l1 - along * along));
  Vector3d swivel = config_.elbow_direction_world - config_.elbow_direction_world.dot(a) * a;
  swivel = swivel.norm() > 1e-6 ? Vector3d(swivel.normalized()) : a.unitOrthogonal();
  p_world_elbow_ = S + along * a + radial * swivel;
  p_world_arm_end_ = S + reach * a;
  const Vector3d n = a.cross(swivel);  // normal of the arm's plane, perpendicular to both links
  auto link_pose = [&](const Vector3d& from, const Vector3d& to) {
    Matrix3d R;
    R.col(2) = (to - from).normalized();
    R.col(0) = n;
    R.col(1) = R.col(2).cross(n);
    return Pose(R, 0.5 * (from + to));
  };
  put(link_pose(p_world_elbow_, p_world_arm_end_));
  put(link_pose(S, p_world_elbow_));
  if (teleport && held_) held_->SetPose(T_world_hand_ * T_hand_object_);
}

void HumanHand::IgnoreHeld() {
  for (auto& body : bodies_) body->rigid->setIgnoreCollisionCheck(held_->body(), true);
}

void HumanHand::Grasp(twin::SimObject& object, const Grip& grip) {
  if (held_) throw std::logic_error("HumanHand::Grasp: the hand holds '" + held_->name() + "' already");
  if (!grip.T_hand_object.matrix().allFinite()) {
    throw std::invalid_argument("HumanHand::Grasp: the grip's T_hand_object is not finite");
  }
  for (const auto& finger : grip.posture.flexion_rad) {
    for (double angle : finger) {
      if (!std::isfinite(angle))
        throw std::invalid_argument("HumanHand::Grasp: the grip's posture is not finite");
    }
  }
  if (released_ == &object) {  // taken back before every body came apart from it
    ignoring_released_.clear();
    released_ = nullptr;
  }
  posture_ = grip.posture;
  Place(/*teleport=*/true);
  object.SetPose(T_world_hand_ * grip.T_hand_object);
  const Isometry3d T_object_com =
      object.T_world_object().inverse() * ToEigen(object.body()->getWorldTransform());
  const btTransform frame_in_hand = ToBullet(Isometry3d(grip.T_hand_object * T_object_com));
  if (std::isinf(config_.grip_stiffness_npm)) {
    grip_constraint_ = std::make_unique<btFixedConstraint>(*bodies_.front()->rigid, *object.body(), frame_in_hand,
                                                           btTransform::getIdentity());
  } else {
    // rotation locked, translation free on a spring about the grip (its rest point: where
    // the object was placed, less the weight's deflection, UpdateGripRest)
    auto spring = std::make_unique<btGeneric6DofSpring2Constraint>(*bodies_.front()->rigid, *object.body(),
                                                                   frame_in_hand, btTransform::getIdentity());
    spring->setLinearLowerLimit(btVector3(1.0, 1.0, 1.0));  // lower > upper: free
    spring->setLinearUpperLimit(btVector3(-1.0, -1.0, -1.0));
    spring->setAngularLowerLimit(btVector3(0.0, 0.0, 0.0));
    spring->setAngularUpperLimit(btVector3(0.0, 0.0, 0.0));
    for (int axis = 0; axis < 3; ++axis) {
      spring->enableSpring(axis, true);
      spring->setStiffness(axis, config_.grip_stiffness_npm, /*limitIfNeeded=*/false);
      spring->setDamping(axis, config_.grip_damping_nspm, /*limitIfNeeded=*/false);
    }
    grip_spring_ = spring.get();
    grip_constraint_ = std::move(spring);
  }
  world_.bullet().addConstraint(grip_constraint_.get(), /*disableCollisionsBetweenLinkedBodies=*/false);
  held_ = &object;
  T_hand_object_ = grip.T_hand_object;
  IgnoreHeld();
  UpdateGripRest();
}

void HumanHand::UpdateGripRest() {
  if (!grip_spring_ || !held_) return;
  btTransform T_world_palm;
  bodies_.front()->motion_state->getWorldTransform(T_world_palm);
  const btMatrix3x3 R_world_frame = T_world_palm.getBasis() * grip_spring_->getFrameOffsetA().getBasis();
  const btVector3 weight_n = world_.bullet().getGravity() * held_->body()->getMass();
  // at rest the spring holds the weight: k (rest - x) = -weight in the spring's frame, x = 0
  const btVector3 rest_m = R_world_frame.transpose() * (-weight_n / btScalar(config_.grip_stiffness_npm));
  for (int axis = 0; axis < 3; ++axis) grip_spring_->setEquilibriumPoint(axis, rest_m[axis]);
}

void HumanHand::Release(AfterRelease after) {
  if (!held_) return;
  world_.bullet().removeConstraint(grip_constraint_.get());
  grip_constraint_.reset();
  grip_spring_ = nullptr;
  CollideWithReleased(/*all=*/true);  // a body from an earlier release
  collide_with_released_ = after == AfterRelease::kCollideOnceApart;
  released_ = held_;
  for (auto& body : bodies_) ignoring_released_.push_back(body->rigid.get());
  held_ = nullptr;
  CollideWithReleased(/*all=*/false);
}

void HumanHand::CollideWithReleased(bool all) {
  if (!released_ || (!all && !collide_with_released_)) return;
  // an overlap shallower than this is a resting contact, which the solver handles gently
  constexpr double kOverlapM = 5e-4;
  const btRigidBody* object = released_->body();
  std::erase_if(ignoring_released_, [&](btRigidBody* body) {
    if (!all && world_.Penetration(body, object) > kOverlapM) return false;
    body->setIgnoreCollisionCheck(object, false);
    return true;
  });
  if (ignoring_released_.empty()) released_ = nullptr;
}

std::vector<WorldCapsule> HumanHand::CapsulesInWorld() const {
  std::vector<WorldCapsule> out;
  for (const CapsulePart& c : palm_parts_) out.push_back(Endpoints(T_world_hand_, c));
  for (const CapsulePart& c : digit_parts_) out.push_back(Endpoints(T_world_hand_, c));
  out.push_back({p_world_elbow_, p_world_arm_end_, config_.forearm_radius_m});
  out.push_back({config_.p_world_shoulder_m, p_world_elbow_, config_.upper_arm_radius_m});
  return out;
}

}  // namespace vfas::humansim
