// Counterfactual data (`collect --branches K`, docs/datasets.md): along an
// expert episode, every `every_s` seconds the episode is forked (docs/world.md)
// `lead_s` before the fork tick, and K branches are driven from there: the
// expert as in the parent for the lead-in (so a branch's first frames are its
// parent's, bit for bit, and a sequence window has context before the
// actions change), then `horizon_s` of other actions: brake, left, right,
// keep, and beyond four, sampled ones (seeded). Each branch is its own episode
// file, epKKKKKK_<town>_<weather>_f<fork tick>_<branch>.h5, with root
// attributes role "branch", parent, fork_tick, branch and lead_frames. The
// recorded action stays the expert's (what it would do from the branch's
// states); the applied one is the branch's.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "agents/collect/recording.h"
#include "agents/collect/steer_noise.h"
#include "agents/expert.h"

namespace dt {

// The names of a fork's K branches, in order: brake, left, right, keep, then
// sampled5, sampled6, ... (a seeded random action every half second).
std::vector<std::string> collectBranchNames(int k);

// A branch's cleaning: its collisions, red lights and leaving the route are
// what its actions did, the outcome a world model learns to predict: only
// the frame of each violation goes, and there is no minimum length.
CleaningRule branchCleaningRule(const CollectOptions& o);

// Forks one parent episode; made per episode, its scene built at the first fork.
class Brancher {
 public:
  // `parent`: the ego's recording; `driver`: the ego's agent (the expert
  // under steering noise, or none).
  Brancher(const Context& cx, Recording& parent, const SteerNoise& driver);
  ~Brancher();
  // Before each tick of `episode` (the parent): forks when one is due.
  void beforeTick(const Episode& episode);
  // The branches' files, closed, with their cleaning.
  std::vector<std::pair<std::unique_ptr<Recording>, Cleaning>>& closed() { return closed_; }
  // The file names of episode `file`'s branches start with this.
  static std::string prefix(const std::string& file);

 private:
  struct Scene;
  void fork(const Episode& episode, uint64_t fork_tick);
  const Context& cx_;
  Recording& parent_;
  const SteerNoise& driver_;
  uint64_t lead_ = 0, horizon_ = 0, every_ = 0;
  std::unique_ptr<Scene> scene_;
  std::vector<std::pair<std::unique_ptr<Recording>, Cleaning>> closed_;
};

}  // namespace dt
