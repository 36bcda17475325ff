// A World's state as bytes, and a World rebuilt from them (docs/world.md,
// "Forks"). Bullet keeps no state between steps that this leaves out: each
// actor's body (transforms, velocities, the interpolation pair a kinematic
// walker's velocity comes from, activation), each vehicle's wheels, the
// contact points a manifold carries into the next step (their cached
// impulses warm-start the solver) and the order of the world's arrays. The
// broadphase's pair cache is not kept: a rebuilt world finds the pairs whose
// boxes overlap, a kept one may hold a few more whose boxes drifted apart,
// and those carry no contact points; with Bullet's sorted pair order
// (World::Impl) the two step alike.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "world/world_impl.h"

namespace dt {

namespace {

// Bullet's structs copied as they are in memory, by this build only: the
// state's first bytes give their sizes, which a reader compares with its own.
template <class T>
void putRaw(StateWriter& w, const T& v) {
  w.raw(&v, sizeof v);
}
template <class T>
void getRaw(StateReader& r, T& v) {
  r.raw(&v, sizeof v);
}

// Bullet's vectors and transforms have no padding (a btVector3 is four
// floats, the fourth copied along), so their bytes are their value. Its
// wheel and contact-point structs have padding, which copies leave
// undefined: those go field by field.
void vec(StateWriter& w, const btVector3& v) { putRaw(w, v); }
void vec(StateReader& r, btVector3& v) { getRaw(r, v); }
void num(StateWriter& w, const btScalar& v) { w(v); }
void num(StateReader& r, btScalar& v) { r(v); }

template <class A, class W>
void wheelFields(A& a, W& w) {
  auto& rc = w.m_raycastInfo;
  for (auto* v :
       {&rc.m_contactNormalWS, &rc.m_contactPointWS, &rc.m_hardPointWS, &rc.m_wheelDirectionWS,
        &rc.m_wheelAxleWS, &w.m_chassisConnectionPointCS, &w.m_wheelDirectionCS, &w.m_wheelAxleCS})
    vec(a, *v);
  for (auto* v : {&w.m_worldTransform.getBasis()[0], &w.m_worldTransform.getBasis()[1],
                  &w.m_worldTransform.getBasis()[2], &w.m_worldTransform.getOrigin()})
    vec(a, *v);
  for (auto* s : {&rc.m_suspensionLength, &w.m_suspensionRestLength1, &w.m_maxSuspensionTravelCm,
                  &w.m_wheelsRadius, &w.m_suspensionStiffness, &w.m_wheelsDampingCompression,
                  &w.m_wheelsDampingRelaxation, &w.m_frictionSlip, &w.m_steering, &w.m_rotation,
                  &w.m_deltaRotation, &w.m_rollInfluence, &w.m_maxSuspensionForce, &w.m_engineForce,
                  &w.m_brake, &w.m_clippedInvContactDotSuspension, &w.m_suspensionRelativeVelocity,
                  &w.m_wheelsSuspensionForce, &w.m_skidInfo})
    num(a, *s);
  a(rc.m_isInContact, w.m_bIsFrontWheel);
}

template <class A, class P>
void pointFields(A& a, P& p) {
  for (auto* v : {&p.m_localPointA, &p.m_localPointB, &p.m_positionWorldOnB, &p.m_positionWorldOnA,
                  &p.m_normalWorldOnB, &p.m_lateralFrictionDir1, &p.m_lateralFrictionDir2})
    vec(a, *v);
  for (auto* s :
       {&p.m_distance1, &p.m_combinedFriction, &p.m_combinedRollingFriction,
        &p.m_combinedSpinningFriction, &p.m_combinedRestitution, &p.m_appliedImpulse, &p.m_prevRHS,
        &p.m_appliedImpulseLateral1, &p.m_appliedImpulseLateral2, &p.m_contactMotion1,
        &p.m_contactMotion2, &p.m_contactCFM, &p.m_contactERP, &p.m_frictionCFM})
    num(a, *s);
  a(p.m_partId0, p.m_partId1, p.m_index0, p.m_index1, p.m_contactPointFlags, p.m_lifeTime);
}

struct Layout {
  uint32_t scalar = sizeof(btScalar), transform = sizeof(btTransform),
           point = sizeof(btManifoldPoint), wheel = sizeof(btWheelInfo);
  bool operator==(const Layout& o) const {
    return scalar == o.scalar && transform == o.transform && point == o.point && wheel == o.wheel;
  }
};

// The fixed body Bullet's wheel rays report as their ground (btActionInterface's).
struct FixedBody : btActionInterface {
  static btRigidBody* get() { return &getFixedBody(); }
};

void putControl(StateWriter& w, const VehicleControl& c) { w(c.throttle, c.brake, c.steer); }
void getControl(StateReader& r, VehicleControl& c) { r(c.throttle, c.brake, c.steer); }

bool finite(const btVector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}
bool finite(const btTransform& t) {
  return finite(t.getOrigin()) && finite(t.getBasis()[0]) && finite(t.getBasis()[1]) &&
         finite(t.getBasis()[2]);
}

template <class A, class Ref>
void bodyRef(A& a, Ref& b) {
  a(b.kind, b.id);
}

}  // namespace

void World::saveState(StateWriter& w) const {
  const Impl& I = *impl_;
  const Layout layout;
  w(layout.scalar, layout.transform, layout.point, layout.wheel);
  // What the state is of: a reader checks each against its own World.
  w(town_->name(), static_cast<uint64_t>(town_->lanes().size()),
    static_cast<uint64_t>(I.statics.size()), cfg_.tick_s, cfg_.substeps, seed_);
  w(tick_, bullet_only_, I.next_id, I.substep_index);
  w(static_cast<uint64_t>(contacts_.size()));
  for (const ContactEvent& e : contacts_) {
    w(e.tick, e.time);
    bodyRef(w, e.a);
    bodyRef(w, e.b);
    w(e.impulse, e.point[0], e.point[1], e.point[2]);
  }
  w(static_cast<uint64_t>(timing_.size()));
  for (const LightTiming& t : timing_) w(t.green_s, t.yellow_s, t.all_red_s);
  w(light_offset_);
  auto& dyn = const_cast<DynWorld&>(I.dyn);  // read only
  w(dyn.localTime(), const_cast<btSequentialImpulseConstraintSolver&>(I.solver).getRandSeed());

  w(static_cast<uint64_t>(I.bodies.size()));
  for (const auto& [id, b] : I.bodies) {
    w(id, b.kind, b.blueprint, b.extent, b.half_height, b.walk_velocity, b.speed_kmh);
    putControl(w, b.control);
    const btRigidBody& rb = *b.body;
    putRaw(w, rb.getWorldTransform());
    putRaw(w, rb.getInterpolationWorldTransform());
    putRaw(w, rb.getLinearVelocity());
    putRaw(w, rb.getAngularVelocity());
    putRaw(w, rb.getInterpolationLinearVelocity());
    putRaw(w, rb.getInterpolationAngularVelocity());
    putRaw(w, rb.getTotalForce());
    putRaw(w, rb.getTotalTorque());
    w(rb.getActivationState(), rb.getDeactivationTime(), rb.getHitFraction());
    putRaw(w, b.motion->m_graphicsWorldTrans);
    if (b.vehicle) {
      w(b.vehicle->getNumWheels());
      for (int i = 0; i < b.vehicle->getNumWheels(); ++i) {
        const btWheelInfo& wi = b.vehicle->getWheelInfo(i);
        wheelFields(w, wi);
        w(wi.m_raycastInfo.m_groundObject != nullptr);  // no addresses in the bytes
      }
    }
  }
  // The order of Bullet's arrays, as actor ids (the statics come first).
  auto& objects = dyn.objects();
  w(static_cast<uint64_t>(objects.size()));
  for (int i = static_cast<int>(I.statics.size()); i < objects.size(); ++i)
    w(objects[i]->getUserIndex2());
  auto& movers = dyn.movers();
  w(static_cast<uint64_t>(movers.size()));
  for (int i = 0; i < movers.size(); ++i) w(movers[i]->getUserIndex2());
  std::map<const btActionInterface*, int> action_ids;
  for (const auto& [id, b] : I.bodies)
    if (b.vehicle) action_ids[b.vehicle.get()] = id;
  auto& actions = dyn.actions();
  w(static_cast<uint64_t>(actions.size()));
  for (int i = 0; i < actions.size(); ++i) w(action_ids.at(actions[i]));
  // The contact points carried into the next step, by the two bodies' places
  // in the object array.
  std::vector<const btPersistentManifold*> touching;
  auto& dispatcher = const_cast<btCollisionDispatcher&>(I.dispatcher);
  for (int i = 0; i < dispatcher.getNumManifolds(); ++i) {
    const btPersistentManifold* m = dispatcher.getManifoldByIndexInternal(i);
    if (m->getNumContacts() > 0) touching.push_back(m);
  }
  w(static_cast<uint64_t>(touching.size()));
  for (const btPersistentManifold* m : touching) {
    w(m->getBody0()->getWorldArrayIndex(), m->getBody1()->getWorldArrayIndex(),
      m->getNumContacts());
    for (int c = 0; c < m->getNumContacts(); ++c) pointFields(w, m->getContactPoint(c));
  }
}

void World::loadState(StateReader& r) {
  Impl& I = *impl_;
  Layout want, got;
  r(got.scalar, got.transform, got.point, got.wheel);
  if (!(got == want)) r.fail("the physics layout of another build");
  std::string town;
  uint64_t lanes = 0, statics = 0;
  double tick_s = 0;
  int substeps = 0;
  uint64_t seed = 0;
  r(town, lanes, statics, tick_s, substeps, seed);
  if (town != town_->name() || lanes != town_->lanes().size())
    throw StateError("the state is of town " + town + ", this World's town is " + town_->name());
  if (statics != I.statics.size())
    r.fail("a town of another build (" + std::to_string(statics) + " static bodies)");
  if (tick_s != cfg_.tick_s || substeps != cfg_.substeps)
    throw StateError("the state is of a World ticking " + std::to_string(tick_s) + " s in " +
                     std::to_string(substeps) + " substeps; this one ticks " +
                     std::to_string(cfg_.tick_s) + " s in " + std::to_string(cfg_.substeps));
  seed_ = seed;

  // All of the reading first, into plain values; then the World changes.
  uint64_t tick = 0, substep_index = 0;
  bool bullet_only = false;
  int next_id = 0;
  r(tick, bullet_only, next_id, substep_index);
  std::vector<ContactEvent> contacts(r.count(8));
  for (ContactEvent& e : contacts) {
    r(e.tick, e.time);
    bodyRef(r, e.a);
    bodyRef(r, e.b);
    r(e.impulse, e.point[0], e.point[1], e.point[2]);
    r.check(e.a.kind <= ActorKind::Ground && e.b.kind <= ActorKind::Ground, "a contact's body");
  }
  std::vector<LightTiming> timing(r.count(24));
  if (timing.size() != timing_.size())
    r.fail("the lights of " + std::to_string(timing.size()) + " junctions");
  for (LightTiming& t : timing) r(t.green_s, t.yellow_s, t.all_red_s);
  std::vector<double> offsets;
  r(offsets);
  if (offsets.size() != light_offset_.size()) r.fail("the light offsets");
  btScalar local_time = 0;
  unsigned long solver_seed = 0;
  r(local_time, solver_seed);

  struct Saved {
    Body meta;
    btTransform world, interp, graphics;
    btVector3 lin, ang, ilin, iang, force, torque;
    int activation = 0;
    btScalar deactivation = 0, hit = 0;
    std::vector<std::pair<btWheelInfo, bool>> wheels;
  };
  std::vector<Saved> saved(r.count(64));
  int last_id = -1;
  for (Saved& s : saved) {
    Body& m = s.meta;
    r(m.id, m.kind, m.blueprint, m.extent, m.half_height, m.walk_velocity, m.speed_kmh);
    getControl(r, m.control);
    r.check(m.id > last_id && m.id < next_id, "actor id " + std::to_string(m.id));
    last_id = m.id;
    r.check(m.kind == ActorKind::Vehicle || m.kind == ActorKind::Walker,
            "an actor of kind " + std::to_string(static_cast<int>(m.kind)));
    if (m.kind == ActorKind::Vehicle)
      r.check(m.blueprint >= 0 && m.blueprint < static_cast<int>(vehicleBlueprints().size()),
              "blueprint " + std::to_string(m.blueprint));
    else
      r.check(m.extent[0] > 0 && m.half_height > m.extent[0] && m.half_height < 10,
              "a walker's size");
    getRaw(r, s.world);
    getRaw(r, s.interp);
    getRaw(r, s.lin);
    getRaw(r, s.ang);
    getRaw(r, s.ilin);
    getRaw(r, s.iang);
    getRaw(r, s.force);
    getRaw(r, s.torque);
    r(s.activation, s.deactivation, s.hit);
    getRaw(r, s.graphics);
    r.check(finite(s.world) && finite(s.interp) && finite(s.graphics) && finite(s.lin) &&
                finite(s.ang) && finite(s.ilin) && finite(s.iang) && finite(s.force) &&
                finite(s.torque) && std::isfinite(m.speed_kmh),
            "actor " + std::to_string(m.id) + "'s pose or motion");
    if (m.kind == ActorKind::Vehicle) {
      int n = 0;
      r(n);
      r.check(n == 4, std::to_string(n) + " wheels");
      s.wheels.resize(4);
      for (auto& [wi, on_ground] : s.wheels) {
        wheelFields(r, wi);
        r(on_ground);
      }
    }
  }
  const auto ids = [&](size_t n_max) {
    std::vector<int> v(r.count(4));
    r.check(v.size() <= n_max, "an array of " + std::to_string(v.size()) + " actors");
    for (int& id : v) r(id);
    return v;
  };
  uint64_t n_objects = 0;
  r(n_objects);
  r.check(n_objects == I.statics.size() + saved.size(), "the object count");
  std::vector<int> objects;
  objects.resize(static_cast<size_t>(n_objects - I.statics.size()));
  for (int& id : objects) r(id);
  const std::vector<int> movers = ids(saved.size()), actions = ids(saved.size());
  // Each array must hold each of its actors once, so that nothing below can
  // fail once the World has begun to change.
  {
    std::vector<int> all, vehicles;
    for (const Saved& s : saved) {
      all.push_back(s.meta.id);
      if (s.meta.kind == ActorKind::Vehicle) vehicles.push_back(s.meta.id);
    }
    const auto same = [](std::vector<int> a, const std::vector<int>& b) {
      std::sort(a.begin(), a.end());
      return a == b;  // b is sorted: saved in id order
    };
    r.check(same(objects, all), "the order of Bullet's objects");
    // (A walker is kinematic and has no mass: Bullet counts it as static.)
    r.check(same(movers, vehicles), "the order of Bullet's moving bodies");
    r.check(same(actions, vehicles), "the order of the vehicles' actions");
  }
  struct SavedManifold {
    int a = -1, b = -1;
    std::vector<btManifoldPoint> points;
  };
  std::vector<SavedManifold> manifolds(r.count(12));
  for (SavedManifold& m : manifolds) {
    int n = 0;
    r(m.a, m.b, n);
    r.check(n >= 0 && n <= MANIFOLD_CACHE_SIZE, std::to_string(n) + " contact points");
    r.check(m.a >= 0 && m.b >= 0 && m.a < static_cast<int>(n_objects) &&
                m.b < static_cast<int>(n_objects),
            "a contact between bodies " + std::to_string(m.a) + " and " + std::to_string(m.b));
    m.points.resize(static_cast<size_t>(n));
    for (btManifoldPoint& p : m.points) pointFields(r, p);
  }

  // The World: its actors rebuilt in id order (the order they were made in,
  // which Bullet's sorted pairs compare), then put in the saved state.
  for (auto& [id, b] : I.bodies) I.detach(b);
  I.bodies.clear();
  for (Saved& s : saved) {
    const Body& m = s.meta;
    Body& b = m.kind == ActorKind::Vehicle
                  ? I.addVehicle(m.id, m.blueprint, s.world, kDryGrip * gripFactor(cfg_.weather))
                  : I.addWalker(m.id, m.extent[0], 2 * m.half_height, s.world);
    b.control = m.control;
    b.walk_velocity = m.walk_velocity;
    b.speed_kmh = m.speed_kmh;
    btRigidBody& rb = *b.body;
    rb.setWorldTransform(s.world);
    rb.setInterpolationWorldTransform(s.interp);
    rb.setLinearVelocity(s.lin);
    rb.setAngularVelocity(s.ang);
    rb.setInterpolationLinearVelocity(s.ilin);
    rb.setInterpolationAngularVelocity(s.iang);
    rb.clearForces();
    rb.applyCentralForce(s.force);
    rb.applyTorque(s.torque);
    rb.forceActivationState(s.activation);
    rb.setDeactivationTime(s.deactivation);
    rb.setHitFraction(s.hit);
    rb.updateInertiaTensor();
    b.motion->m_graphicsWorldTrans = s.graphics;
    for (int i = 0; i < static_cast<int>(s.wheels.size()); ++i) {
      btWheelInfo& wi = b.vehicle->getWheelInfo(i);
      wi = s.wheels[static_cast<size_t>(i)].first;
      wi.m_raycastInfo.m_groundObject =
          s.wheels[static_cast<size_t>(i)].second ? FixedBody::get() : nullptr;
      wi.m_clientInfo = nullptr;
    }
  }
  const auto body = [&](int id) -> Body& {
    auto it = I.bodies.find(id);
    if (it == I.bodies.end()) r.fail("actor " + std::to_string(id) + " in Bullet's arrays");
    return it->second;
  };
  auto& obj = I.dyn.objects();
  for (size_t k = 0; k < objects.size(); ++k) {
    const int at = static_cast<int>(I.statics.size() + k);
    obj[at] = body(objects[k]).body.get();
    obj[at]->setWorldArrayIndex(at);
  }
  auto& mov = I.dyn.movers();
  r.check(static_cast<int>(movers.size()) == mov.size(), "the moving bodies");
  for (size_t k = 0; k < movers.size(); ++k) mov[static_cast<int>(k)] = body(movers[k]).body.get();
  auto& act = I.dyn.actions();
  r.check(static_cast<int>(actions.size()) == act.size(), "the vehicles' actions");
  for (size_t k = 0; k < actions.size(); ++k) {
    Body& b = body(actions[k]);
    r.check(b.vehicle != nullptr, "actor " + std::to_string(actions[k]) + " as a vehicle");
    act[static_cast<int>(k)] = b.vehicle.get();
  }
  // Bullet's pairs and manifolds for the bodies where they are, then the
  // saved contact points in them.
  I.dyn.updateAabbs();
  I.dyn.computeOverlappingPairs();
  I.dispatcher.dispatchAllCollisionPairs(I.broadphase.getOverlappingPairCache(),
                                         I.dyn.getDispatchInfo(), &I.dispatcher);
  std::map<std::pair<int, int>, const SavedManifold*> by_pair;
  for (const SavedManifold& m : manifolds) by_pair[{m.a, m.b}] = &m;
  for (int i = 0; i < I.dispatcher.getNumManifolds(); ++i) {
    btPersistentManifold* m = I.dispatcher.getManifoldByIndexInternal(i);
    auto it =
        by_pair.find({m->getBody0()->getWorldArrayIndex(), m->getBody1()->getWorldArrayIndex()});
    m->setNumContacts(0);
    if (it == by_pair.end()) continue;
    m->setNumContacts(static_cast<int>(it->second->points.size()));
    for (int c = 0; c < m->getNumContacts(); ++c) {
      m->getContactPoint(c) = it->second->points[static_cast<size_t>(c)];
      m->getContactPoint(c).m_userPersistentData = nullptr;
    }
  }
  I.dyn.localTime() = local_time;
  I.solver.setRandSeed(solver_seed);
  I.next_id = next_id;
  I.substep_index = substep_index;
  I.tick_contacts.clear();
  tick_ = tick;
  bullet_only_ = bullet_only;
  contacts_ = std::move(contacts);
  timing_ = std::move(timing);
  light_offset_ = std::move(offsets);
}

std::unique_ptr<World> World::fork() const {
  StateWriter w;
  saveState(w);
  auto twin = std::make_unique<World>(town_, cfg_, seed_);
  StateReader r(w.bytes(), "a World's state");
  twin->loadState(r);
  r.finish();
  return twin;
}

}  // namespace dt
