// The World: the dynamic half of the simulation (as MuJoCo's mjData). Bullet
// bodies for vehicles (btRaycastVehicle) and walkers (kinematic capsules) over
// the static colliders of a shared Town; traffic-light phases; contact events;
// simulated time. One function, tick(), advances it by one fixed control tick
// of fixed physics substeps. Sensors read a World and never change it.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "world/town.h"
#include "world/util/state_io.h"
#include "world/vehicle.h"
#include "world/weather.h"

class btDiscreteDynamicsWorld;

namespace dt {

enum class LightState : uint8_t { Green, Yellow, Red };
const char* lightStateName(LightState s);

// Per junction: each signal group in turn gets green, then yellow, then all
// groups red, before the next group's green.
struct LightTiming {
  double green_s = 12, yellow_s = 3, all_red_s = 2;
};

struct WorldConfig {
  double tick_s = 0.1;  // control tick (10 Hz)
  int substeps = 5;     // physics substeps per tick (0.02 s each)
  LightTiming lights;
  Weather weather =
      weatherPresets().front();  // wet presets lower tyre grip; renderers read the rest
};

enum class ActorKind : uint8_t { Vehicle, Walker, Building, Prop, Kerb, Ground };
const char* actorKindName(ActorKind k);

// Who took part in a contact: an actor id (vehicles, walkers) or a static
// index (Building: Town::buildings, Prop: Town::props, Kerb / Ground: 0).
struct BodyRef {
  ActorKind kind = ActorKind::Ground;
  int id = -1;
  bool operator==(const BodyRef& o) const { return kind == o.kind && id == o.id; }
  template <class A>
  void state(A& a) {
    a(kind, id);
  }
};

struct ContactEvent {
  uint64_t tick = 0;
  double time = 0;     // simulated seconds at the first substep in contact
  BodyRef a, b;        // a is always an actor (vehicle or walker)
  double impulse = 0;  // N s, summed over the tick's substeps
  std::array<double, 3> point{0, 0, 0};
};

struct ActorState {
  int id = -1;
  ActorKind kind = ActorKind::Vehicle;
  int blueprint = -1;                       // index into vehicleBlueprints(), -1 for walkers
  std::array<double, 3> position{0, 0, 0};  // box centre, world frame
  double yaw = 0, pitch = 0, roll = 0;      // rad
  std::array<double, 3> velocity{0, 0, 0};  // m/s, world frame
  double yaw_rate = 0;
  double speed = 0;                       // signed, along the heading
  std::array<double, 3> extent{0, 0, 0};  // half sizes: length, width, height
  VehicleControl control;                 // last applied (vehicles)
  template <class A>
  void state(A& a) {
    a(id, kind, blueprint, position, yaw, pitch, roll, velocity, yaw_rate, speed, extent, control);
  }
};

struct LightHeadState {
  int head = 0;  // index into Town::lights
  JunctionId junction = kNone;
  int group = 0;
  LightState state = LightState::Red;
};
template <class A>
void stateOf(A& a, LightHeadState& h) {
  a(h.head, h.junction, h.group, h.state);
}

struct Snapshot {
  uint64_t tick = 0;
  double time = 0;
  std::vector<ActorState> actors;
  std::vector<LightHeadState> lights;
  template <class A>
  void state(A& a) {
    a(tick, time, actors, lights);
  }
};

class World {
 public:
  explicit World(TownPtr town, WorldConfig cfg = {}, uint64_t seed = 0);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const Town& town() const { return *town_; }
  const TownPtr& townPtr() const { return town_; }
  const WorldConfig& config() const { return cfg_; }

  // Spawns a vehicle with its wheels on the ground at pose; returns its actor id.
  int spawnVehicle(const std::string& blueprint, const Pose2& pose, double ground_z = 0);
  // Spawns a walker (capsule, feet on the ground or sidewalk) at pose.
  int spawnWalker(const Pose2& pose, double radius = 0.3, double height = 1.75);
  void removeActor(int id);
  // Puts a vehicle down at pose, at rest (traffic management: a vehicle stuck
  // in a jam is moved elsewhere, keeping its id).
  void teleportVehicle(int id, const Pose2& pose, double ground_z = 0);

  // Held until the next call; turned into wheel forces at every tick. The one
  // place a control is clamped (VehicleControl::clamped): returns what applies.
  VehicleControl applyControl(int vehicle, const VehicleControl& c);
  // Walkers are kinematic: they move at this horizontal velocity until told otherwise.
  void setWalkerVelocity(int walker, const Vec2& v);

  // Advances one control tick: lights, controls, substeps, contacts.
  void tick();

  uint64_t tickIndex() const { return tick_; }
  double time() const { return static_cast<double>(tick_) * cfg_.tick_s; }

  LightState lightState(JunctionId j, int group) const;
  // The light governing the end of a lane (its junction's group), or nullopt.
  std::optional<LightState> laneLight(LaneId lane) const;
  void setLightTiming(JunctionId j, const LightTiming& t);

  const std::vector<ContactEvent>& contacts() const { return contacts_; }
  ActorState actor(int id) const;
  std::vector<int> actorIds(ActorKind kind) const;
  Snapshot snapshot() const;
  // Closest hit of the segment from -> to against everything physical (statics
  // and actors), or nullopt. Privileged: for experts, tests and labels.
  struct RayHit {
    double distance = 0;
    std::array<double, 3> point{0, 0, 0}, normal{0, 0, 0};
    BodyRef body;
  };
  std::optional<RayHit> rayCast(const std::array<double, 3>& from,
                                const std::array<double, 3>& to) const;

  // FNV-1a over every actor's exact pose and velocity bits, the lights and the tick.
  uint64_t stateHash() const;

  // Everything that decides the World's future, as bytes (docs/world.md,
  // "Forks"): the tick, the lights' timing, the last tick's contacts, and
  // Bullet's state of every actor (bodies, wheels, the contact points
  // carried into the next step, the order of its arrays). loadState() puts a
  // World of the same town and config in exactly that state, actors and ids
  // included; a state of another town or config is a StateError.
  void saveState(StateWriter& out) const;
  void loadState(StateReader& in);
  // A new World in exactly this state: it steps as this one would, and
  // neither changes the other. The Town is shared.
  std::unique_ptr<World> fork() const;

  // For benchmarks: the raw Bullet step of the same bodies, with the vehicle
  // model's wheel forces (no walker motion, drag, lights or contact reporting).
  void stepBulletOnly();
  // For benchmarks: from now on tick() is stepBulletOnly() and still counts
  // the tick (time and lights go on), so a baseline World runs in the same
  // Episode loop as the World it is measured against.
  void setBulletOnly(bool on) { bullet_only_ = on; }
  btDiscreteDynamicsWorld* bulletWorld();

 private:
  void updateWheelForces();
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool bullet_only_ = false;
  TownPtr town_;
  WorldConfig cfg_;
  uint64_t seed_;
  uint64_t tick_ = 0;
  std::vector<ContactEvent> contacts_;
  std::vector<LightTiming> timing_;   // per junction
  std::vector<double> light_offset_;  // per junction, seconds
};

}  // namespace dt
