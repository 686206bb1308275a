#include "humansim/participant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>

#include "humansim/human_sim.h"
#include "tests/support/expect_throw.h"
#include "twin/object_model.h"
#include "twin/twin_scene.h"

namespace vfas::humansim {
namespace {

using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using vfas::test::ThrowsWithMessage;

// The gripper waits at (0.45, 0, 0.35) facing the person, who stands towards +x.
HandoverSite Site() {
  HandoverSite site;
  Matrix3d R;
  R << Vector3d(0, 0, -1), Vector3d(0, 1, 0), Vector3d(1, 0, 0);
  site.T_world_tcp.linear() = R;
  site.T_world_tcp.translation() = Vector3d(0.45, 0.0, 0.35);
  site.u_world_human = Vector3d::UnitX();
  return site;
}

// The target of the script's first approach (motion 1, after the reaction pause).
Isometry3d FirstPresentation(const HandScript& script) {
  if (const auto* a = std::get_if<ApproachMotion>(&script.motions.at(1))) return a->target.T_world_hand;
  return std::get<HesitateMotion>(script.motions.at(1)).target.T_world_hand;
}

TEST(ParticipantTest, EightStudyParticipantsThatDiffer) {
  const std::vector<ParticipantProfile> all = StudyParticipants();
  ASSERT_EQ(all.size(), 8u);
  std::set<std::string> names;
  int left = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].name.front(), 'p');
    EXPECT_EQ(all[i].name.substr(1), std::to_string(i + 1));
    names.insert(all[i].name);
    left += all[i].handedness == Handedness::kLeft;
    for (std::size_t j = 0; j < i; ++j) {
      auto key = [](const ParticipantProfile& p) {
        return std::make_tuple(p.handedness, p.approach_s.min, p.approach_s.max, p.patience_s.min,
                               p.patience_s.max, p.drift_radius_m.min, p.reach_height_m.min,
                               p.reach_distance_m.min, p.hesitate_probability, p.rotate_probability,
                               p.presentations);
      };
      EXPECT_NE(key(all[i]), key(all[j])) << all[i].name << " and " << all[j].name << " are the same person";
    }
  }
  EXPECT_EQ(names.size(), 8u);
  EXPECT_GT(left, 0);
  EXPECT_LT(left, 8);
  EXPECT_EQ(StudyObjects(), (std::vector<std::string>{"bowl", "bottle", "small_box", "mustard"}));
  EXPECT_EQ(StudyParticipant("p3").handedness, Handedness::kLeft);
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>([&] { StudyParticipant("p9"); }, {"p1, p2"}));
}

TEST(ParticipantTest, PlansAreReproducibleFromTheirSeed) {
  const twin::ObjectModel bottle = twin::MakeCatalogObject("bottle");
  const ParticipantProfile p2 = StudyParticipant("p2");
  const HandTrajectory a = MakeHandoverPlan(p2, bottle, Site(), 20.0, 5).Trajectory();
  const HandTrajectory b = MakeHandoverPlan(p2, bottle, Site(), 20.0, 5).Trajectory();
  const HandTrajectory c = MakeHandoverPlan(p2, bottle, Site(), 20.0, 6).Trajectory();
  ASSERT_EQ(a.waypoints().size(), b.waypoints().size());
  for (double t = 0.0; t < 20.0; t += 0.037)
    EXPECT_EQ(a.T_world_hand(t).matrix(), b.T_world_hand(t).matrix()) << t;
  EXPECT_GT((a.T_world_hand(5.0).translation() - c.T_world_hand(5.0).translation()).norm(), 1e-4);
}

TEST(ParticipantTest, EveryParticipantPresentsEveryStudyObjectInFrontOfTheGripperWithinReach) {
  const HandoverSite site = Site();
  const Vector3d p_tcp = site.T_world_tcp.translation(), z_tcp = site.T_world_tcp.rotation().col(2);
  for (const ParticipantProfile& profile : StudyParticipants()) {
    for (const std::string& name : StudyObjects()) {
      const twin::ObjectModel object = twin::MakeCatalogObject(name);
      for (std::uint64_t seed = 0; seed < 3; ++seed) {
        const HandoverPlan plan = MakeHandoverPlan(profile, object, site, 20.0, seed);
        const std::string what = profile.name + " " + name + " seed " + std::to_string(seed);
        EXPECT_EQ(plan.participant, profile.name);
        EXPECT_EQ(plan.hand.handedness, profile.handedness);
        const HandTrajectory path = plan.Trajectory();
        EXPECT_GE(path.end_time_s(), 20.0 - 1e-9) << what;
        // the object's centre at the first presentation: in front of the gripper as drawn
        const Isometry3d present = FirstPresentation(plan.script);
        const Vector3d centre = present * plan.script.p_hand_pivot_m;
        const double ahead = (centre - p_tcp).dot(z_tcp);
        EXPECT_GE(ahead, profile.reach_distance_m.min - 1e-9) << what;
        EXPECT_LE(ahead, profile.reach_distance_m.max + 1e-9) << what;
        EXPECT_TRUE(centre.isApprox(
            present * (plan.grip.T_hand_object * CollisionBounds(object, Isometry3d::Identity()).center()),
            1e-12));
        // palm behind the object facing the gripper; the flat bowl on an upturned palm
        const Vector3d palm_normal = present.rotation().col(2);
        const Vector3d expected_normal = name == "bowl" ? Vector3d(Vector3d::UnitZ()) : Vector3d(-z_tcp);
        EXPECT_GT(palm_normal.dot(expected_normal), std::cos(profile.tilt_rad.max + 1e-6)) << what;
        // the arm reaches the hand all along the script, at most 95 % stretched (sampled every 20 ms)
        const Vector3d wrist_hand = WristInHandFrame(plan.hand);
        const double arm = plan.hand.upper_arm_length_m + plan.hand.forearm_length_m;
        for (double t = 0.0; t <= path.end_time_s(); t += 0.05) {
          const double reach = (path.T_world_hand(t) * wrist_hand - plan.hand.p_world_shoulder_m).norm();
          ASSERT_LT(reach, 0.96 * arm) << what << " at " << t << " s";
        }
      }
    }
  }
}

// A person offers an object with a side the gripper can span facing it: the narrower of the
// object's two horizontal sides lies across the gripper (along its closing axis, the TCP's y),
// up to the drawn roll and tilt, whether the object stands along the fingers (a level gripper)
// or upright on an upturned palm (the 45° waiting pose). Before this held for the first grip
// only: on the palm the mustard showed its 9.7 cm side, wider than the hand opens.
TEST(ParticipantTest, TheNarrowerSideOfTheObjectFacesTheGripper) {
  HandoverSite tilted = Site();
  const Vector3d z_tilted = Vector3d(1.0, 0.0, -1.0).normalized();
  tilted.T_world_tcp.linear() << Vector3d::UnitY().cross(z_tilted), Vector3d::UnitY(), z_tilted;
  ASSERT_NEAR(tilted.T_world_tcp.linear().determinant(), 1.0, 1e-12);
  for (const HandoverSite& site : {Site(), tilted}) {
    const Vector3d y_tcp = site.T_world_tcp.rotation().col(1);
    for (const char* name : {"mustard", "small_box"}) {
      const twin::ObjectModel object = twin::MakeCatalogObject(name);
      const Vector3d size = CollisionBounds(object, Isometry3d::Identity()).sizes();
      const Vector3d narrow_object = size.x() < size.y() ? Vector3d::UnitX() : Vector3d::UnitY();
      for (const ParticipantProfile& profile : StudyParticipants()) {
        for (std::uint64_t seed = 0; seed < 3; ++seed) {
          const HandoverPlan plan = MakeHandoverPlan(profile, object, site, 20.0, seed);
          const Isometry3d present = FirstPresentation(plan.script);
          const Vector3d narrow = present.rotation() * plan.grip.T_hand_object.rotation() * narrow_object;
          const double slack = profile.grip_roll_rad.max + profile.tilt_rad.max + 0.05;
          EXPECT_GT(std::abs(narrow.dot(y_tcp)), std::cos(slack))
              << profile.name << " " << name << " seed " << seed << " (gripper z "
              << site.T_world_tcp.rotation().col(2).transpose() << ")";
        }
      }
    }
  }
}

TEST(ParticipantTest, APlanPlaysInPhysicsWithTheObjectHeldAndClearOfTheRobot) {
  twin::TableConfig no_table;
  no_table.enabled = false;
  twin::TwinScene scene({}, {}, no_table, {});
  twin::SimObject& mustard =
      scene.world().AddObject("mustard", twin::MakeCatalogObject("mustard"), Isometry3d::Identity());
  const HandoverPlan plan = MakeHandoverPlan(StudyParticipant("p5"), mustard.model(), Site(), 20.0, 3);
  HumanSimConfig config;
  config.hand = plan.hand;
  HumanSim human(scene.world(), scene.robot(), mustard, config, plan.grip, plan.Trajectory());
  double worst_m = 0.0;
  bool touched_robot = false;
  for (int step = 0; step < 4000; ++step) {
    scene.world().Step();
    const Isometry3d expected = human.hand().T_world_hand() * plan.grip.T_hand_object;
    worst_m = std::max(worst_m, (mustard.T_world_object().translation() - expected.translation()).norm());
    EXPECT_EQ(human.hand().arm_overreach_m(), 0.0);
    for (const btCollisionObject* h : human.hand().collision_objects()) {
      for (const btCollisionObject* r : scene.robot().colliders())
        touched_robot |= !scene.world().Contacts(h, r).empty();
    }
  }
  EXPECT_LT(worst_m, 0.004);  // the compliant grip lags the hand's accelerations (m a / k)
  EXPECT_FALSE(touched_robot);
  EXPECT_TRUE(human.gripping());
}

TEST(ParticipantTest, RejectsBadProfilesAndSites) {
  const twin::ObjectModel can = twin::MakeCatalogObject("can");
  ParticipantProfile p = StudyParticipant("p1");
  p.hesitate_probability = 1.5;
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { MakeHandoverPlan(p, can, Site(), 20.0, 0); },
      {"hesitate_probability"}));
  p = StudyParticipant("p1");
  p.reach_height_m = {0.1, -0.1};
  EXPECT_TRUE(ThrowsWithMessage<std::invalid_argument>(
      [&] { MakeHandoverPlan(p, can, Site(), 20.0, 0); },
      {"reach_height_m"}));
  HandoverSite vertical = Site();
  vertical.u_world_human = Vector3d::UnitZ();
  EXPECT_THROW(MakeHandoverPlan(StudyParticipant("p1"), can, vertical, 20.0, 0), std::invalid_argument);
  EXPECT_THROW(MakeHandoverPlan(StudyParticipant("p1"), can, Site(), 0.0, 0), std::invalid_argument);
}

}  // namespace
}  // namespace vfas::humansim
