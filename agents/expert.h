// The privileged expert: route + OMPL local plan + speed plan + tracker.
// It drives the route like RouteFollower; when a standing vehicle blocks the
// route ahead it plans a Reeds-Shepp detour round it with the named OMPL
// planner (inside the drivable area, near the route, clear of standing
// vehicles), follows the detour while it stays valid and replans when it does
// not. Moving traffic, walkers, lights and stop signs are the speed plan's.
#pragma once

#include <string>
#include <vector>

#include "agents/route_follower.h"
#include "planners/motion.h"

namespace dt {

struct ExpertOptions {
  std::string planner = "rrtconnect";
  FollowerOptions follow;
  double horizon = 30.0;        // m ahead looked at for blockages
  double standing_speed = 0.3;  // m/s: slower than this is an obstacle to go round
  double clearance = 0.5;       // m kept to standing vehicles
  double corridor = 6.0;        // m either side of the route the detour may use
  double time_budget_s = 0.05;  // per plan
  int retry_ticks = 10;         // after a failed plan, wait this long before trying again
};

class Expert : public Agent {
 public:
  Expert(const Town& town, const Route& route, ExpertOptions opt = {});
  std::string name() const override { return "expert:" + opt_.planner; }
  VehicleControl act(const World& world, int vehicle) override;

  const RouteFollower& follower() const { return follower_; }
  const std::vector<double>& planTimes() const { return plan_times_; }  // s, every plan attempted
  bool detouring() const { return !detour_.empty(); }

 private:
  bool valid(const Pose2& s, const std::vector<Polygon>& obstacles, double half_len,
             double half_width) const;
  const Town& town_;
  ExpertOptions opt_;
  RouteFollower follower_;
  Polyline detour_;
  std::vector<int> avoided_;
  std::vector<double> plan_times_;
  uint64_t plans_ = 0;
  int wait_ = 0;  // ticks until the next plan may be tried
};

}  // namespace dt
