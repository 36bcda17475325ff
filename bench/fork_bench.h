// `dreamtown bench fork`: what a fork costs (docs/world.md, "Forks"). A suite
// entry's scene (its traffic and walkers, the expert ego, the route monitor
// and reward) is driven to ticks 10, 300 and 1,000; at each the scene is
// forked and the time taken set beside the time of one tick of the same
// episode. At the last, the time to restore a saved state in place, the
// memory a fork holds, and whether a fork driven as the original stays bit
// for bit the same.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace dt {

struct ForkBenchOptions {
  std::string suite = "test";
  std::vector<int> at = {10, 300, 1000};  // ticks to fork at
  int repeats = 5;                        // forks timed at each (the median is kept)
  int exact_ticks = 100;                  // ticks a fork is driven beside the original
};

struct ForkBenchResult {
  std::string suite, town, weather;
  int vehicles = 0, walkers = 0;   // traffic vehicles (besides the ego and parked cars), walkers
  std::map<int, double> fork_ms;   // tick -> median time of fork()
  std::map<int, double> tick_ms;   // tick -> mean time of a tick in the stretch before it
  std::map<int, double> state_kb;  // tick -> size of the saved state
  double restore_ms = 0;           // loadState() at the last tick, in place
  double save_ms = 0;              // saveState() at the last tick
  double rebuild_ms = 0;           // of fork_ms: the scene built anew before its state is put in
  double fork_mb = 0;              // heap a fork holds (mean over `repeats` forks kept at once)
  bool bit_exact = false;          // a fork driven as the original: same state hash every tick
  int exact_ticks = 0;
};

ForkBenchResult runForkBench(const ForkBenchOptions& opt);

}  // namespace dt
