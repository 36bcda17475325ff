// One vehicle's demonstration in one episode file (collect's ego, its
// --all-agents traffic and its --branches): the route's monitor and reward,
// the Recorder, and the cleaning rule applied when the file closes.
#pragma once

#include <string>

#include "agents/collect/collect_options.h"
#include "agents/collect/recorder.h"
#include "agents/dataset/dataset.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "agents/scenario.h"
#include "world/episode_file.h"

namespace dt {

class Renderer;
class BevRenderer;
struct Rig;

// Episode k of a collection: its town, weather, file name and set-up.
struct EpisodePlan {
  int index;
  std::string town, weather, file;
  ScenarioSpec spec;
  uint64_t hash = 0;  // of (seed, index): the episode's draws come from it
};

// The cleaning rule of a collection: the defaults, with its --min-usable-s.
CleaningRule cleaningRuleOf(const CollectOptions& o);

// What every recording of one episode shares.
struct Context {
  const CollectOptions& o;
  const EpisodePlan& ep;
  const Rig& rig;
  Renderer& renderer;
  BevRenderer& bev;
  Scenario& sc;
  double hz;
};

struct Recording : EpisodeSink {
  // `role`: "ego", "traffic" or "branch" (root attributes role, vehicle, vehicle_route).
  Recording(const Context& cx, std::string file_path, int vehicle, const std::string& role,
            int route_index, const Route& route);
  void begin(const World& w, int) override;
  // Every recorded vehicle is ticked with its own id and the control it applied.
  void tick(const World& w, int, const VehicleControl&) override;
  bool wantsStop() const override { return mon.wantsStop(); }
  std::string endReason() const { return mon.outcome(); }
  // Ends the file: the last frame, the cleaning rule's verdict, the rename.
  // The infractions from `first_infraction` on are cleaned, `t0_s` earlier
  // (a branch's monitor carries its parent's, whose times count from the
  // parent's start).
  Cleaning close();

  std::string path;
  int id;
  double hz;
  CleaningRule rule;
  size_t first_infraction = 0;
  double t0_s = 0;
  RouteMonitor mon;
  RewardMonitor rew;
  EpisodeWriter out;
  Recorder rec;
};

}  // namespace dt
