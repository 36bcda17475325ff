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
// max_seconds). Throws InputError naming what is wrong.
Suite loadSuite(const std::string& name_or_file);

}  // namespace dt
