// `dreamtown bench sim`: an episode's scene (agents/scenario.h: the expert ego,
// traffic on random routes, walkers) stepped through the Episode loop. The
// World's tick is timed against raw Bullet stepping the same scene's bodies
// with the same substeps and no logic of ours (World::setBulletOnly), the
// same drivers driving them; the whole step's rate is reported beside it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "world/world.h"

namespace dt {

struct SimBenchOptions {
  std::string town = "Harbor";
  int vehicles = 50, walkers = 50, ticks = 1000;  // vehicles: traffic beside the ego
  uint64_t seed = 1;                              // the scene's route seed
  std::string weather = "ClearNoon";
  int substeps = WorldConfig{}.substeps;
};

struct SimBenchResult {
  double ticks_per_s = 0, realtime_factor = 0, bullet_baseline_ticks_per_s = 0, ratio = 0;
  double episode_ticks_per_s = 0;  // whole Episode steps: drivers, walkers and the World's tick
  int vehicles = 0, walkers = 0, ticks = 0;  // vehicles: the ego and the traffic
  double tick_s = 0;
  int substeps = 0;
  double mean_speed = 0;  // m/s over vehicles at the end: they really drive
  int contact_events = 0;
  std::string town, weather;
};

SimBenchResult runSimBench(const SimBenchOptions& opt);

}  // namespace dt
