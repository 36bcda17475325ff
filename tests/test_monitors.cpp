#include <gtest/gtest.h>

#include "agents/episode.h"
#include "agents/route_follower.h"
#include "eval/monitors.h"
#include "world/town_catalog.h"

using namespace dt;

namespace {

TownPtr harbor() {
  static TownPtr t = makeTown("Harbor");
  return t;
}

// Holds one control forever.
struct Constant : Agent {
  VehicleControl c;
  explicit Constant(VehicleControl v) : c(v) {}
  std::string name() const override { return "constant"; }
  VehicleControl act(const World&, int) override { return c; }
};

int count(const RouteLog& log, const std::string& type) {
  int n = 0;
  for (const auto& i : log.infractions) n += i.type == type;
  return n;
}

// A signalised lane (length > 50 m) whose light stays red for the first 12 s of `seed`.
LaneId redLane(const TownPtr& town, uint64_t seed) {
  World probe(town, {}, seed);
  std::vector<int> red(town->lanes().size(), 0);
  for (int t = 0; t < 120; ++t, probe.tick())
    for (const auto& l : town->lanes())
      if (l.signal_group != kNone && l.length() > 50)
        red[l.id] += *probe.laneLight(l.id) == LightState::Red;
  for (const auto& l : town->lanes())
    if (red[l.id] == 120) return l.id;
  return kNone;
}

}  // namespace

TEST(Monitor, ACarefulDriverCompletesItsRouteCleanly) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(250, 450, 11);
  World w(town, {}, 11);
  const RouteStep& s0 = route.steps.front();
  const int car = w.spawnVehicle("sedan", town->lane(s0.lane).centre.poseAt(s0.s_begin));
  RouteFollower driver(*town, route);
  RouteMonitor mon(*town, route);
  const auto r = runEpisode(w, {car, &driver}, {}, {&mon}, 3000);
  EXPECT_TRUE(r.stopped_by_sink);
  EXPECT_EQ(mon.endReason(), "completed");
  EXPECT_TRUE(mon.log().completed);
  EXPECT_TRUE(mon.log().infractions.empty()) << mon.log().infractions.front().type;
  EXPECT_LT(mon.log().outside_lanes_m, 0.02 * mon.log().distance_completed_m);
  const RouteScore s = scoreRoute(mon.log());
  EXPECT_NEAR(s.route_completion, 100, 1e-9);
  EXPECT_GT(s.driving_score, 97);
}

TEST(Monitor, RunningARedLightIsCountedOnce) {
  auto town = harbor();
  const LaneId lane = redLane(town, 7);
  ASSERT_NE(lane, kNone);
  const Lane& L = town->lane(lane);
  RoutePlanner rp(*town);
  const Route route = rp.plan(lane, 3.0, town->lane(L.successors.front()).successors.front(), 25.0);
  World w(town, {}, 7);
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  FollowerOptions reckless;
  reckless.obey_lights = false;
  RouteFollower driver(*town, route, reckless);
  RouteMonitor mon(*town, route);
  runEpisode(w, {car, &driver}, {}, {&mon}, 600);
  EXPECT_EQ(count(mon.log(), "red_light"), 1);
  EXPECT_NEAR(scoreRoute(mon.log()).infraction_penalty, 70, 1.0);
}

TEST(Monitor, ARearEndCollisionIsOneVehicleCollision) {
  auto town = harbor();
  LaneId lane = kNone;
  for (const auto& l : town->lanes())
    if (!l.isConnector() && l.length() > 70) lane = l.id;
  const Lane& L = town->lane(lane);
  RoutePlanner rp(*town);
  const Route route = rp.plan(lane, 3.0, lane, L.length() - 6.0);
  World w(town);
  const int parked = w.spawnVehicle("van", L.centre.poseAt(40.0));
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  FollowerOptions blind;
  blind.perception = 0.0;  // sees nothing ahead
  RouteFollower driver(*town, route, blind);
  Constant hold({0, 1, 0});
  RouteMonitor mon(*town, route);
  runEpisode(w, {car, &driver}, {{parked, &hold}}, {&mon}, 150);
  EXPECT_EQ(count(mon.log(), "collision_vehicle"), 1);
  EXPECT_EQ(count(mon.log(), "collision_static"), 0);
}

TEST(Monitor, LeavingTheRouteEndsItAsADeviation) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(300, 600, 2);
  World w(town);
  const RouteStep& s0 = route.steps.front();
  const int car = w.spawnVehicle("compact", town->lane(s0.lane).centre.poseAt(s0.s_begin));
  // A gentle constant right turn: a circle of about 25 m radius that leaves the route.
  Constant wander({0.35, 0, 0.15});
  RouteMonitor tight(*town, route);
  runEpisode(w, {car, &wander}, {}, {&tight}, 1200);
  EXPECT_EQ(tight.endReason(), "route deviation");
  EXPECT_EQ(count(tight.log(), "route_deviation"), 1);
  EXPECT_FALSE(tight.log().completed);
  EXPECT_LT(scoreRoute(tight.log()).route_completion, 20);
}

TEST(Monitor, StandingStillTimesOut) {
  auto town = harbor();
  LaneId lane = kNone;
  for (const auto& l : town->lanes())
    if (!l.isConnector() && l.length() > 60) lane = l.id;
  const Lane& L = town->lane(lane);
  RoutePlanner rp(*town);
  const Route route = rp.plan(lane, 3.0, lane, 53.0);  // 50 m: timeout at 0.8 * 50 + 5 = 45 s
  World w(town);
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  Constant brake({0, 1, 0});
  RouteMonitor mon(*town, route);
  const auto r = runEpisode(w, {car, &brake}, {}, {&mon}, 2000);
  EXPECT_EQ(mon.endReason(), "timeout");
  EXPECT_NEAR(r.sim_seconds, 0.8 * mon.log().route_length_m + 5, 0.25);
  EXPECT_NEAR(scoreRoute(mon.log()).driving_score, 0, 1.0);
}
