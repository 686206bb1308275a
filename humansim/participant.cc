#include "humansim/participant.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

// The shoulder sits this far to the side of the wrist at the first presentation, m.
constexpr double kShoulderBesideWrist = 0.10;
// The start pose: the hand low by the hip, relative to the shoulder, m.
constexpr double kStartBelowShoulder = 0.42;
constexpr double kStartInFront = 0.22;
// Objects lower than this share of their smaller width rest on an upturned palm.
constexpr double kFlatRatio = 0.6;
// Gripper axes closer to vertical than this (|cos|) get objects on an upturned palm.
constexpr double kVerticalGripperCos = 0.7;
// The arm is never more extended than this share of its length; reach is checked this often (s),
// and the shoulder moved this much further than needed (m).
constexpr double kMostExtended = 0.95;
constexpr double kReachCheckStep = 0.02;
constexpr double kReachMargin = 0.005;
// Turning speed of the deliberate turns while waiting, rad/s.
constexpr double kTurnSpeed = 0.5;
// Waiting periods are filled with moves no shorter than this, s.
constexpr double kShortestMove = 0.5;

Matrix3d Columns(const Vector3d& x, const Vector3d& y, const Vector3d& z) {
  Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  return R;
}

Isometry3d Pose(const Matrix3d& R, const Vector3d& p) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  T.translation() = p;
  return T;
}

void CheckProfile(const ParticipantProfile& p, double duration_s) {
  auto fail = [&](const std::string& field, double value) {
    std::ostringstream s;
    s << "ParticipantProfile '" << p.name << "': " << field << " is out of range, got " << value;
    throw std::invalid_argument(s.str());
  };
  auto probability = [](double v) { return std::isfinite(v) && v >= 0.0 && v <= 1.0; };
  if (!probability(p.hesitate_probability)) fail("hesitate_probability", p.hesitate_probability);
  if (!probability(p.rotate_probability)) fail("rotate_probability", p.rotate_probability);
  if (p.presentations < 1) fail("presentations", p.presentations);
  if (!(p.arm_extension.min > 0.0 && p.arm_extension.max <= 1.0))
    fail("arm_extension.min", p.arm_extension.min);
  if (!(p.approach_s.min > 0.0)) fail("approach_s.min", p.approach_s.min);
  if (!(p.patience_s.min > 0.0)) fail("patience_s.min", p.patience_s.min);
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    throw std::invalid_argument("MakeHandoverPlan: duration_s must be > 0, got " +
                                std::to_string(duration_s));
  }
}

// Draws a profile's range, naming the field when it is malformed.
double Draw(const ParticipantProfile& p, const Range& range, const char* field, std::mt19937_64& rng) {
  try {
    return range.Sample(rng);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("ParticipantProfile '" + p.name + "': " + field + " " + e.what());
  }
}

// Builds the episode step by step, drawing from one generator.
class PlanBuilder {
 public:
  PlanBuilder(const ParticipantProfile& profile, const twin::ObjectModel& object, const HandoverSite& site,
              std::uint64_t seed)
      : p_(profile), object_(object), site_(site), rng_(seed) {}

  HandoverPlan Build(double duration_s) {
    HandoverPlan plan;
    plan.participant = p_.name;
    SetUpFrames();
    plan.hand.handedness = p_.handedness;
    plan.hand.hand_scale = Draw(p_, p_.hand_scale, "hand_scale", rng_);
    palm_under_ = ChooseGrip(plan);
    plan.script.p_hand_pivot_m = centre_hand_;

    const Isometry3d present = DrawPresentation();
    PlaceShoulder(plan, present);
    const Isometry3d start =
        Pose(present.rotation(), shoulder_ - kStartBelowShoulder * Vector3d::UnitZ() +
                                     kStartInFront * x_body_ - present.rotation() * centre_hand_);
    plan.script.start.T_world_hand = start;
    plan.script.tremor.rms_m = Range::Fixed(Draw(p_, p_.tremor_rms_m, "tremor_rms_m", rng_));
    Script(plan.script, start, present, duration_s);
    plan.script_seed = rng_();
    FitShoulder(plan);
    return plan;
  }

 private:
  double Uniform(double lo, double hi) { return Range{lo, hi}.Sample(rng_); }
  bool Chance(double probability) { return Uniform(0.0, 1.0) < probability; }

  void SetUpFrames() {
    Vector3d u = site_.u_world_human;
    u.z() = 0.0;
    if (!u.allFinite() || u.norm() < 1e-6) {
      std::ostringstream s;
      s << "HandoverSite: u_world_human must have a horizontal part, got (" << site_.u_world_human.transpose()
        << ")";
      throw std::invalid_argument(s.str());
    }
    if (!site_.T_world_tcp.matrix().allFinite())
      throw std::invalid_argument("HandoverSite: T_world_tcp is not finite");
    u_human_ = u.normalized();
    x_body_ = -u_human_;
    y_body_ = Vector3d::UnitZ().cross(x_body_);
    side_ = p_.handedness == Handedness::kRight ? -1.0 : 1.0;  // the holding arm's side, along y_body
  }

  // Chooses how the object sits in the hand; returns whether it rests on an upturned palm.
  bool ChooseGrip(HandoverPlan& plan) {
    const Eigen::AlignedBox3d bounds = CollisionBounds(object_, Isometry3d::Identity());
    const Vector3d size = bounds.sizes();
    const Vector3d z_tcp = site_.T_world_tcp.rotation().col(2);
    const bool palm_under =
        size.z() < kFlatRatio * std::min(size.x(), size.y()) || std::abs(z_tcp.z()) > kVerticalGripperCos;
    // upright on the palm, its narrower side across the fingers, facing the gripper (a person
    // offers a side the robot's hand can span: the mustard's 6.7 cm, not its 9.7 cm)
    Matrix3d R_hand_object = Matrix3d::Identity();
    if (size.x() > size.y()) {
      R_hand_object = Eigen::AngleAxisd(0.5 * std::numbers::pi, Vector3d::UnitZ()).toRotationMatrix();
    }
    if (!palm_under) {
      // standing along the fingers, its wider side along the palm normal, so the narrower one
      // faces the gripper
      R_hand_object = size.x() >= size.y() ? Columns(Vector3d::UnitZ(), -Vector3d::UnitY(), Vector3d::UnitX())
                                           : Columns(Vector3d::UnitY(), Vector3d::UnitZ(), Vector3d::UnitX());
    }
    const double roll = Draw(p_, p_.grip_roll_rad, "grip_roll_rad", rng_);
    R_hand_object = Eigen::AngleAxisd(roll, Vector3d::UnitZ()).toRotationMatrix() * R_hand_object;
    plan.grip = ComputeGrip(plan.hand, object_, R_hand_object);
    centre_hand_ = plan.grip.T_hand_object * bounds.center();
    return palm_under;
  }

  // A presentation pose of the hand: the object's centre in front of the gripper, the palm
  // behind it facing the gripper (or under it, facing up), tilted at random.
  Isometry3d DrawPresentation() {
    const Isometry3d& T_tcp = site_.T_world_tcp;
    const Vector3d p_object =
        T_tcp.translation() +
        Draw(p_, p_.reach_distance_m, "reach_distance_m", rng_) * T_tcp.rotation().col(2) +
        Draw(p_, p_.reach_height_m, "reach_height_m", rng_) * Vector3d::UnitZ() +
        Draw(p_, p_.reach_lateral_m, "reach_lateral_m", rng_) * y_body_;
    // fingers of an upturned palm point across the body, away from the holding arm's side
    const Vector3d across = -side_ * y_body_;
    Vector3d z_hand = palm_under_ ? Vector3d::UnitZ() : Vector3d(-T_tcp.rotation().col(2));
    Vector3d x_hand = palm_under_ ? across : Vector3d::UnitZ();
    x_hand = (x_hand - x_hand.dot(z_hand) * z_hand).normalized();
    Matrix3d R = Columns(x_hand, z_hand.cross(x_hand), z_hand);
    const double tilt = Draw(p_, p_.tilt_rad, "tilt_rad", rng_);
    const double azimuth = Uniform(0.0, 2.0 * std::numbers::pi);
    const Vector3d axis = std::cos(azimuth) * x_body_ + std::sin(azimuth) * y_body_;
    R = Eigen::AngleAxisd(tilt, axis).toRotationMatrix() * R;
    return Pose(R, p_object - R * centre_hand_);
  }

  // Puts the shoulder where the arm reaches the first presentation with the drawn extension.
  void PlaceShoulder(HandoverPlan& plan, const Isometry3d& present) {
    const Vector3d wrist = present * WristInHandFrame(plan.hand);
    const double arm = plan.hand.upper_arm_length_m + plan.hand.forearm_length_m;
    const double reach = Draw(p_, p_.arm_extension, "arm_extension", rng_) * arm;
    const double above = present.translation().z() + (present.rotation() * centre_hand_).z() +
                         Draw(p_, p_.shoulder_above_m, "shoulder_above_m", rng_) - wrist.z();
    const double beside = side_ * kShoulderBesideWrist;
    const double behind = std::sqrt(std::max(reach * reach - above * above - beside * beside, 0.05 * 0.05));
    shoulder_ = wrist + above * Vector3d::UnitZ() + behind * u_human_ + beside * y_body_;
    plan.hand.p_world_shoulder_m = shoulder_;
    plan.hand.elbow_direction_world = (-Vector3d::UnitZ() + 0.5 * side_ * y_body_).normalized();
  }

  // Moves the shoulder towards the hand until the arm reaches every pose of the expanded script
  // at most kMostExtended stretched (drifts and turns wander beyond the first presentation).
  static void FitShoulder(HandoverPlan& plan) {
    const HandTrajectory path = plan.Trajectory();
    const Vector3d wrist_hand = WristInHandFrame(plan.hand);
    const double most = kMostExtended * (plan.hand.upper_arm_length_m + plan.hand.forearm_length_m);
    for (int attempt = 0; attempt < 10; ++attempt) {
      Vector3d farthest = plan.hand.p_world_shoulder_m;
      for (double t = 0.0; t <= path.end_time_s(); t += kReachCheckStep) {
        const Vector3d wrist = path.T_world_hand(t) * wrist_hand;
        if ((wrist - plan.hand.p_world_shoulder_m).norm() >
            (farthest - plan.hand.p_world_shoulder_m).norm()) {
          farthest = wrist;
        }
      }
      const Vector3d to_farthest = farthest - plan.hand.p_world_shoulder_m;
      if (to_farthest.norm() <= most) return;
      plan.hand.p_world_shoulder_m += (to_farthest.norm() - most + kReachMargin) * to_farthest.normalized();
    }
  }

  void Add(HandMotion motion, double duration_s) {
    script_->motions.push_back(std::move(motion));
    t_s_ += duration_s;
  }

  void AddApproach(const Isometry3d& target) {
    const double duration = Draw(p_, p_.approach_s, "approach_s", rng_);
    if (Chance(p_.hesitate_probability)) {
      HesitateMotion m;
      m.target.T_world_hand = target;
      m.duration_s = Range::Fixed(duration);
      m.stop_fraction = Range::Fixed(Uniform(0.35, 0.65));
      m.pause_s = Range::Fixed(Uniform(0.4, 1.2));
      Add(m, duration + m.pause_s.min);
    } else {
      ApproachMotion m;
      m.target.T_world_hand = target;
      m.duration_s = Range::Fixed(duration);
      Add(m, duration);
    }
  }

  // Waits until `until_s`: drifting, with the odd deliberate turn.
  void Wait(double until_s) {
    while (t_s_ < until_s - 1e-9) {
      const double remaining = until_s - t_s_;
      if (remaining < kShortestMove) {
        Add(HoldMotion{Range::Fixed(remaining)}, remaining);
        return;
      }
      if (Chance(p_.rotate_probability)) {
        RotateMotion m;
        m.axis_world = Vector3d(Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1));
        if (m.axis_world.norm() < 1e-3) m.axis_world = Vector3d::UnitZ();
        const double angle =
            Draw(p_, p_.rotate_angle_rad, "rotate_angle_rad", rng_) * (Chance(0.5) ? 1.0 : -1.0);
        m.angle_rad = Range::Fixed(angle);
        const double duration = std::min(remaining, std::max(kShortestMove, std::abs(angle) / kTurnSpeed));
        m.duration_s = Range::Fixed(duration);
        Add(m, duration);
        continue;
      }
      DriftMotion m;
      double duration = std::min(remaining, Uniform(1.5, 3.0));
      if (remaining - duration < kShortestMove) duration = remaining;
      m.duration_s = Range::Fixed(duration);
      m.radius_m = Range::Fixed(Draw(p_, p_.drift_radius_m, "drift_radius_m", rng_));
      m.angle_rad = Range::Fixed(Draw(p_, p_.drift_angle_rad, "drift_angle_rad", rng_));
      Add(m, duration);
    }
  }

  void Script(HandScript& script, const Isometry3d& start, const Isometry3d& first, double duration_s) {
    script_ = &script;
    const double reaction = Draw(p_, p_.reaction_s, "reaction_s", rng_);
    Add(HoldMotion{Range::Fixed(reaction)}, reaction);
    AddApproach(first);
    for (int k = 0; k < p_.presentations && t_s_ < duration_s - 1e-9; ++k) {
      Wait(std::min(duration_s, t_s_ + Draw(p_, p_.patience_s, "patience_s", rng_)));
      if (t_s_ >= duration_s - 1e-9) break;
      if (k + 1 < p_.presentations) {
        // re-present: pull back a little, pause, present again
        RetreatMotion back;
        back.distance_m = Range::Fixed(Uniform(0.08, 0.15));
        back.lower_m = Range::Fixed(0.03);
        back.duration_s = Range::Fixed(0.8);
        Add(back, 0.8);
        const double pause = Uniform(0.3, 0.8);
        Add(HoldMotion{Range::Fixed(pause)}, pause);
        AddApproach(DrawPresentation());
      } else {
        // give up: back to the start
        ApproachMotion m;
        m.target.T_world_hand = start;
        m.duration_s = Range::Fixed(Draw(p_, p_.approach_s, "approach_s", rng_));
        Add(m, m.duration_s.min);
      }
    }
    if (t_s_ < duration_s - 1e-9) Add(HoldMotion{Range::Fixed(duration_s - t_s_)}, duration_s - t_s_);
  }

  const ParticipantProfile& p_;
  const twin::ObjectModel& object_;
  const HandoverSite& site_;
  std::mt19937_64 rng_;
  Vector3d u_human_ = Vector3d::UnitX(), x_body_ = -Vector3d::UnitX(), y_body_ = -Vector3d::UnitY();
  double side_ = -1.0;
  bool palm_under_ = false;
  Vector3d centre_hand_ = Vector3d::Zero();  // the object's bounds centre in the hand frame
  Vector3d shoulder_ = Vector3d::Zero();
  HandScript* script_ = nullptr;
  double t_s_ = 0.0;
};

}  // namespace

std::vector<ParticipantProfile> StudyParticipants() {
  std::vector<ParticipantProfile> all(8);
  // p1: quick and steady, presents close to the seed point, patient
  ParticipantProfile& p1 = all[0];
  p1.name = "p1";
  p1.hand_scale = {1.0, 1.05};
  p1.approach_s = {0.9, 1.2};
  p1.hesitate_probability = 0.05;
  p1.reach_distance_m = {0.13, 0.16};
  p1.reach_height_m = {-0.02, 0.02};
  p1.drift_radius_m = {0.003, 0.006};
  p1.drift_angle_rad = {0.01, 0.03};
  p1.rotate_probability = 0.1;
  p1.rotate_angle_rad = {0.1, 0.2};
  p1.patience_s = {8.0, 10.0};
  p1.tremor_rms_m = {0.0007, 0.001};
  // p2: slow, restless, impatient; turns the object a lot
  ParticipantProfile& p2 = all[1];
  p2.name = "p2";
  p2.approach_s = {2.0, 2.8};
  p2.hesitate_probability = 0.3;
  p2.reach_distance_m = {0.15, 0.20};
  p2.reach_height_m = {-0.05, 0.0};
  p2.drift_radius_m = {0.015, 0.03};
  p2.drift_angle_rad = {0.05, 0.10};
  p2.rotate_probability = 0.5;
  p2.rotate_angle_rad = {0.3, 0.6};
  p2.patience_s = {3.0, 4.5};
  p2.presentations = 4;
  // p3: left-handed, presents high
  ParticipantProfile& p3 = all[2];
  p3.name = "p3";
  p3.handedness = Handedness::kLeft;
  p3.hand_scale = {0.93, 0.98};
  p3.approach_s = {1.3, 1.8};
  p3.reach_height_m = {0.03, 0.07};
  p3.shoulder_above_m = {0.10, 0.20};
  p3.drift_radius_m = {0.008, 0.015};
  p3.patience_s = {5.0, 7.0};
  // p4: hesitant, presents low
  ParticipantProfile& p4 = all[3];
  p4.name = "p4";
  p4.approach_s = {1.6, 2.2};
  p4.hesitate_probability = 0.8;
  p4.reach_height_m = {-0.07, -0.03};
  p4.shoulder_above_m = {0.25, 0.35};
  p4.drift_radius_m = {0.005, 0.01};
  p4.patience_s = {6.0, 9.0};
  // p5: left-handed, fast, reaches far and turns the object often
  ParticipantProfile& p5 = all[4];
  p5.name = "p5";
  p5.handedness = Handedness::kLeft;
  p5.hand_scale = {1.02, 1.08};
  p5.approach_s = {0.8, 1.1};
  p5.hesitate_probability = 0.1;
  p5.reach_distance_m = {0.17, 0.22};
  p5.arm_extension = {0.85, 0.92};
  p5.drift_radius_m = {0.01, 0.02};
  p5.rotate_probability = 0.6;
  p5.rotate_angle_rad = {0.3, 0.6};
  p5.patience_s = {4.0, 6.0};
  // p6: stands close and keeps very still
  ParticipantProfile& p6 = all[5];
  p6.name = "p6";
  p6.reach_distance_m = {0.11, 0.14};
  p6.arm_extension = {0.65, 0.75};
  p6.drift_radius_m = {0.002, 0.004};
  p6.drift_angle_rad = {0.005, 0.015};
  p6.rotate_probability = 0.05;
  p6.patience_s = {10.0, 12.0};
  p6.tremor_rms_m = {0.0006, 0.0009};
  // p7: slow and shaky, small hands, patient
  ParticipantProfile& p7 = all[6];
  p7.name = "p7";
  p7.hand_scale = {0.88, 0.94};
  p7.approach_s = {2.2, 3.0};
  p7.hesitate_probability = 0.4;
  p7.drift_radius_m = {0.006, 0.012};
  p7.patience_s = {9.0, 12.0};
  p7.tremor_rms_m = {0.0013, 0.0018};
  // p8: left-handed and restless, re-presents often and wide
  ParticipantProfile& p8 = all[7];
  p8.name = "p8";
  p8.handedness = Handedness::kLeft;
  p8.approach_s = {1.0, 1.5};
  p8.reach_lateral_m = {-0.06, 0.06};
  p8.drift_radius_m = {0.02, 0.035};
  p8.drift_angle_rad = {0.06, 0.12};
  p8.rotate_probability = 0.4;
  p8.patience_s = {2.5, 3.5};
  p8.presentations = 5;
  return all;
}

ParticipantProfile StudyParticipant(const std::string& name) {
  std::string names;
  for (const ParticipantProfile& p : StudyParticipants()) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw std::invalid_argument("StudyParticipant: no participant '" + name + "' (known: " + names + ")");
}

std::vector<std::string> StudyObjects() { return {"bowl", "bottle", "small_box", "mustard"}; }

HandoverPlan MakeHandoverPlan(const ParticipantProfile& profile, const twin::ObjectModel& object,
                              const HandoverSite& site, double duration_s, std::uint64_t seed) {
  CheckProfile(profile, duration_s);
  return PlanBuilder(profile, object, site, seed).Build(duration_s);
}

}  // namespace vfas::humansim
