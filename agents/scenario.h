// One episode's set-up, shared by evaluation and collection: a World in a
// town and (jittered) weather, the ego at the start of a seeded random route,
// standing cars parked in the route's lanes, roaming traffic and walkers.
// Everything follows from the spec: the same spec is the same episode.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/traffic.h"
#include "planners/route.h"

namespace dt {

struct ScenarioSpec {
  std::string weather = "ClearNoon";
  uint64_t route_seed = 0;
  int repetition = 0;
  double min_route_m = 500, max_route_m = 2000;
  // When the town has no route of min-max m (a small imported map), take the
  // longer half of the routes it has instead of failing (render, collect).
  bool shrink_route = false;
  int vehicles = 0, walkers = 0;
  double jaywalkers = 0.1;
  int parked_per_km = 0;
  // When > 0, instead of parked_per_km's at most one car a lane of the route:
  // a car about every this many metres of the route (0.75-1.25 of it, drawn),
  // in its road lanes away from junctions, so that short episodes meet
  // several (collect --parked-every).
  double parked_every_m = 0;
  std::string ego_blueprint = kEgoBlueprint;
  std::string traffic_planner = "rrtconnect";
  int substeps = WorldConfig{}.substeps;  // physics substeps a tick
  // More cars driven from outside (Python's MultiAgentEnv), each at the start
  // of its own seeded route, at least 20 m from every other such car.
  int extra_egos = 0;
};

class Scenario {
 public:
  Scenario(TownPtr town, const ScenarioSpec& spec);
  World& world() { return *world_; }
  const World& world() const { return *world_; }
  int ego() const { return ego_; }
  const Route& route() const { return route_; }
  // The ego and the extra egos (ScenarioSpec::extra_egos), and their routes.
  const std::vector<int>& egos() const { return egos_; }
  const std::vector<Route>& egoRoutes() const { return ego_routes_; }
  // Every other driven vehicle (parked cars, traffic) and the walkers.
  const std::vector<Driver>& others() const { return others_; }
  std::vector<WorldController*> controllers() { return traffic_->controllers(); }
  const Traffic& traffic() const { return *traffic_; }
  // Junction right of way shared with the traffic: give it to the ego's expert.
  JunctionArbiter* arbiter() { return traffic_->arbiter(); }
  // The ego's expert's options: the named planner and the traffic's arbiter.
  ExpertOptions expertOptions(const std::string& planner = "rrtconnect") {
    ExpertOptions o;
    o.planner = planner;
    o.follow.arbiter = arbiter();
    return o;
  }
  int parkedCars() const { return static_cast<int>(parked_.size()); }
  const std::vector<int>& parkedIds() const { return parked_; }
  int trafficVehicles() const { return static_cast<int>(traffic_->vehicleIds().size()); }
  const Weather& weather() const { return world_->config().weather; }

 private:
  struct Parked : Agent {
    std::string name() const override { return "parked"; }
    VehicleControl act(const World&, int) override { return {0, 1, 0}; }  // handbrake on
    void saveState(StateWriter&) const override {}                        // it keeps none
    void loadState(StateReader&) override {}
  };
  Route route_;
  std::unique_ptr<World> world_;
  int ego_ = -1;
  std::vector<int> egos_;
  std::vector<Route> ego_routes_;
  Parked hold_;
  std::vector<int> parked_;
  std::unique_ptr<Traffic> traffic_;
  std::vector<Driver> others_;
};

}  // namespace dt
