#pragma once

/// @file
/// The twin's physics world: a Bullet multibody dynamics world stepped at a fixed rate, the
/// static scene, free objects, and the visual geometry the cameras draw.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "twin/object_model.h"
#include "twin/shape.h"
#include "twin/twin_config.h"

class btCollisionObject;
class btCollisionShape;
class btMultiBodyDynamicsWorld;
class btRigidBody;

namespace vfas::twin {

/// Collision groups (bit masks) of the bodies in a SimWorld.
enum CollisionGroup : int {
  kGroupStatic = 1 << 0,  ///< table, turntable base, shelves
  kGroupRobot = 1 << 1,
  kGroupObject = 1 << 2,
  kGroupHuman = 1 << 3,
};

/// Something that acts on the world at every physics step (a controller, a script).
class PhysicsListener {
 public:
  virtual ~PhysicsListener() = default;
  /// Called before each step that advances time from `t_s` by `dt_s`.
  virtual void BeforeStep(double t_s, double dt_s) = 0;
  /// Called after each step; the default does nothing.
  virtual void AfterStep(double /*t_s*/) {}
};

/// One shape to draw, attached to a body (or to the world when `body` is null).
struct VisualInstance {
  const btCollisionObject* body = nullptr;
  Eigen::Isometry3d T_body_shape = Eigen::Isometry3d::Identity();  ///< in Bullet's body (COM) frame
  Shape shape;
  std::uint64_t id = 0;  ///< unique in its world, set by SimWorld::AddVisual
};

/// A free rigid object in the world.
class SimObject final {
 public:
  SimObject(std::string name, ObjectModel model, btRigidBody* body,
            const Eigen::Isometry3d& T_com_object);

  const std::string& name() const { return name_; }
  const ObjectModel& model() const { return model_; }
  btRigidBody* body() const { return body_; }

  /// Pose of the object frame in the world.
  Eigen::Isometry3d T_world_object() const;
  /// Velocity of the object frame's origin in the world, m/s.
  Eigen::Vector3d v_world_object() const;
  /// Places the object (teleport) and zeroes its velocity.
  void SetPose(const Eigen::Isometry3d& T_world_object);

 private:
  std::string name_;
  ObjectModel model_;
  btRigidBody* body_;
  Eigen::Isometry3d T_com_object_;
};

/// A contact point between two bodies, world frame.
struct ContactPoint {
  const btCollisionObject* a = nullptr;
  const btCollisionObject* b = nullptr;
  Eigen::Vector3d p_world_on_a;
  Eigen::Vector3d normal_world_on_b;  ///< points from b towards a
  double distance_m = 0.0;            ///< negative when penetrating
  double impulse_ns = 0.0;            ///< normal impulse of the last step, N·s
};

/// The physics world. Deterministic: the same sequence of calls gives bit-identical states.
class SimWorld final {
 public:
  /// Throws std::invalid_argument when the time step or iteration count is out of range.
  explicit SimWorld(const PhysicsConfig& config);
  ~SimWorld();
  SimWorld(const SimWorld&) = delete;
  SimWorld& operator=(const SimWorld&) = delete;

  /// Advances one time step: listeners' BeforeStep, the physics step, listeners' AfterStep.
  void Step();
  /// Steps until `duration_s` more simulated time has passed (rounded to whole steps).
  void StepFor(double duration_s);

  double time_s() const { return static_cast<double>(step_count_) * config_.time_step_s; }
  double time_step_s() const { return config_.time_step_s; }
  std::int64_t step_count() const { return step_count_; }

  /// Registers a listener (not owned; it must outlive the world or be removed first).
  void AddListener(PhysicsListener* listener);
  void RemoveListener(PhysicsListener* listener);

  btMultiBodyDynamicsWorld& bullet() { return *dynamics_world_; }
  const btMultiBodyDynamicsWorld& bullet() const { return *dynamics_world_; }

  /// Builds the collision shape of `parts` in a body frame whose pose relative to the parts'
  /// frame is `T_parts_body` (a compound when there is more than one part). The world owns it.
  btCollisionShape* MakeCollisionShape(const std::vector<Shape>& parts,
                                       const Eigen::Isometry3d& T_parts_body);

  /// Adds the static table.
  void AddTable(const TableConfig& config);
  /// Adds a static box (shelf board, wall) of full edge lengths `size_m` centred at
  /// T_world_box, colliding like the table, drawn in `color`. Returns its collision object.
  /// Throws std::invalid_argument on a size that is not positive and finite, or a non-finite pose.
  const btCollisionObject* AddStaticBox(const Eigen::Vector3d& size_m, const Eigen::Isometry3d& T_world_box,
                                        double friction, Rgba color);

  /// Adds a free object. Its body frame is its centre of mass and principal axes; the
  /// object's own frame (model geometry) sits at T_com_object in it. Throws
  /// std::invalid_argument on a duplicate name, an empty collision set or non-finite pose.
  SimObject& AddObject(const std::string& name, ObjectModel model,
                       const Eigen::Isometry3d& T_world_object);
  /// The object of that name, or nullptr.
  SimObject* FindObject(const std::string& name);
  const std::vector<std::unique_ptr<SimObject>>& objects() const { return objects_; }

  /// The table's collision object, or nullptr when there is none.
  const btCollisionObject* table() const { return table_; }

  /// Adds a visual (its id is assigned here).
  void AddVisual(VisualInstance visual);
  /// Removes every visual attached to `body`. Owners of bodies they add themselves (the human,
  /// the turntable) call it before destroying a body, so no visual outlives its body.
  void RemoveVisuals(const btCollisionObject* body);
  const std::vector<VisualInstance>& visuals() const { return visuals_; }

  /// Contact points of the last step between `a` and any body (b == nullptr) or `b`, with
  /// distance at most `max_distance_m`.
  std::vector<ContactPoint> Contacts(const btCollisionObject* a, const btCollisionObject* b = nullptr,
                                     double max_distance_m = 0.001) const;
  /// The same into `out` (cleared first; its capacity is reused, so per-step callers that keep
  /// a buffer do not allocate).
  void Contacts(const btCollisionObject* a, const btCollisionObject* b, double max_distance_m,
                std::vector<ContactPoint>* out) const;
  /// Whether `a` and `b` (b == nullptr: any body) have a contact point within `max_distance_m`.
  bool Touching(const btCollisionObject* a, const btCollisionObject* b = nullptr,
                double max_distance_m = 0.001) const;
  /// How deep `a` and `b` overlap at their current poses, m (> 0), or 0 when they are apart:
  /// computed from their shapes now (Bullet's contactPairTest), not from the last step's
  /// contacts, so it also sees pairs that ignore each other or a filter keeps apart.
  double Penetration(const btCollisionObject* a, const btCollisionObject* b) const;

 private:
  PhysicsConfig config_;
  std::int64_t step_count_ = 0;
  struct Bullet;
  std::unique_ptr<Bullet> bullet_parts_;
  btMultiBodyDynamicsWorld* dynamics_world_ = nullptr;  // owned by bullet_parts_
  std::vector<PhysicsListener*> listeners_;
  std::vector<std::unique_ptr<SimObject>> objects_;
  std::vector<VisualInstance> visuals_;
  std::uint64_t next_visual_id_ = 1;
  const btCollisionObject* table_ = nullptr;
};

/// Volume of a convex part, m^3 (mesh parts: of the closed mesh, else of its bounding box).
double ShapeVolume(const Shape& shape);

}  // namespace vfas::twin
