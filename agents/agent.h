// An Agent drives one vehicle of a World: each control tick it observes and
// returns a control. Privileged agents (experts, traffic) read the World's
// state directly; a learned agent will read only its sensors.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "world/vehicle.h"
#include "world/world.h"

namespace dt {

class EpisodeSink;
class WorldModel;

// An agent could not choose a control: a user's Python agent raised, or
// returned NaN or a wrong shape. The message names the agent and the tick.
// Evaluation ends that episode with it and goes on with the others.
struct AgentError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// What an agent believes, for evaluation videos: a learned agent's decoded
// BEV (classes, size x size, ego-centred like the label) at its last step.
struct AgentView {
  int bev_size = 0;
  std::vector<uint8_t> bev_classes;
  bool imagined = false;  // that step had no observation
  // Futures imagined `future_age_s` ago (the prior rolled forward on the
  // agent's own actions, one per sample) for this moment, decoded like
  // bev_classes: what the model expected, to set beside what happened.
  std::vector<std::vector<uint8_t>> futures;
  double future_age_s = 0;
};

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string name() const = 0;
  // Called once per tick before World::tick(); must not change the World.
  virtual VehicleControl act(const World& world, int vehicle) = 0;
  // Asks the agent to keep an AgentView (belief()) from now on; it may cost time.
  virtual void keepView() {}
  virtual const AgentView* belief() const { return nullptr; }
  // Told after act() when something else drove the car this tick (the
  // expert's segments of DAgger): the control the car drove with. An agent
  // whose belief reads its own last control (MilePolicy) takes this instead.
  virtual void drove(const VehicleControl& /*applied*/) {}
  // An agent that observes each tick's outcome as a sink does (a Python
  // agent's observation is made right after the World ticks, as in Env and
  // in a collected frame) returns that sink; the loop adds it after the
  // monitors.
  virtual EpisodeSink* observer() { return nullptr; }
  // A learned agent whose model imagines the future of given actions
  // (agents/world_model.h): what `imagine` scores. Null for the others.
  virtual WorldModel* worldModel() { return nullptr; }
  // Forks (docs/world.md): what of the agent decides its next controls. An
  // agent that cannot save its state says so, naming itself.
  virtual void saveState(StateWriter& /*out*/) const {
    throw StateError("agent " + name() + " cannot be forked: it does not save its state");
  }
  virtual void loadState(StateReader& /*in*/) {
    throw StateError("agent " + name() + " cannot be forked: it does not load a state");
  }
};

// An agent that drives with a control other than the demonstration it stands
// for (steering noise, DAgger): collection records intended(), the expert's
// own control of the tick, and steerOffset(), the applied steering minus it.
class Demonstration : public Agent {
 public:
  virtual const VehicleControl& intended() const = 0;
  virtual double steerOffset() const = 0;
};

}  // namespace dt
