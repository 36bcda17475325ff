// Background traffic: vehicles that roam the town on random routes (each one
// an Expert, so it obeys lights and stop signs, follows leaders with IDM and
// goes round what blocks its lane), junction right of way through a shared
// arbiter (junction_arbiter.h), and walkers (walkers.h). One place populates a World with traffic
// for evaluation and collection alike.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <vector>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/junction_arbiter.h"
#include "agents/walkers.h"

namespace dt {

// A traffic vehicle: an Expert on a random route; when the route ends it
// plans a new one from where it is, so it drives for as long as the episode.
class TrafficDriver : public Agent {
 public:
  TrafficDriver(const Town& town, uint64_t seed, ExpertOptions opt);
  std::string name() const override { return "traffic"; }
  VehicleControl act(const World& world, int vehicle) override;
  int routes() const { return routes_; }
  const Expert* expert() const { return expert_.get(); }              // the current route's
  const Route* route() const { return expert_ ? &route_ : nullptr; }  // the current one
  void reset() { expert_.reset(); }  // plan a new route from wherever it is next tick
  void saveState(StateWriter& out) const override;
  void loadState(StateReader& in) override;

 private:
  const Town& town_;
  uint64_t seed_;
  ExpertOptions opt_;
  Route route_;
  std::unique_ptr<Expert> expert_;
  int routes_ = 0;
};

struct TrafficOptions {
  int vehicles = 0, walkers = 0;
  double jaywalkers = 0.1;     // fraction of walkers that cross away from crosswalks
  double keep_clear_m = 25.0;  // no traffic spawned this close to the ego's start
  double stuck_s = 60.0;       // a traffic vehicle standing this long is moved elsewhere
  std::string planner = "rrtconnect";
  uint64_t seed = 0;
};

// Spawns and drives the traffic of one episode. The arbiter is shared with
// the ego's expert (pass arbiter() in its FollowerOptions) so that both yield
// to each other at junctions. Like CARLA's traffic manager respawning dormant
// vehicles, a traffic vehicle that has stood for `stuck_s` (a jam) is put down
// on a free spawn point out of the ego's sight and drives on from there.
class Traffic {
 public:
  Traffic(World& world, const TrafficOptions& opt, const Pose2& ego_start);
  std::vector<Driver> drivers();
  WorldController* walkers() { return crowd_.get(); }
  // Walkers and the unjamming of stuck traffic: run both before each tick.
  std::vector<WorldController*> controllers() { return {crowd_.get(), &unjam_}; }
  int teleports() const { return unjam_.teleports; }
  JunctionArbiter* arbiter() { return &arbiter_; }
  const std::vector<int>& vehicleIds() const { return vehicles_; }
  // The driver of traffic vehicle `id` (one of vehicleIds()).
  const TrafficDriver& driver(int id) const;

 private:
  struct Unjam : WorldController {
    Traffic* traffic = nullptr;
    std::map<int, int> still;  // vehicle -> ticks standing
    int teleports = 0;
    void control(World& world) override;
    // With the junction claims of the arbiter the traffic shares with the ego.
    void saveState(StateWriter& out) const override;
    void loadState(StateReader& in) override;
  };
  JunctionArbiter arbiter_;
  Unjam unjam_;
  int ego_ = -1;
  double stuck_s_ = 60;
  std::vector<int> vehicles_;
  std::vector<std::unique_ptr<TrafficDriver>> agents_;
  std::unique_ptr<WalkerCrowd> crowd_;
};

}  // namespace dt
