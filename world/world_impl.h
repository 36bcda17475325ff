// World's insides (world/*.cpp only): the Bullet world, the bodies by id and
// the per-substep hooks, shared by world.cpp (actors, ticks, queries) and
// world_statics.cpp (the town's static bodies).
#pragma once

#include <BulletDynamics/Vehicle/btRaycastVehicle.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <map>
#include <memory>
#include <vector>

#include "world/world.h"

namespace dt::world_detail {

constexpr double kClearance = 0.26;  // chassis box bottom above the road at rest
constexpr double kSuspensionRest = 0.30;
constexpr double kSuspensionStiffness = 22.0;  // per unit mass (Bullet's convention)
constexpr double kAirDensity = 1.2;
constexpr double kRollingResistance = 0.013;
constexpr double kDryGrip = 1.0;  // tyre-road friction coefficient on dry asphalt

// Tyre grip falls on wet asphalt (roughly mu 1.0 dry to 0.65 flooded).
inline double gripFactor(const Weather& w) {
  const double wet = std::max(w.wetness, w.precipitation_deposits) / 100.0;
  return 1.0 - 0.35 * std::clamp(wet, 0.0, 1.0);
}

// Collision groups. Bit 1 is Bullet's DefaultFilter, which ray tests (the
// vehicles' wheel rays, sensors) use: everything must accept it.
constexpr int kGroupRay = 1, kGroupVehicle = 2, kGroupWalker = 4, kGroupStatic = 8;

// A Town's static collision shapes, built once per Town and shared by all of
// its Worlds (forks included): Bullet only reads a shape while stepping.
struct StaticColliders {
  struct Item {
    btCollisionShape* shape;
    btTransform transform;
    ActorKind kind;
    int index;
  };
  std::unique_ptr<btTriangleMesh> kerb_mesh;  // before the shape that reads it, freed after
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<Item> items;  // ground, kerbs, buildings, props: the order bodies are added in
};
std::shared_ptr<StaticColliders> staticColliders(const Town& town);

struct Body {
  int id = -1;
  ActorKind kind = ActorKind::Vehicle;
  int blueprint = -1;
  std::unique_ptr<btCollisionShape> shape;
  std::unique_ptr<btDefaultMotionState> motion;
  std::unique_ptr<btRigidBody> body;
  std::unique_ptr<btRaycastVehicle> vehicle;
  VehicleControl control;
  Vec2 walk_velocity{0, 0};
  double half_height = 0;  // walkers: capsule centre above its ground
  std::array<double, 3> extent{0, 0, 0};
  // Vehicles: Bullet's speed at the end of the last tick, which the next
  // tick's wheel forces read (kept here, as Bullet has no setter for it).
  double speed_kmh = 0;
};

// Bullet's world with the arrays whose order decides the next step in reach,
// so that a restored world can put them in the order the saved one had.
struct DynWorld : btDiscreteDynamicsWorld {
  using btDiscreteDynamicsWorld::btDiscreteDynamicsWorld;
  btAlignedObjectArray<btCollisionObject*>& objects() { return m_collisionObjects; }
  btAlignedObjectArray<btRigidBody*>& movers() { return m_nonStaticRigidBodies; }
  btAlignedObjectArray<btActionInterface*>& actions() { return m_actions; }
  btScalar& localTime() { return m_localTime; }
};

}  // namespace dt::world_detail

namespace dt {

using namespace world_detail;  // a private header: world/*.cpp only

struct World::Impl {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  DynWorld dyn{&dispatcher, &broadphase, &solver, &config};
  std::unique_ptr<btVehicleRaycaster> raycaster;
  btRaycastVehicle::btVehicleTuning tuning;

  // Statics.
  std::shared_ptr<StaticColliders> colliders;
  std::vector<std::unique_ptr<btRigidBody>> statics;

  std::map<int, Body> bodies;  // ordered by id: deterministic iteration
  int next_id = 0;
  double substep = 0.02;
  uint64_t substep_index = 0;
  World* owner = nullptr;
  std::map<std::pair<int, std::pair<int, int>>, ContactEvent> tick_contacts;
  bool report = true;

  // Bullet processes contact pairs and solves contact manifolds in an order
  // sorted by body, not in the order their history left them, so a world
  // rebuilt from a saved state steps exactly as the saved one would.
  Impl() { dyn.getDispatchInfo().m_deterministicOverlappingPairs = true; }
  ~Impl() {
    for (auto& [id, b] : bodies) detach(b);
    for (auto& o : statics) dyn.removeRigidBody(o.get());
  }

  void detach(Body& b) {
    if (b.vehicle) dyn.removeAction(b.vehicle.get());
    if (b.body) dyn.removeRigidBody(b.body.get());
  }

  void addStatic(btCollisionShape* shape, const btTransform& tr, ActorKind kind, int index) {
    // Static rigid bodies, not bare collision objects: btDefaultVehicleRaycaster
    // ignores ray hits on anything that is not a btRigidBody.
    btRigidBody::btRigidBodyConstructionInfo ci(0, nullptr, shape);
    ci.m_startWorldTransform = tr;
    auto obj = std::make_unique<btRigidBody>(ci);
    obj->setUserIndex(static_cast<int>(kind));
    obj->setUserIndex2(index);
    obj->setFriction(0.9);
    dyn.addRigidBody(obj.get(), kGroupStatic, kGroupVehicle | kGroupRay);
    statics.push_back(std::move(obj));
  }

  // An actor's body with the given id (spawn, and a restored state's actors).
  Body& addVehicle(int id, int blueprint, const btTransform& tr, double grip);
  Body& addWalker(int id, double radius, double height, const btTransform& tr);

  void keepSpeeds() {
    for (auto& [id, b] : bodies)
      if (b.vehicle) b.speed_kmh = b.vehicle->getCurrentSpeedKmHour();
  }

  // The town's static bodies: the ground plane (with the wheels' surface
  // raycaster), the raised sidewalks and kerbs, buildings and props.
  void addTownStatics(const Town& town);

  static void preTick(btDynamicsWorld* w, btScalar dt) {
    static_cast<Impl*>(w->getWorldUserInfo())->beforeSubstep(dt);
  }
  static void postTick(btDynamicsWorld* w, btScalar) {
    static_cast<Impl*>(w->getWorldUserInfo())->afterSubstep();
  }

  void beforeSubstep(btScalar dt) {
    for (auto& [id, b] : bodies) {
      if (b.kind == ActorKind::Walker) {
        btTransform tr;
        b.motion->getWorldTransform(tr);
        btVector3 p = tr.getOrigin() + btVector3(b.walk_velocity.x(), b.walk_velocity.y(), 0) * dt;
        if (b.walk_velocity.squaredNorm() > 1e-6)
          tr.setRotation(btQuaternion(btVector3(0, 0, 1),
                                      std::atan2(b.walk_velocity.y(), b.walk_velocity.x())));
        tr.setOrigin(p);
        b.motion->setWorldTransform(tr);
      } else if (b.vehicle) {
        // Aerodynamic drag and rolling resistance, against the motion.
        const auto& bp = vehicleBlueprints()[static_cast<size_t>(b.blueprint)];
        const btVector3 v = b.body->getLinearVelocity();
        const btScalar speed = v.length();
        if (speed > 0.05) {
          const double f = 0.5 * kAirDensity * bp.drag_area * speed * speed +
                           kRollingResistance * bp.mass * 9.81;
          b.body->applyCentralForce(-v / speed * static_cast<btScalar>(f));
        }
      }
    }
  }

  static BodyRef refOf(const btCollisionObject* o) {
    return {static_cast<ActorKind>(o->getUserIndex()), o->getUserIndex2()};
  }

  void afterSubstep() {
    ++substep_index;
    if (!report) return;
    const int n = dispatcher.getNumManifolds();
    for (int i = 0; i < n; ++i) {
      btPersistentManifold* m = dispatcher.getManifoldByIndexInternal(i);
      if (m->getNumContacts() == 0) continue;
      BodyRef a = refOf(m->getBody0()), b = refOf(m->getBody1());
      const bool a_actor = a.kind == ActorKind::Vehicle || a.kind == ActorKind::Walker;
      const bool b_actor = b.kind == ActorKind::Vehicle || b.kind == ActorKind::Walker;
      if (!a_actor && !b_actor) continue;
      if (!a_actor || (b_actor && b.id < a.id)) std::swap(a, b);
      double impulse = 0;
      int touching = 0;
      btVector3 point(0, 0, 0);
      for (int c = 0; c < m->getNumContacts(); ++c) {
        const btManifoldPoint& pt = m->getContactPoint(c);
        if (pt.getDistance() > 0.02) continue;
        impulse += pt.getAppliedImpulse();
        point += pt.getPositionWorldOnA();
        ++touching;
      }
      if (touching == 0) continue;
      point /= static_cast<btScalar>(touching);
      auto key = std::make_pair(a.id, std::make_pair(static_cast<int>(b.kind), b.id));
      auto it = tick_contacts.find(key);
      if (it == tick_contacts.end()) {
        ContactEvent e;
        e.a = a;
        e.b = b;
        e.tick = owner->tick_;
        e.time = owner->time() + substep * static_cast<double>(substep_index_in_tick);
        e.point = {point.x(), point.y(), point.z()};
        it = tick_contacts.emplace(key, e).first;
      }
      it->second.impulse += impulse;
    }
    ++substep_index_in_tick;
  }
  int substep_index_in_tick = 0;
};

}  // namespace dt
