// The privileged expert: route + OMPL local plan + speed plan + tracker.
// It drives the route like RouteFollower; when a vehicle blocks the route
// ahead (standing a while, and not queueing for a light, a sign or a junction)
// it plans a Reeds-Shepp detour round it with the named OMPL planner (inside
// the drivable area, near the route, clear of standing vehicles and of the
// predicted footprints of oncoming vehicles and walkers), follows the detour
// while it stays valid and replans when it does not. Moving traffic, walkers,
// lights, stop signs and junction right of way are the speed plan's.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "agents/route_follower.h"
#include "planners/motion.h"

namespace dt {

struct ExpertOptions {
  std::string planner = "rrtconnect";
  FollowerOptions follow;
  double horizon = 30.0;            // m ahead looked at for blockages
  double standing_speed = 0.3;      // m/s: slower than this is an obstacle to go round
  double clearance = 0.7;           // m kept to standing vehicles
  double corridor = 6.0;            // m either side of the route the detour may use
  long max_checks = 3000;           // per plan: ~50 ms of state checks on an idle 2-core machine
  double time_budget_s = 0.5;       // s per plan: a cap only a machine 10x slower reaches
  int retry_ticks = 10;             // after a failed plan, wait this long before trying again
  double rejoin_m = 20.0;           // m past the (last) blocker's centre where the detour ends
  double chain_gap = 28.0;          // m: blockers closer, centre to centre, are gone round as one
  double pull_out_gap = 9.0;        // m between the blocker's centre and where to wait behind it
  double standing_time_s = 6.0;     // a vehicle standing this long, not queueing, blocks the route
  double comfort_lock = 0.45;       // rad: front wheel angle detours are planned at
  double pull_out_clearance = 0.3;  // m kept to standing vehicles when pulling out from close
  // Where the planner finds no detour round a blocker ahead, a lane change
  // (an S-curve at one of these radii out of the lane, ending
  // lane_change_margin short of the blocker's rear, then past it and back
  // in), checked with `clearance`; none when empty.
  std::vector<double> lane_change_radii = {20.0, 14.0, 9.0};
  double lane_change_margin = 3.0;  // m
};

class Expert : public Agent {
 public:
  Expert(const Town& town, const Route& route, ExpertOptions opt = {});
  std::string name() const override { return "expert:" + opt_.planner; }
  VehicleControl act(const World& world, int vehicle) override;

  const RouteFollower& follower() const { return follower_; }
  const std::vector<double>& planTimes() const { return plan_times_; }  // s, every plan attempted
  bool detouring() const { return !detour_.empty(); }
  void saveState(StateWriter& out) const override;
  void loadState(StateReader& in) override;

 private:
  // An S-curve out of the lane at the given turning radius, parallel to the
  // start heading for `ahead` metres, then a transition to `rejoin`; empty
  // when no such curve (either side, out to 1 rad) is valid.
  // With `lead` > 0 it first goes straight on, so that the curve out ends
  // `lead` metres ahead of `from` (a lane change from afar; at once where
  // the curve out is longer than that).
  Polyline pullOut(const Pose2& from, double radius, double ahead, const Pose2& rejoin,
                   const std::vector<Polygon>& obstacles, const std::vector<Polygon>& predicted,
                   double half_len, double half_width, double lead = 0.0) const;
  bool valid(const Pose2& s, const std::vector<Polygon>& obstacles,
             const std::vector<Polygon>& predicted, double half_len, double half_width) const;

  // What act() sees of the others each tick.
  struct OnPath {
    double s;  // along the route
    int id;
    bool standing;
  };
  struct Surroundings {
    // Standing vehicles near the route ahead, grown by `clearance` (and, in
    // `tight`, by `pull_out_clearance`), and their ids.
    std::vector<Polygon> obstacles, tight;
    std::vector<int> standing;
    // Predicted footprints of walkers and of vehicles that do not go our way.
    std::vector<Polygon> predicted;
    std::vector<OnPath> on_path;  // vehicles on the route ahead, nearest first
    std::vector<int> passed;      // standing vehicles more than 10 m behind
  };
  // The nearest vehicle that blocks the route and the row right in front of it.
  struct Blockage {
    double s = -1, end = -1;  // along the route: the first blocker's and the last's
    std::vector<int> chain;   // their ids
  };
  Surroundings look(const World& world, int vehicle, const ActorState& me, const Pose2& pose);
  Blockage findBlockage(const std::vector<OnPath>& on_path, double tick_s) const;
  double holdPoint(const std::vector<OnPath>& on_path) const;
  bool nearJunction(double at) const;
  void keepDetourWhileValid(const Surroundings& around, const Pose2& pose, const ActorState& me);
  void planDetour(const Surroundings& around, const Blockage& block, const Pose2& pose,
                  const ActorState& me);
  const Town& town_;
  ExpertOptions opt_;
  RouteFollower follower_;
  Polyline detour_;
  std::vector<int> avoided_;
  std::vector<int> chain_;    // the blockers in a row that the detour goes round
  bool pulling_out_ = false;  // the detour is a pull-out, checked with pull_out_clearance
  std::vector<double> plan_times_;
  uint64_t plans_ = 0;
  int wait_ = 0;                       // ticks until the next plan may be tried
  std::map<int, int> standing_ticks_;  // vehicle -> ticks seen standing
};

}  // namespace dt
