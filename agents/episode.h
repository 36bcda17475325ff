// The one loop of DESIGN.md: an Episode steps a World at its fixed tick with
// its agents and hands every tick to sinks. Collection is an expert plus a
// recorder sink; evaluation is any agent plus monitor sinks.
#pragma once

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
};

// Moves what is not a driven vehicle (walkers) before each tick. Unlike
// agents and sinks it may change the World.
class WorldController {
 public:
  virtual ~WorldController() = default;
  virtual void control(World& world) = 0;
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

// Runs until a sink wants to stop or `max_ticks` pass. The ego acts last so
// its observation of the others' controls is the same in every run.
EpisodeResult runEpisode(World& world, Driver ego, const std::vector<Driver>& others,
                         const std::vector<EpisodeSink*>& sinks, uint64_t max_ticks,
                         const std::vector<WorldController*>& controllers = {});

}  // namespace dt
