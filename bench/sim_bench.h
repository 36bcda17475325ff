// `dreamtown bench sim`: a World with vehicles driving (a simple pure-pursuit
// lane follower) and walkers pacing sidewalks, timed against raw Bullet
// stepping the same bodies with the same substeps and no logic.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "world/world.h"

namespace dt {

// Spawns `vehicles` sedans-and-friends and `walkers` walkers at spread-out spawn points.
struct Population {
  std::vector<int> vehicles, walkers;
  std::vector<LaneId> lane;    // per vehicle: the lane it follows
  std::vector<double> lane_s;  // per vehicle: where along it, last tick
  std::vector<int> walker_sidewalk;
  std::vector<double> walker_dir;  // +1 / -1 along the sidewalk path
  std::vector<double> walker_s;    // where along it, last tick
};
Population populate(World& w, int vehicles, int walkers, uint64_t seed);

// One tick of the simple drivers and walkers: pure pursuit along the lane
// graph at `target_speed`, walkers back and forth along their sidewalk.
void driveSimple(World& w, Population& pop, uint64_t seed, double target_speed = 8.0);

struct SimBenchOptions {
  std::string town = "Harbor";
  int vehicles = 50, walkers = 50, ticks = 1000;
  uint64_t seed = 1;
  WorldConfig world;
};

struct SimBenchResult {
  double ticks_per_s = 0, realtime_factor = 0, bullet_baseline_ticks_per_s = 0, ratio = 0;
  int vehicles = 0, walkers = 0, ticks = 0;
  double tick_s = 0;
  int substeps = 0;
  double mean_speed = 0;  // m/s over vehicles at the end: they really drive
  int contact_events = 0;
  std::string town, weather;
};

SimBenchResult runSimBench(const SimBenchOptions& opt);

}  // namespace dt
