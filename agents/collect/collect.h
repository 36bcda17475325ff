// Expert dataset collection (`dreamtown collect`): episodes in the asked towns
// and weathers, each an Episode of the expert with the Recorder as a sink,
// written one HDF5 file per episode (world/episode_file.h) and listed in
// DIR/manifest.json. Episode k of seed s is always the same episode; a rerun
// skips episodes already whole on disk; --shard I/N takes every N-th.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/collect/collect_options.h"
#include "agents/collect/recorder.h"
#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/scenario.h"
#include "planners/route.h"
#include "world/episode_file.h"

namespace dt {

struct CollectResult {
  int episodes = 0, skipped = 0, files = 0;
  int discarded = 0;
  uint64_t frames = 0, usable_frames = 0, bytes = 0;
  uint64_t ego_ticks = 0, noised_ticks = 0;  // the ego's ticks, and those under a steering impulse
  uint64_t learner_ticks = 0;                // the ego's ticks driven by the learner
  uint64_t takeovers = 0;                    // learner segments the expert took over
  int branch_files = 0;                      // of `files`, the branches (--branches)
  uint64_t branch_frames = 0;
  double wall_s = 0;
  double physics_s = 0, agents_s = 0, render_s = 0, labels_s = 0, write_s = 0;
};

// The towns / weathers of a --towns / --weathers value: "train" (the training
// split), or a comma list of names; throws InputError naming the valid ones.
std::vector<std::string> resolveTowns(const std::string& spec);
std::vector<std::string> resolveWeathers(const std::string& spec);
CollectResult collect(const CollectOptions& opt);
// Rebuilds DIR/manifest.json from the whole episodes on disk (collect() calls
// it at the end unless told not to).
void writeCollectManifest(const CollectOptions& opt);

}  // namespace dt
