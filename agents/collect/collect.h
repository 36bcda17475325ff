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

#include "agents/collect/recorder.h"
#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/scenario.h"
#include "planners/route.h"
#include "world/episode_file.h"

namespace dt {

// What collect draws from unless told otherwise: 300-1500 m routes, traffic
// counts drawn per episode.
ScenarioSpec collectionScene();

struct CollectOptions {
  std::vector<std::string> towns, weathers;  // names (resolved: "train" expands)
  int episodes = 1;
  std::string out, rig = "front", planner = "rrtconnect";
  uint64_t seed = 0;
  int shard = 0, shards = 1;
  uint64_t max_ticks = 600;
  double min_usable_s = 12.0;  // CleaningRule::min_usable_s (agents/dataset/dataset.h)
  bool all_agents = false;     // also record every traffic vehicle, each with its own rig
  // Share of the ego's driving under steering impulses (agents/collect/steer_noise.h);
  // 0 = none. The recorded action stays the expert's.
  double steer_noise = 0.0;
  // DAgger (agents/collect/dagger.h): a learned driver, named by `learner` (e.g.
  // "mile:RUN/checkpoints/last.pt") and built per episode by make_learner
  // (learning/ holds torch), drives `learner_share` of the ego's ticks in
  // segments; the recorded action stays the expert's. Frames before a
  // violation are kept (their labels are the expert's correction, not the
  // driving that led to it); the crash's own 2 s still go.
  std::string learner;
  double learner_share = 0.5;
  // > 0: the expert takes over from the learner where something is this
  // near in its path, plus 1 s at its speed (DaggerOptions::takeover_gap).
  double learner_takeover_m = 0.0;
  // The set-up of every episode (agents/scenario.h): each episode sets its
  // weather and route seed and the traffic planner is `planner`; a count left
  // at -1 is drawn per episode from the episode's hash (20-40 vehicles, 20-60
  // walkers, 0-2 parked cars a km). The `test` suite's traffic is 40 / 60 / 2.
  // parked_every_m > 0: a parked car about every this many metres of route.
  ScenarioSpec scene = collectionScene();
  std::function<std::unique_ptr<Agent>(const TownPtr&, const Route&)> make_learner;
  // Off on all but one of several processes sharing one directory (MPI ranks):
  // that one writes the manifest once the others are done.
  bool write_manifest = true;
};

struct CollectResult {
  int episodes = 0, skipped = 0, files = 0;
  int discarded = 0;
  uint64_t frames = 0, usable_frames = 0, bytes = 0;
  uint64_t ego_ticks = 0, noised_ticks = 0;  // the ego's ticks, and those under a steering impulse
  uint64_t learner_ticks = 0;                // the ego's ticks driven by the learner
  uint64_t takeovers = 0;                    // learner segments the expert took over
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
