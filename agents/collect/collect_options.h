// What `dreamtown collect` is asked to do (agents/collect/collect.h): the
// options of a collection, apart from the job so that the recordings of an
// episode (agents/collect/recording.h) can read them.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/scenario.h"
#include "planners/route.h"

namespace dt {

// What collect draws from unless told otherwise: 300-1500 m routes, traffic
// counts drawn per episode.
inline ScenarioSpec collectionScene() {
  ScenarioSpec s;
  s.min_route_m = 300;
  s.max_route_m = 1500;
  s.shrink_route = true;
  s.vehicles = s.walkers = s.parked_per_km = -1;
  return s;
}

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
  // Counterfactual branches (agents/collect/branches.h): at forks every
  // branch_every_s seconds, `branches` branches of branch_lead_s seconds of
  // the expert, then branch_horizon_s of other actions, each its own file.
  int branches = 0;
  double branch_horizon_s = 2.0, branch_every_s = 10.0, branch_lead_s = 1.0;
  // Off on all but one of several processes sharing one directory (MPI ranks):
  // that one writes the manifest once the others are done.
  bool write_manifest = true;
};

}  // namespace dt
