#include "twin/sim_world.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include <btBulletDynamicsCommon.h>
#include <BulletCollision/CollisionShapes/btConvexHullShape.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>

#include "twin/bullet_conversions.h"

namespace vfas::twin {

using internal::ToBullet;
using internal::ToEigen;

namespace {

// Collision margin for a convex part: Bullet's default 4 cm would swallow a finger, so use a
// few millimetres, and never more than a tenth of the part's smallest dimension.
// Below these speeds for 2 s an object falls asleep. Far below Bullet's defaults (0.8 m/s,
// 1 rad/s), which would put a slowly carried or turning object to sleep.
constexpr double kSleepLinearSpeedMps = 0.002;
constexpr double kSleepAngularSpeedRadps = 0.01;

constexpr double kHullMarginM = 0.0005;

double MarginFor(double smallest_dimension_m) {
  return std::clamp(0.1 * smallest_dimension_m, 0.0002, 0.002);
}

std::unique_ptr<btCollisionShape> MakeConvexShape(const Shape& part) {
  switch (part.kind) {
    case ShapeKind::kBox: {
      auto box = std::make_unique<btBoxShape>(ToBullet(part.half_extents_m));
      box->setMargin(MarginFor(2.0 * part.half_extents_m.minCoeff()));
      return box;
    }
    case ShapeKind::kSphere:
      return std::make_unique<btSphereShape>(part.radius_m);
    case ShapeKind::kCylinder: {
      auto cylinder = std::make_unique<btCylinderShapeZ>(
          btVector3(part.radius_m, part.radius_m, 0.5 * part.length_m));
      cylinder->setMargin(MarginFor(std::min(2.0 * part.radius_m, part.length_m)));
      return cylinder;
    }
    case ShapeKind::kCapsule:
      return std::make_unique<btCapsuleShapeZ>(part.radius_m, part.length_m);
    case ShapeKind::kMesh: {
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Eigen::Vector3f& v : part.mesh->vertices) hull->addPoint(btVector3(v.x(), v.y(), v.z()), false);
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      // a hull's margin lies outside its points (unlike a box's or a cylinder's): keep it thin so
      // the object rests where its geometry says
      hull->setMargin(kHullMarginM);
      return hull;
    }
  }
  throw std::logic_error("MakeConvexShape: unknown shape kind");
}

void CheckShape(const Shape& part) {
  auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  bool ok = true;
  switch (part.kind) {
    case ShapeKind::kBox:
      ok = part.half_extents_m.allFinite() && (part.half_extents_m.array() > 0.0).all();
      break;
    case ShapeKind::kSphere:
      ok = positive(part.radius_m);
      break;
    case ShapeKind::kCylinder:
    case ShapeKind::kCapsule:
      ok = positive(part.radius_m) && (part.kind == ShapeKind::kCapsule ? part.length_m >= 0.0
                                                                          : positive(part.length_m));
      break;
    case ShapeKind::kMesh:
      ok = part.mesh && part.mesh->vertices.size() >= 4;
      break;
  }
  if (!ok || !part.T_body_shape.matrix().allFinite()) {
    std::ostringstream s;
    s << "SimWorld: invalid collision part (kind " << static_cast<int>(part.kind) << ", half extents "
      << part.half_extents_m.transpose() << ", radius " << part.radius_m << ", length "
      << part.length_m << ")";
    throw std::invalid_argument(s.str());
  }
}

}  // namespace

double ShapeVolume(const Shape& shape) {
  constexpr double kPi = std::numbers::pi;
  switch (shape.kind) {
    case ShapeKind::kBox:
      return 8.0 * shape.half_extents_m.prod();
    case ShapeKind::kSphere:
      return 4.0 / 3.0 * kPi * std::pow(shape.radius_m, 3);
    case ShapeKind::kCylinder:
      return kPi * shape.radius_m * shape.radius_m * shape.length_m;
    case ShapeKind::kCapsule:
      return kPi * shape.radius_m * shape.radius_m * shape.length_m +
             4.0 / 3.0 * kPi * std::pow(shape.radius_m, 3);
    case ShapeKind::kMesh: {
      const TriangleMesh& m = *shape.mesh;
      double six_volume = 0.0;
      for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
        const Eigen::Vector3d a = m.vertices[m.indices[t]].cast<double>();
        const Eigen::Vector3d b = m.vertices[m.indices[t + 1]].cast<double>();
        const Eigen::Vector3d c = m.vertices[m.indices[t + 2]].cast<double>();
        six_volume += a.dot(b.cross(c));
      }
      if (six_volume > 0.0) return six_volume / 6.0;
      Eigen::AlignedBox3f bounds;
      for (const Eigen::Vector3f& v : m.vertices) bounds.extend(v);
      return bounds.isEmpty() ? 0.0 : static_cast<double>(bounds.volume());
    }
  }
  return 0.0;
}

// ---------------------------------------------------------------------------------------------
// SimObject

SimObject::SimObject(std::string name, ObjectModel model, btRigidBody* body,
                     const Eigen::Isometry3d& T_com_object)
    : name_(std::move(name)), model_(std::move(model)), body_(body), T_com_object_(T_com_object) {}

Eigen::Isometry3d SimObject::T_world_object() const {
  return ToEigen(body_->getWorldTransform()) * T_com_object_;
}

Eigen::Vector3d SimObject::v_world_object() const {
  const Eigen::Vector3d r_world = ToEigen(body_->getWorldTransform().getBasis()) *
                                  T_com_object_.translation();
  return ToEigen(body_->getLinearVelocity()) + ToEigen(body_->getAngularVelocity()).cross(r_world);
}

void SimObject::SetPose(const Eigen::Isometry3d& T_world_object) {
  const btTransform T = ToBullet(T_world_object * T_com_object_.inverse());
  body_->setWorldTransform(T);
  body_->getMotionState()->setWorldTransform(T);
  body_->setLinearVelocity(btVector3(0, 0, 0));
  body_->setAngularVelocity(btVector3(0, 0, 0));
  body_->activate(true);
}

// ---------------------------------------------------------------------------------------------
// SimWorld

struct SimWorld::Bullet {
  btDefaultCollisionConfiguration collision_configuration;
  btCollisionDispatcher dispatcher{&collision_configuration};
  btDbvtBroadphase broadphase;
  btMultiBodyConstraintSolver solver;
  btMultiBodyDynamicsWorld world{&dispatcher, &broadphase, &solver, &collision_configuration};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMotionState>> motion_states;
  std::vector<std::unique_ptr<btCollisionObject>> bodies;
};

SimWorld::SimWorld(const PhysicsConfig& config) : config_(config) {
  if (!(std::isfinite(config.time_step_s) && config.time_step_s >= 1e-5 &&
        config.time_step_s <= 0.02)) {
    std::ostringstream s;
    s << "SimWorld: time_step_s must be in [1e-5, 0.02] s, got " << config.time_step_s;
    throw std::invalid_argument(s.str());
  }
  if (config.solver_iterations < 1 || config.solver_iterations > 10000) {
    throw std::invalid_argument("SimWorld: solver_iterations must be in [1, 10000], got " +
                                std::to_string(config.solver_iterations));
  }
  if (!config.gravity_mps2.allFinite()) {
    throw std::invalid_argument("SimWorld: gravity must be finite");
  }
  bullet_parts_ = std::make_unique<Bullet>();
  dynamics_world_ = &bullet_parts_->world;
  dynamics_world_->setGravity(ToBullet(config.gravity_mps2));
  btContactSolverInfo& info = dynamics_world_->getSolverInfo();
  info.m_numIterations = config.solver_iterations;
  info.m_splitImpulse = true;
  info.m_erp2 = 0.2;
  info.m_globalCfm = 0.0;
}

SimWorld::~SimWorld() {
  // Bodies first (the world references them), then constraints and multibodies added by
  // others have been removed by their owners before the world dies.
  for (auto& body : bullet_parts_->bodies) {
    if (auto* rigid = btRigidBody::upcast(body.get())) {
      dynamics_world_->removeRigidBody(rigid);
    } else {
      dynamics_world_->removeCollisionObject(body.get());
    }
  }
}

void SimWorld::Step() {
  const double t = time_s();
  for (PhysicsListener* l : listeners_) l->BeforeStep(t, config_.time_step_s);
  // A fixed step: maxSubSteps = 0 advances by exactly time_step_s.
  dynamics_world_->stepSimulation(config_.time_step_s, 0, config_.time_step_s);
  ++step_count_;
  for (PhysicsListener* l : listeners_) l->AfterStep(time_s());
}

void SimWorld::StepFor(double duration_s) {
  if (!std::isfinite(duration_s) || duration_s < 0.0) {
    throw std::invalid_argument("SimWorld::StepFor: duration must be finite and >= 0, got " +
                                std::to_string(duration_s));
  }
  const auto steps = static_cast<std::int64_t>(std::llround(duration_s / config_.time_step_s));
  for (std::int64_t i = 0; i < steps; ++i) Step();
}

void SimWorld::AddListener(PhysicsListener* listener) { listeners_.push_back(listener); }

void SimWorld::RemoveListener(PhysicsListener* listener) {
  listeners_.erase(std::remove(listeners_.begin(), listeners_.end(), listener), listeners_.end());
}

btCollisionShape* SimWorld::MakeCollisionShape(const std::vector<Shape>& parts,
                                               const Eigen::Isometry3d& T_parts_body) {
  if (parts.empty()) throw std::invalid_argument("SimWorld: a body needs at least one collision part");
  for (const Shape& part : parts) CheckShape(part);
  const Eigen::Isometry3d T_body_parts = T_parts_body.inverse();
  auto& owned = bullet_parts_->shapes;
  if (parts.size() == 1 && (T_body_parts * parts[0].T_body_shape).isApprox(Eigen::Isometry3d::Identity())) {
    owned.push_back(MakeConvexShape(parts[0]));
    return owned.back().get();
  }
  auto compound = std::make_unique<btCompoundShape>(/*enableDynamicAabbTree=*/parts.size() > 8,
                                                    static_cast<int>(parts.size()));
  for (const Shape& part : parts) {
    owned.push_back(MakeConvexShape(part));
    compound->addChildShape(ToBullet(T_body_parts * part.T_body_shape), owned.back().get());
  }
  owned.push_back(std::move(compound));
  return owned.back().get();
}

void SimWorld::AddTable(const TableConfig& config) {
  if (!config.enabled) return;
  if (table_) throw std::logic_error("SimWorld::AddTable: the world has a table already");
  if (!config.size_m.allFinite() || (config.size_m.array() <= 0.0).any() ||
      !config.top_center_m.allFinite()) {
    std::ostringstream s;
    s << "SimWorld: table size must be positive and finite, got " << config.size_m.transpose();
    throw std::invalid_argument(s.str());
  }
  Eigen::Isometry3d T_world_table = Eigen::Isometry3d::Identity();
  T_world_table.translation() = config.top_center_m - Eigen::Vector3d(0, 0, 0.5 * config.size_m.z());
  table_ = AddStaticBox(config.size_m, T_world_table, config.friction, config.color);
}

const btCollisionObject* SimWorld::AddStaticBox(const Eigen::Vector3d& size_m, const Eigen::Isometry3d& T_world_box,
                                                double friction, Rgba color) {
  if (!size_m.allFinite() || (size_m.array() <= 0.0).any() || !T_world_box.matrix().allFinite()) {
    std::ostringstream s;
    s << "SimWorld: static box size must be positive and finite and its pose finite, got size "
      << size_m.transpose();
    throw std::invalid_argument(s.str());
  }
  const Shape box = Shape::Box(0.5 * size_m, Eigen::Isometry3d::Identity(), color);
  btCollisionShape* shape = MakeCollisionShape({box}, Eigen::Isometry3d::Identity());
  auto body = std::make_unique<btCollisionObject>();
  body->setCollisionShape(shape);
  body->setWorldTransform(ToBullet(T_world_box));
  body->setFriction(friction);
  body->setRollingFriction(0.0005);
  dynamics_world_->addCollisionObject(body.get(), kGroupStatic,
                                      kGroupRobot | kGroupObject | kGroupHuman);
  const btCollisionObject* added = body.get();
  AddVisual({added, Eigen::Isometry3d::Identity(), box});
  bullet_parts_->bodies.push_back(std::move(body));
  return added;
}

SimObject& SimWorld::AddObject(const std::string& name, ObjectModel model,
                               const Eigen::Isometry3d& T_world_object) {
  if (FindObject(name)) throw std::invalid_argument("SimWorld: duplicate object name '" + name + "'");
  if (!T_world_object.matrix().allFinite()) {
    throw std::invalid_argument("SimWorld: object '" + name + "' has a non-finite pose");
  }
  if (model.collision.empty()) {
    throw std::invalid_argument("SimWorld: object '" + name + "' has no collision parts");
  }
  if (!(std::isfinite(model.mass_kg) && model.mass_kg > 0.0)) {
    throw std::invalid_argument("SimWorld: object '" + name + "' needs a positive mass, got " +
                                std::to_string(model.mass_kg));
  }
  for (const Shape& part : model.collision) CheckShape(part);

  // centre of mass and principal axes of the parts, each part's mass by its volume
  btCompoundShape scratch(false, static_cast<int>(model.collision.size()));
  std::vector<std::unique_ptr<btCollisionShape>> scratch_parts;
  std::vector<btScalar> masses;
  double total_volume = 0.0;
  for (const Shape& part : model.collision) total_volume += ShapeVolume(part);
  for (const Shape& part : model.collision) {
    scratch_parts.push_back(MakeConvexShape(part));
    scratch.addChildShape(ToBullet(part.T_body_shape), scratch_parts.back().get());
    masses.push_back(total_volume > 0.0 ? model.mass_kg * ShapeVolume(part) / total_volume
                                        : model.mass_kg / static_cast<double>(model.collision.size()));
  }
  btTransform T_object_com;
  btVector3 inertia;
  scratch.calculatePrincipalAxisTransform(masses.data(), T_object_com, inertia);
  const Eigen::Isometry3d T_object_com_e = ToEigen(T_object_com);

  btCollisionShape* shape = MakeCollisionShape(model.collision, T_object_com_e);
  const btTransform T_world_com = ToBullet(T_world_object * T_object_com_e);
  auto motion_state = std::make_unique<btDefaultMotionState>(T_world_com);
  btRigidBody::btRigidBodyConstructionInfo info(model.mass_kg, motion_state.get(), shape, inertia);
  info.m_friction = model.friction;
  info.m_rollingFriction = model.rolling_friction;
  info.m_spinningFriction = model.rolling_friction;
  info.m_restitution = model.restitution;
  auto body = std::make_unique<btRigidBody>(info);
  // An object that has rested for 2 s sleeps (leaves the solver) until something moving touches
  // it: the robot, a human hand, a turntable (Bullet wakes what active or kinematic bodies touch).
  body->setSleepingThresholds(kSleepLinearSpeedMps, kSleepAngularSpeedRadps);
  dynamics_world_->addRigidBody(body.get(), kGroupObject,
                                kGroupStatic | kGroupRobot | kGroupObject | kGroupHuman);

  const Eigen::Isometry3d T_com_object = T_object_com_e.inverse();
  for (const Shape& v : model.visual) AddVisual({body.get(), T_com_object * v.T_body_shape, v});
  objects_.push_back(std::make_unique<SimObject>(name, std::move(model), body.get(), T_com_object));
  bullet_parts_->motion_states.push_back(std::move(motion_state));
  bullet_parts_->bodies.push_back(std::move(body));
  return *objects_.back();
}

SimObject* SimWorld::FindObject(const std::string& name) {
  for (auto& o : objects_) {
    if (o->name() == name) return o.get();
  }
  return nullptr;
}

void SimWorld::AddVisual(VisualInstance visual) {
  visual.id = next_visual_id_++;
  visuals_.push_back(std::move(visual));
}

void SimWorld::RemoveVisuals(const btCollisionObject* body) {
  std::erase_if(visuals_, [body](const VisualInstance& v) { return v.body == body; });
}

namespace {

// Calls visit(manifold point, b is body0) for each contact point of the last step between `a`
// and `b` (any body when null) within `max_distance_m`; stops when visit returns false.
template <typename Visit>
void ForEachContact(const btDispatcher& dispatcher, const btCollisionObject* a, const btCollisionObject* b,
                    double max_distance_m, Visit&& visit) {
  for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = const_cast<btDispatcher&>(dispatcher).getManifoldByIndexInternal(m);
    const btCollisionObject* b0 = manifold->getBody0();
    const btCollisionObject* b1 = manifold->getBody1();
    bool flipped = false;
    if (b0 == a && (b == nullptr || b1 == b)) {
      flipped = false;
    } else if (b1 == a && (b == nullptr || b0 == b)) {
      flipped = true;
    } else {
      continue;
    }
    for (int c = 0; c < manifold->getNumContacts(); ++c) {
      const btManifoldPoint& p = manifold->getContactPoint(c);
      if (p.getDistance() > max_distance_m) continue;
      if (!visit(p, flipped ? b0 : b1, flipped)) return;
    }
  }
}

}  // namespace

std::vector<ContactPoint> SimWorld::Contacts(const btCollisionObject* a, const btCollisionObject* b,
                                             double max_distance_m) const {
  std::vector<ContactPoint> out;
  Contacts(a, b, max_distance_m, &out);
  return out;
}

void SimWorld::Contacts(const btCollisionObject* a, const btCollisionObject* b, double max_distance_m,
                        std::vector<ContactPoint>* out) const {
  out->clear();
  ForEachContact(bullet_parts_->dispatcher, a, b, max_distance_m,
                 [&](const btManifoldPoint& p, const btCollisionObject* other, bool flipped) {
                   ContactPoint cp;
                   cp.a = a;
                   cp.b = other;
                   cp.p_world_on_a = ToEigen(flipped ? p.getPositionWorldOnB() : p.getPositionWorldOnA());
                   cp.normal_world_on_b = ToEigen(flipped ? -p.m_normalWorldOnB : p.m_normalWorldOnB);
                   cp.distance_m = p.getDistance();
                   cp.impulse_ns = p.getAppliedImpulse();
                   out->push_back(cp);
                   return true;
                 });
}

double SimWorld::Penetration(const btCollisionObject* a, const btCollisionObject* b) const {
  struct Deepest : btCollisionWorld::ContactResultCallback {
    double depth = 0.0;
    btScalar addSingleResult(btManifoldPoint& p, const btCollisionObjectWrapper*, int, int,
                             const btCollisionObjectWrapper*, int, int) override {
      depth = std::max(depth, -static_cast<double>(p.getDistance()));
      return 0;
    }
  };
  Deepest deepest;
  // contactPairTest only reads the objects; Bullet's signature is not const-correct
  dynamics_world_->contactPairTest(const_cast<btCollisionObject*>(a), const_cast<btCollisionObject*>(b), deepest);
  return deepest.depth;
}

bool SimWorld::Touching(const btCollisionObject* a, const btCollisionObject* b, double max_distance_m) const {
  bool touching = false;
  ForEachContact(bullet_parts_->dispatcher, a, b, max_distance_m,
                 [&](const btManifoldPoint&, const btCollisionObject*, bool) {
                   touching = true;
                   return false;
                 });
  return touching;
}

}  // namespace vfas::twin
