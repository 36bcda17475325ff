// `dreamtown bench soak`: many episodes back to back in one process, through
// evaluate()'s one Episode loop (every town built before the first), with the
// resident memory after each. What a long evaluation or collection would
// meet: a leak shows as memory that grows with the episodes, a slow
// accumulation as a step rate that falls.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dt {

struct SoakOptions {
  int episodes = 20;           // at least; up to a repetition count more (whole entries)
  std::string suite = "test";  // its entries in turn, repetition after repetition
  std::string agent = "expert:rrtconnect";
};

struct SoakResult {
  std::vector<double> rss_mb;       // after each episode
  std::vector<double> steps_per_s;  // each episode's ticks / wall s
  uint64_t ticks = 0;
  uint64_t nan_ticks = 0;  // ticks after which an actor's pose or velocity was not finite
  int nan_episodes = 0;    // episodes with a non-finite figure (score, reward, speed)
  double wall_s = 0;
  // rss_mb.back() - rss_mb.front(): growth after the first episode, whose
  // caches (planner, renderer, allocator pools) are counted as set-up.
  double growthMb() const;
  nlohmann::json json() const;
};

SoakResult runSoak(const SoakOptions& o);

// This process's resident memory in MB (/proc/self/statm).
double residentMb();

}  // namespace dt
