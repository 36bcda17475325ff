// The C++ half of `dreamtown.Env`: one car driven from outside the loop
// through the one Episode loop, over the Scenario `eval` and `collect` set up,
// scored by the route monitor and the Roach reward, observed as a frame of the
// episode format. No Python here: module.cpp turns its fields into numpy.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "agents/collect/frame.h"
#include "agents/dataset/route_log.h"
#include "agents/scenario.h"
#include "world/rig.h"
#include "world/town.h"

namespace dt {

class Episode;
class Expert;
class Observer;
class RouteMonitor;
class RewardMonitor;
class SpeedMonitor;

namespace py {

// One named array of an observation, as the episode file has it.
struct Field {
  std::string name;  // "cameras/front/rgb"
  Dtype type = Dtype::U8;
  std::vector<size_t> shape;
  std::vector<uint8_t> bytes;
  template <class A>
  void state(A& a) {
    a(name, type, shape, bytes);
  }
};

// Collects an observation's fields.
struct Fields : FieldSink {
  std::vector<Field> items;
  void put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
           const void* data) override;
};

struct EnvConfig {
  std::string town = "Harbor";
  ScenarioSpec scene;
  std::optional<std::string> rig = std::string("front");  // nullopt: no cameras
  bool privileged = false;
  std::string expert;      // a planner: also the expert's action for the observed state
  double max_seconds = 0;  // > 0: truncate the episode then (beside the route's own timeout)
  int agents = 1;          // cars driven from outside (MultiAgentEnv); Env has one
};

// What a step reports to one car besides its observation (`info` in Python).
struct StepInfo {
  double reward = 0;
  bool terminated = false, truncated = false;
  std::vector<Infraction> infractions;  // new this tick
  // So far: route completion and driving score in %, the penalty a factor in [0, 1].
  double route_completion = 0, driving_score = 0, infraction_penalty = 1;
  std::string end_reason;  // empty while running
  uint64_t tick = 0;
  double sim_time = 0;
  std::vector<float> previous_flow;  // bev/flow of the previous observation (privileged)
  template <class A>
  void state(A& a) {
    a(reward, terminated, truncated, infractions, route_completion, driving_score,
      infraction_penalty, end_reason, tick, sim_time, previous_flow);
  }
};

// Throws InputError for an unknown town, weather, rig or planner.
TownPtr townFor(const std::string& spec);

// The C++ half of Env and MultiAgentEnv: config.agents cars, each with its
// own route (Scenario's extra egos), route monitor, reward, observer and
// expert, in one World stepped through one Episode. Car 0 is the Episode's
// ego; the others' controls are put on the World between prepare() and the
// step, as the ego's is. A car whose route has ended stands with its brake
// on while the others drive on; the episode ends when every car's has.
class EnvCore {
 public:
  explicit EnvCore(const EnvConfig& cfg);
  ~EnvCore();
  EnvCore(const EnvCore&) = delete;
  EnvCore& operator=(const EnvCore&) = delete;

  // A new episode: the Scenario of (config, route_seed, repetition).
  void reset(uint64_t route_seed, int repetition = 0);
  // One tick with each running car's control (clamped); `controls` has one
  // per car (those of finished cars are ignored). Throws std::logic_error
  // after the end.
  void step(const std::vector<VehicleControl>& controls);
  void step(const VehicleControl& control) { step(std::vector<VehicleControl>{control}); }
  // The benchmark's C++ side: up to `steps` ticks driven by the expert's
  // control from each observation (as a Python loop feeding back
  // obs["expert"]["control"] would), observing every tick; a finished
  // episode is followed by the next route. Needs `expert`; car 0 only.
  void driveExpert(uint64_t steps);

  int agents() const { return cfg_.agents; }
  // What each car's observation holds, known before the first reset: the
  // observation space.
  std::vector<FieldSpec> observationFields() const;
  const std::vector<Field>& observation(int car = 0) const;
  // Camera calibration (cameras/NAME/intrinsics|extrinsics), per episode.
  const std::vector<Field>& constants() const { return constants_.items; }
  const StepInfo& info(int car = 0) const;
  bool carDone(int car) const;  // its route has ended (it was reported so)
  bool done() const;
  bool running() const { return episode_ != nullptr; }
  const EnvConfig& config() const { return cfg_; }
  const Scenario& scenario() const { return *scenario_; }
  const RouteLog& log(int car = 0) const;
  uint64_t maxTicks() const { return max_ticks_; }
  // Simulated seconds per step (the World's tick, known before the first reset).
  double tickSeconds() const;
  // The ego's camera picture for people: the first camera's RGB (none
  // without a rig, or before the first reset).
  const Field* videoFrame() const;

  // Forks (docs/world.md): the whole environment as sealed bytes, the
  // current observation included. loadState() puts an EnvCore of the same
  // town, rig, traffic and options in that state; a state of any other, or a
  // damaged one, is a StateError naming what does not fit, and changes
  // nothing. fork() is a new, independent EnvCore in this one's state.
  std::string saveState() const;
  void loadState(const std::string& sealed);
  std::unique_ptr<EnvCore> fork() const;

 private:
  struct Car;
  class CarSinks;
  // A new episode's scenario, cars and loop, not yet observed.
  void setUp(uint64_t route_seed, int repetition);
  void observe();
  Car& car(int k);
  const Car& car(int k) const;
  EnvConfig cfg_;
  TownPtr town_;
  std::optional<Rig> rig_;
  std::unique_ptr<Scenario> scenario_;
  std::vector<std::unique_ptr<Car>> cars_;
  std::unique_ptr<CarSinks> sinks_;
  std::unique_ptr<Episode> episode_;
  Fields constants_;
  uint64_t max_ticks_ = 0;
  uint64_t route_seed_ = 0;
  int repetition_ = 0;
};

}  // namespace py
}  // namespace dt
