#include "world/world.h"

#include <BulletDynamics/Vehicle/btRaycastVehicle.h>
#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <random>
#include <stdexcept>

#include "world/util/input_error.h"
#include "world/world_impl.h"

namespace dt {

const char* lightStateName(LightState s) {
  switch (s) {
    case LightState::Green:
      return "green";
    case LightState::Yellow:
      return "yellow";
    case LightState::Red:
      return "red";
  }
  return "?";
}

const char* actorKindName(ActorKind k) {
  switch (k) {
    case ActorKind::Vehicle:
      return "vehicle";
    case ActorKind::Walker:
      return "walker";
    case ActorKind::Building:
      return "building";
    case ActorKind::Prop:
      return "prop";
    case ActorKind::Kerb:
      return "kerb";
    case ActorKind::Ground:
      return "ground";
  }
  return "?";
}

World::World(TownPtr town, WorldConfig cfg, uint64_t seed)
    : impl_(std::make_unique<Impl>()), town_(std::move(town)), cfg_(cfg), seed_(seed) {
  if (!town_) throw std::invalid_argument("World needs a Town");
  if (!(cfg_.tick_s > 0) || cfg_.substeps < 1)
    throw InputError("world: tick_s must be > 0 and substeps >= 1");
  Impl& I = *impl_;
  I.owner = this;
  I.substep = cfg_.tick_s / cfg_.substeps;
  I.dyn.setGravity(btVector3(0, 0, -9.81f));
  I.dyn.setInternalTickCallback(&Impl::preTick, &I, true);
  I.dyn.setInternalTickCallback(&Impl::postTick, &I, false);
  // setInternalTickCallback keeps one callback per kind; both are installed.

  I.addTownStatics(*town_);

  // Traffic lights: per-junction timing and a seeded phase offset.
  timing_.assign(town_->junctions().size(), cfg_.lights);
  light_offset_.assign(town_->junctions().size(), 0);
  std::mt19937_64 rng(seed_ ^ 0x11647a11ULL);
  for (size_t j = 0; j < light_offset_.size(); ++j) {
    const auto& t = timing_[j];
    const double cycle = (t.green_s + t.yellow_s + t.all_red_s) *
                         std::max<size_t>(1, town_->junctions()[j].signal_groups.size());
    light_offset_[j] = std::uniform_real_distribution<double>(0, cycle)(rng);
  }
}

World::~World() = default;

btDiscreteDynamicsWorld* World::bulletWorld() { return &impl_->dyn; }

int World::spawnVehicle(const std::string& name, const Pose2& pose, double ground_z) {
  const VehicleBlueprint& bp = blueprintByName(name);
  const double box_h = bp.height - kClearance;
  btTransform tr;
  tr.setIdentity();
  // Start at the suspension's rest height, a little above the settled one.
  tr.setOrigin(btVector3(pose.p.x(), pose.p.y(), ground_z + kClearance + box_h / 2 + 0.05));
  tr.setRotation(btQuaternion(btVector3(0, 0, 1), pose.yaw));
  const int id = impl_->next_id++;
  impl_->addVehicle(id, blueprintIndex(name), tr, kDryGrip * gripFactor(cfg_.weather));
  return id;
}

Body& World::Impl::addVehicle(int id, int blueprint, const btTransform& tr, double grip) {
  const VehicleBlueprint& bp = vehicleBlueprints()[static_cast<size_t>(blueprint)];
  Body b;
  b.id = id;
  b.kind = ActorKind::Vehicle;
  b.blueprint = blueprint;
  const double box_h = bp.height - kClearance;
  b.extent = {bp.length / 2, bp.width / 2, bp.height / 2};
  b.shape = std::make_unique<btBoxShape>(btVector3(bp.length / 2, bp.width / 2, box_h / 2));
  btVector3 inertia(0, 0, 0);
  b.shape->calculateLocalInertia(static_cast<btScalar>(bp.mass), inertia);
  b.motion = std::make_unique<btDefaultMotionState>(tr);
  btRigidBody::btRigidBodyConstructionInfo ci(static_cast<btScalar>(bp.mass), b.motion.get(),
                                              b.shape.get(), inertia);
  b.body = std::make_unique<btRigidBody>(ci);
  b.body->setActivationState(DISABLE_DEACTIVATION);
  b.body->setUserIndex(static_cast<int>(ActorKind::Vehicle));
  b.body->setUserIndex2(b.id);
  b.body->setFriction(0.6);
  dyn.addRigidBody(b.body.get(), kGroupVehicle,
                   kGroupStatic | kGroupVehicle | kGroupWalker | kGroupRay);

  b.vehicle = std::make_unique<btRaycastVehicle>(tuning, b.body.get(), raycaster.get());
  // Chassis frame: x forward, y left, z up. Bullet's "right" axis is y with the
  // axle pointing to the right (-y), so that up x axle = forward = +x.
  b.vehicle->setCoordinateSystem(1, 2, 0);
  const btVector3 down(0, 0, -1), axle(0, -1, 0);
  // Connection points sit inside the wheel arches, above the box bottom.
  const double rest_z = -box_h / 2 - kClearance + bp.wheel_radius + kSuspensionRest -
                        9.81 / (4 * kSuspensionStiffness);
  for (int i = 0; i < 4; ++i) {
    const bool front = i < 2;
    const double x = (front ? 1 : -1) * bp.wheelbase / 2;
    const double y = (i % 2 == 0 ? 1 : -1) * bp.track / 2;
    btWheelInfo& w = b.vehicle->addWheel(btVector3(x, y, rest_z), down, axle, kSuspensionRest,
                                         bp.wheel_radius, tuning, front);
    w.m_suspensionStiffness = kSuspensionStiffness;
    w.m_wheelsDampingRelaxation = 2.3f;
    w.m_wheelsDampingCompression = 4.4f;
    w.m_frictionSlip = static_cast<btScalar>(grip);
    w.m_rollInfluence = 0.1f;
    w.m_maxSuspensionForce = static_cast<btScalar>(bp.mass * 9.81 * 3);
    w.m_maxSuspensionTravelCm = 25;
  }
  dyn.addAction(b.vehicle.get());
  return bodies.emplace(id, std::move(b)).first->second;
}

int World::spawnWalker(const Pose2& pose, double radius, double height) {
  const double ground = town_->groundHeight(pose.p);
  btTransform tr;
  tr.setIdentity();
  tr.setOrigin(btVector3(pose.p.x(), pose.p.y(), ground + height / 2));
  tr.setRotation(btQuaternion(btVector3(0, 0, 1), pose.yaw));
  const int id = impl_->next_id++;
  impl_->addWalker(id, radius, height, tr);
  return id;
}

Body& World::Impl::addWalker(int id, double radius, double height, const btTransform& tr) {
  Body b;
  b.id = id;
  b.kind = ActorKind::Walker;
  b.half_height = height / 2;
  b.extent = {radius, radius, height / 2};
  b.shape = std::make_unique<btCapsuleShapeZ>(radius, height - 2 * radius);
  b.motion = std::make_unique<btDefaultMotionState>(tr);
  btRigidBody::btRigidBodyConstructionInfo ci(0, b.motion.get(), b.shape.get(), btVector3(0, 0, 0));
  b.body = std::make_unique<btRigidBody>(ci);
  b.body->setCollisionFlags(b.body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
  b.body->setActivationState(DISABLE_DEACTIVATION);
  b.body->setUserIndex(static_cast<int>(ActorKind::Walker));
  b.body->setUserIndex2(b.id);
  dyn.addRigidBody(b.body.get(), kGroupWalker, kGroupVehicle | kGroupRay);
  return bodies.emplace(id, std::move(b)).first->second;
}

void World::removeActor(int id) {
  auto it = impl_->bodies.find(id);
  if (it == impl_->bodies.end()) throw std::out_of_range("no actor " + std::to_string(id));
  impl_->detach(it->second);
  impl_->bodies.erase(it);
}

void World::teleportVehicle(int id, const Pose2& pose, double ground_z) {
  auto it = impl_->bodies.find(id);
  if (it == impl_->bodies.end() || it->second.kind != ActorKind::Vehicle)
    throw std::out_of_range("no vehicle " + std::to_string(id));
  Body& b = it->second;
  const VehicleBlueprint& bp = vehicleBlueprints()[static_cast<size_t>(b.blueprint)];
  const double box_h = bp.height - kClearance;
  btTransform tr;
  tr.setIdentity();
  tr.setOrigin(btVector3(pose.p.x(), pose.p.y(), ground_z + kClearance + box_h / 2 + 0.05));
  tr.setRotation(btQuaternion(btVector3(0, 0, 1), pose.yaw));
  b.body->setWorldTransform(tr);
  b.motion->setWorldTransform(tr);
  b.body->setLinearVelocity(btVector3(0, 0, 0));
  b.body->setAngularVelocity(btVector3(0, 0, 0));
  b.body->clearForces();
  b.vehicle->resetSuspension();
  b.control = VehicleControl{0, 1, 0};
}

VehicleControl World::applyControl(int id, const VehicleControl& c) {
  auto it = impl_->bodies.find(id);
  if (it == impl_->bodies.end() || it->second.kind != ActorKind::Vehicle)
    throw std::out_of_range("no vehicle " + std::to_string(id));
  it->second.control = c.clamped();
  return it->second.control;
}

void World::setWalkerVelocity(int id, const Vec2& v) {
  auto it = impl_->bodies.find(id);
  if (it == impl_->bodies.end() || it->second.kind != ActorKind::Walker)
    throw std::out_of_range("no walker " + std::to_string(id));
  it->second.walk_velocity = v.allFinite() ? v : Vec2(0, 0);
}

void World::setLightTiming(JunctionId j, const LightTiming& t) {
  timing_.at(static_cast<size_t>(j)) = t;
}

LightState World::lightState(JunctionId j, int group) const {
  const Junction& jn = town_->junction(j);
  const int groups = static_cast<int>(jn.signal_groups.size());
  if (groups == 0) return LightState::Green;
  const LightTiming& t = timing_[static_cast<size_t>(j)];
  const double slot = t.green_s + t.yellow_s + t.all_red_s;
  double phase = std::fmod(time() + light_offset_[static_cast<size_t>(j)], slot * groups);
  const int active = std::min(groups - 1, static_cast<int>(phase / slot));
  if (active != group) return LightState::Red;
  const double in = phase - active * slot;
  if (in < t.green_s) return LightState::Green;
  if (in < t.green_s + t.yellow_s) return LightState::Yellow;
  return LightState::Red;
}

std::optional<LightState> World::laneLight(LaneId lane) const {
  const Lane& l = town_->lane(lane);
  if (l.signal_group == kNone || l.ends_at == kNone) return std::nullopt;
  return lightState(l.ends_at, l.signal_group);
}

// Controls become wheel forces, held over the tick's substeps. Part of the
// vehicle model, so the raw-Bullet baseline runs it too.
void World::updateWheelForces() {
  const double grip = kDryGrip * gripFactor(cfg_.weather);
  for (auto& [id, b] : impl_->bodies) {
    if (!b.vehicle) continue;
    const auto& bp = vehicleBlueprints()[static_cast<size_t>(b.blueprint)];
    const double speed = std::abs(b.speed_kmh / 3.6);
    const double force =
        b.control.throttle * std::min(bp.max_engine_force, bp.max_power / std::max(speed, 1.0));
    const double steer = -b.control.steer * bp.max_steer;  // Bullet: positive = left
    for (int w = 0; w < 4; ++w) {
      const bool front = w < 2;
      const bool driven = bp.all_wheel_drive || front;
      // Bullet does not cap longitudinal impulses in a straight line: tyres can
      // only pass grip x load, so braking and traction are limited here.
      const btWheelInfo& wi = b.vehicle->getWheelInfo(w);
      const double limit = wi.m_raycastInfo.m_isInContact ? grip * wi.m_wheelsSuspensionForce : 0.0;
      const double drive = driven ? force / (bp.all_wheel_drive ? 4 : 2) : 0.0;
      b.vehicle->applyEngineForce(static_cast<btScalar>(std::min(drive, limit)), w);
      b.vehicle->setSteeringValue(static_cast<btScalar>(front ? steer : 0), w);
      const double brake = std::min(b.control.brake * bp.max_brake_force / 4, limit);
      b.vehicle->setBrake(static_cast<btScalar>(brake * impl_->substep), w);
    }
  }
}

void World::tick() {
  if (bullet_only_) {
    stepBulletOnly();
    contacts_.clear();
    ++tick_;
    return;
  }
  Impl& I = *impl_;
  updateWheelForces();
  // Walkers stand on the sidewalk or the road surface.
  for (auto& [id, b] : I.bodies) {
    if (b.kind != ActorKind::Walker) continue;
    btTransform tr;
    b.motion->getWorldTransform(tr);
    const Vec2 p(tr.getOrigin().x(), tr.getOrigin().y());
    const double ground = town_->groundHeight(p);
    tr.getOrigin().setZ(static_cast<btScalar>(ground + b.half_height));
    b.motion->setWorldTransform(tr);
  }
  I.tick_contacts.clear();
  I.substep_index_in_tick = 0;
  I.report = true;
  for (int s = 0; s < cfg_.substeps; ++s)
    I.dyn.stepSimulation(static_cast<btScalar>(I.substep), 1, static_cast<btScalar>(I.substep));
  I.keepSpeeds();
  contacts_.clear();
  for (auto& [k, e] : I.tick_contacts) contacts_.push_back(e);
  ++tick_;
}

void World::stepBulletOnly() {
  Impl& I = *impl_;
  updateWheelForces();
  I.dyn.setInternalTickCallback(nullptr, nullptr, true);
  I.dyn.setInternalTickCallback(nullptr, nullptr, false);
  for (int s = 0; s < cfg_.substeps; ++s)
    I.dyn.stepSimulation(static_cast<btScalar>(I.substep), 1, static_cast<btScalar>(I.substep));
  I.keepSpeeds();
  I.dyn.setInternalTickCallback(&Impl::preTick, &I, true);
  I.dyn.setInternalTickCallback(&Impl::postTick, &I, false);
}

ActorState World::actor(int id) const {
  auto it = impl_->bodies.find(id);
  if (it == impl_->bodies.end()) throw std::out_of_range("no actor " + std::to_string(id));
  const Body& b = it->second;
  ActorState s;
  s.id = b.id;
  s.kind = b.kind;
  s.blueprint = b.blueprint;
  s.extent = b.extent;
  s.control = b.control;
  btTransform tr;
  if (b.kind == ActorKind::Walker)
    b.motion->getWorldTransform(tr);
  else
    tr = b.body->getWorldTransform();
  const btVector3& o = tr.getOrigin();
  s.position = {o.x(), o.y(), o.z()};
  btScalar yaw, pitch, roll;
  tr.getBasis().getEulerZYX(yaw, pitch, roll);
  s.yaw = yaw;
  s.pitch = pitch;
  s.roll = roll;
  if (b.kind == ActorKind::Walker) {
    s.velocity = {b.walk_velocity.x(), b.walk_velocity.y(), 0};
    s.speed = b.walk_velocity.norm();
  } else {
    const btVector3 v = b.body->getLinearVelocity();
    s.velocity = {v.x(), v.y(), v.z()};
    s.yaw_rate = b.body->getAngularVelocity().z();
    const btVector3 fwd = tr.getBasis().getColumn(0);
    s.speed = v.dot(fwd);
    if (b.kind == ActorKind::Vehicle) {
      // Shift the reported centre to the middle of the full bounding box (wheels included).
      const double box_h = 2 * b.extent[2] - kClearance;
      const btVector3 c =
          o - tr.getBasis().getColumn(2) * static_cast<btScalar>(b.extent[2] - box_h / 2);
      s.position = {c.x(), c.y(), c.z()};
    }
  }
  return s;
}

std::vector<int> World::actorIds(ActorKind kind) const {
  std::vector<int> ids;
  for (const auto& [id, b] : impl_->bodies)
    if (b.kind == kind) ids.push_back(id);
  return ids;
}

Snapshot World::snapshot() const {
  Snapshot s;
  s.tick = tick_;
  s.time = time();
  for (const auto& [id, b] : impl_->bodies) s.actors.push_back(actor(id));
  for (size_t i = 0; i < town_->lights().size(); ++i) {
    const auto& h = town_->lights()[i];
    s.lights.push_back({static_cast<int>(i), h.junction, h.group, lightState(h.junction, h.group)});
  }
  return s;
}

std::optional<World::RayHit> World::rayCast(const std::array<double, 3>& from,
                                            const std::array<double, 3>& to) const {
  const btVector3 a(static_cast<btScalar>(from[0]), static_cast<btScalar>(from[1]),
                    static_cast<btScalar>(from[2]));
  const btVector3 b(static_cast<btScalar>(to[0]), static_cast<btScalar>(to[1]),
                    static_cast<btScalar>(to[2]));
  btCollisionWorld::ClosestRayResultCallback cb(a, b);
  impl_->dyn.rayTest(a, b, cb);
  if (!cb.hasHit()) return std::nullopt;
  RayHit h;
  h.point = {cb.m_hitPointWorld.x(), cb.m_hitPointWorld.y(), cb.m_hitPointWorld.z()};
  h.normal = {cb.m_hitNormalWorld.x(), cb.m_hitNormalWorld.y(), cb.m_hitNormalWorld.z()};
  h.distance = (cb.m_hitPointWorld - a).length();
  h.body = Impl::refOf(cb.m_collisionObject);
  return h;
}

uint64_t World::stateHash() const {
  uint64_t h = 1469598103934665603ULL;
  auto mix = [&](const void* data, size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ULL;
    }
  };
  mix(&tick_, sizeof tick_);
  for (const auto& [id, b] : impl_->bodies) {
    btTransform tr;
    if (b.kind == ActorKind::Walker)
      b.motion->getWorldTransform(tr);
    else
      tr = b.body->getWorldTransform();
    mix(&id, sizeof id);
    btTransformFloatData fd;
    std::memset(&fd, 0, sizeof fd);
    tr.serializeFloat(fd);
    mix(&fd, sizeof fd);
    const btVector3 v = b.body->getLinearVelocity(), w = b.body->getAngularVelocity();
    const float vv[6] = {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()};
    mix(vv, sizeof vv);
  }
  for (const auto& hd : town_->lights()) {
    const auto st = lightState(hd.junction, hd.group);
    mix(&st, sizeof st);
  }
  return h;
}

}  // namespace dt
