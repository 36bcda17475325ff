// The one loop (docs/architecture.md): an Episode steps a World at its fixed tick with
// its agents and hands every tick to sinks. Collection is an expert plus a
// recorder sink; evaluation is any agent plus monitor sinks.
#pragma once

#include <string>
#include <vector>

#include "agents/agent.h"
#include "world/world.h"

namespace dt {

class EpisodeSink {
 public:
  virtual ~EpisodeSink() = default;
  virtual void begin(const World& /*world*/, int /*ego*/) {}
  // After each World::tick(), with the control the ego applied for it.
  virtual void tick(const World& world, int ego, const VehicleControl& applied) = 0;
  virtual void end(const World& /*world*/, int /*ego*/) {}
  // A sink may end the episode (a monitor's termination rule).
  virtual bool wantsStop() const { return false; }
  // Forks (docs/world.md): what of the sink decides what it does next.
  virtual std::string sinkName() const { return "a sink"; }
  virtual void saveState(StateWriter& /*out*/) const {
    throw StateError(sinkName() + " of this episode cannot be forked: it does not save its state");
  }
  virtual void loadState(StateReader& /*in*/) {
    throw StateError(sinkName() + " of this episode cannot be forked: it does not load a state");
  }
};

// Moves what is not a driven vehicle (walkers) before each tick. Unlike
// agents and sinks it may change the World.
class WorldController {
 public:
  virtual ~WorldController() = default;
  virtual void control(World& world) = 0;
  virtual void saveState(StateWriter& /*out*/) const {
    throw StateError("a world controller of this episode cannot be forked: it saves no state");
  }
  virtual void loadState(StateReader& /*in*/) {
    throw StateError("a world controller of this episode cannot be forked: it loads no state");
  }
};

struct Driver {
  int vehicle;
  Agent* agent;
};

struct EpisodeResult {
  uint64_t ticks = 0;
  double sim_seconds = 0;
  bool stopped_by_sink = false;
  double agents_s = 0, physics_s = 0, sinks_s = 0;  // wall time in each phase
};

// One episode, a tick at a time: begin(), step() until done(), end(). The
// ego's control comes from its agent, or from outside the loop (a Python
// environment, a viewer, a debugger) through step(control). Each tick the
// controllers move the walkers, the other drivers act, then the ego, so that
// its observation of the others' controls is the same in every run; then the
// World ticks and every sink sees the result.
class Episode {
 public:
  Episode(World& world, Driver ego, std::vector<Driver> others, std::vector<EpisodeSink*> sinks,
          uint64_t max_ticks, std::vector<WorldController*> controllers = {});
  void begin();
  // The first half of a tick: the controllers move the walkers and the other
  // drivers choose their controls. step() does it when it has not been done;
  // calling it first lets an outside driver observe the World exactly as the
  // ego's agent would inside the loop, before it chooses (Python's Env).
  void prepare();
  bool prepared() const { return prepared_; }
  // The ego's agent drives this tick; returns the control it applied.
  VehicleControl step();
  // `ego_control` (clamped) drives this tick instead of the ego's agent.
  VehicleControl step(const VehicleControl& ego_control);
  void end();

  // A sink wants to stop, or max_ticks have passed.
  bool done() const { return stopped_ || result_.ticks >= max_ticks_; }
  bool begun() const { return begun_; }
  bool ended() const { return ended_; }
  World& world() { return world_; }
  const World& world() const { return world_; }
  int ego() const { return ego_.vehicle; }
  uint64_t maxTicks() const { return max_ticks_; }
  const EpisodeResult& result() const { return result_; }

  // Forks (docs/world.md): the episode's own counters, the World, then each
  // controller, driver and sink in order. loadState() needs an Episode set
  // up as the saved one was (the same scenario, agents and sinks); each part
  // checks that the state fits it. The wall times are not state.
  // Without the ego's agent or the sinks (`imagine`'s branches drive the ego
  // from outside and carry the monitors they need themselves), the state
  // loads into an Episode without them, whose sinks keep their own state.
  void saveState(StateWriter& out, bool ego_agent = true, bool sinks = true) const;
  void loadState(StateReader& in);

 private:
  VehicleControl advance(const VehicleControl* ego_control);
  World& world_;
  Driver ego_;
  std::vector<Driver> others_;
  std::vector<EpisodeSink*> sinks_;
  std::vector<WorldController*> controllers_;
  uint64_t max_ticks_;
  bool begun_ = false, ended_ = false, stopped_ = false, prepared_ = false;
  EpisodeResult result_;
};

// The whole episode in one call: begin, step until done, end.
EpisodeResult runEpisode(World& world, Driver ego, const std::vector<Driver>& others,
                         const std::vector<EpisodeSink*>& sinks, uint64_t max_ticks,
                         const std::vector<WorldController*>& controllers = {});

}  // namespace dt
