// Evaluation suites: towns x weathers x seeded routes, as CARLA's benchmarks.
// Built in: smoke (one short route), train (training towns x training
// weathers) and test (held-out towns x test weathers); or a YAML file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "agents/scenario.h"

namespace dt {

struct SuiteEntry {
  std::string town, weather;
  uint64_t route_seed = 0;
  // The generalisation grid's cell: tt, tn, nt or nn (training or new town x
  // training or new weather); empty outside a grid.
  std::string cell;
  // >= 0: this entry's traffic and walkers per km of the town's roads
  // (the grid's traffic levels), instead of the suite's counts; per km of its
  // driving lanes where per_lane_km (the `mile` suite: Town05's density).
  double vehicles_per_km = -1, walkers_per_km = -1;
  bool per_lane_km = false;
};

struct Suite {
  std::string name, description;
  std::vector<SuiteEntry> entries;
  // The set-up every episode of the suite shares (route lengths, traffic,
  // walkers, parked cars); each entry gives its weather and route seed, each
  // repetition its number.
  ScenarioSpec scene;
  double max_seconds = 0;  // > 0: an episode ends after this long (scored as it stands)
};

const std::vector<Suite>& builtinSuites();
// A built-in suite by name or a YAML file (towns, weathers, routes_per_pair,
// route_length_m: [min, max], seed, vehicles, walkers, jaywalkers, parked_per_km,
// max_seconds; vehicles_per_lane_km and walkers_per_lane_km instead of the
// counts). Throws InputError naming what is wrong.
Suite loadSuite(const std::string& name_or_file);

// A suite entry's scene for one repetition: its weather and route seed, and
// a traffic level scaled to the town (so many per km of its roads, or of its
// lanes). Every agent meets the identical episode: same route, same seeds.
ScenarioSpec entryScene(const Suite& suite, const SuiteEntry& e, const Town& town, int rep);

// NoCrash's traffic levels, as densities per km of road (so that towns of
// every size are as busy): empty, regular, dense.
struct TrafficLevel {
  std::string name;
  double vehicles_per_km, walkers_per_km;
};
const std::vector<TrafficLevel>& trafficLevels();

// Town05, MILE's test town: 120 vehicles and 120 walkers over its 18.65 km
// of driving lanes outside junctions (3.95 km of road), about 6.4 of each a
// km of lane (docs/evaluation.md).
constexpr double kTown05LaneKm = 18.65;
constexpr double kTown05PerLaneKm = 120 / kTown05LaneKm;

// The generalisation grid on `base`'s route settings (lengths, time cap,
// jaywalkers, parked cars): the four cells tt, tn, nt, nn (the training or
// held-out towns x the training or test weathers), each with at least 16
// routes, at traffic level `traffic`; `parked_per_km` >= 0 overrides the
// parked cars. Named "<base>-grid" ("grid" for the built-in one). Throws
// InputError for an unknown traffic level.
Suite gridSuite(const Suite& base, const std::string& traffic, int parked_per_km = -1);
const std::vector<std::string>& gridCells();

}  // namespace dt
