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
  // > 0: every episode ends after this many simulated seconds (as the suite
  // key max_seconds): set-up and teardown, where leaks live, come more often.
  double max_seconds = 0;
};

struct SoakResult {
  std::vector<double> rss_mb;  // after each episode
  // glibc's count of the bytes the program holds (mallinfo2: in use in the
  // main arena plus mmapped blocks), after each episode: a leak grows it,
  // the allocator keeping freed pages does not.
  std::vector<double> heap_mb;
  std::vector<double> steps_per_s;  // each episode's ticks / wall s
  uint64_t ticks = 0;
  uint64_t nan_ticks = 0;  // ticks after which an actor's pose or velocity was not finite
  int nan_episodes = 0;    // episodes with a non-finite figure (score, reward, speed)
  double wall_s = 0;
  // rss_mb.back() - rss_mb.front(): growth after the first episode, whose
  // caches (planner, renderer, allocator pools) are counted as set-up.
  double growthMb() const;
  double heapGrowthMb() const;
  nlohmann::json json() const;
};

SoakResult runSoak(const SoakOptions& o);

// This process's resident memory in MB (/proc/self/statm).
double residentMb();
// The bytes malloc has handed out and not had back, in MB (mallinfo2).
double heapInUseMb();

}  // namespace dt
