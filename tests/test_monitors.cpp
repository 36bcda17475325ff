#include <gtest/gtest.h>

#include "agents/episode.h"
#include "agents/monitors.h"
#include "agents/route_follower.h"
#include "eval/leaderboard.h"
#include "tests/support.h"

using namespace dt;
using dt::test::Constant;
using dt::test::harbor;

namespace {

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
  const int car = w.spawnVehicle("sedan", route.start(*town));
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

TEST(Monitor, SpeedStatsTellAPlannedDriverFromFullThrottle) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(250, 450, 11);
  const RouteStep& s0 = route.steps.front();
  const Pose2 start = route.start(*town);
  World w(town, {}, 11);
  RouteFollower driver(*town, route);
  SpeedMonitor careful(*town);
  runEpisode(w, {w.spawnVehicle("sedan", start), &driver}, {}, {&careful}, 600);
  const SpeedStats c = careful.stats();
  EXPECT_GT(c.mean_mps, 2.0);
  EXPECT_GE(c.max_mps, c.mean_mps);
  EXPECT_LE(c.max_mps, 1.1 * town->lane(s0.lane).speed_limit);
  EXPECT_EQ(c.over_limit_s, 0.0);
  // Full throttle, straight on: over the limit within seconds (until it leaves
  // the road and hits something).
  World w2(town, {}, 11);
  Constant floor({1.0, 0, 0});
  SpeedMonitor fast(*town);
  runEpisode(w2, {w2.spawnVehicle("sedan", start), &floor}, {}, {&fast}, 150);
  const SpeedStats f = fast.stats();
  EXPECT_GT(f.max_mps, 1.1 * town->lane(s0.lane).speed_limit);
  EXPECT_GT(f.over_limit_s, 0.0);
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
  EXPECT_NEAR(scoreRoute(mon.log()).infraction_penalty, 0.70, 0.01);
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
  RouteMonitor mon(*town, route), told(*town, route);
  told.markParked({parked});  // as evaluate does with the Scenario's parked cars
  runEpisode(w, {car, &driver}, {{parked, &hold}}, {&mon, &told}, 150);
  EXPECT_EQ(count(mon.log(), "collision_vehicle"), 1);
  EXPECT_EQ(count(mon.log(), "collision_static"), 0);
  for (const Infraction& i : mon.log().infractions)
    EXPECT_EQ(i.with, i.type == "collision_vehicle" ? "vehicle" : "");  // what was hit
  // Told which cars are parked, the same collision names it; the score is the same.
  EXPECT_EQ(count(told.log(), "collision_vehicle"), 1);
  for (const Infraction& i : told.log().infractions)
    EXPECT_EQ(i.with, i.type == "collision_vehicle" ? "parked car" : "");
  EXPECT_EQ(scoreRoute(told.log()).driving_score, scoreRoute(mon.log()).driving_score);
}

TEST(Monitor, LeavingTheRouteEndsItAsADeviation) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(300, 600, 2);
  World w(town);
  const int car = w.spawnVehicle("compact", route.start(*town));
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
  EXPECT_EQ(mon.outcome(), "timeout");
  EXPECT_NEAR(r.sim_seconds, 0.8 * mon.log().route_length_m + 5, 0.25);
  EXPECT_NEAR(scoreRoute(mon.log()).driving_score, 0, 1.0);
  // A loop run to the monitor's tick limit ends by the timeout, just before it.
  const uint64_t limit = mon.tickLimit(w.config().tick_s);
  EXPECT_GT(limit, r.ticks);
  EXPECT_LE(limit, r.ticks + 12);
  // A loop stopped by its own limit before any rule: the outcome says so.
  World w2(town);
  const int car2 = w2.spawnVehicle("sedan", L.centre.poseAt(3.0));
  RouteMonitor cut(*town, route);
  runEpisode(w2, {car2, &brake}, {}, {&cut}, 20);
  EXPECT_TRUE(cut.endReason().empty());
  EXPECT_EQ(cut.outcome(), kTickLimitReason);
  EXPECT_EQ(cut.outcome(), "tick limit");
}

#include "agents/reward.h"

TEST(Reward, TermsMatchHandComputedValues) {
  // On target, centred, aligned, steady: 1.
  EXPECT_NEAR(tickReward(6, 6, 0, 0, 0).total(), 1.0, 1e-12);
  // 3 m/s short of 6: speed 0.5; 1 m off centre: -0.5; 0.2 rad: -0.2; a steering jerk: -0.1.
  const TickReward r = tickReward(3, 6, -1.0, 0.2, 0.05);
  EXPECT_NEAR(r.speed, 0.5, 1e-12);
  EXPECT_NEAR(r.position, -0.5, 1e-12);
  EXPECT_NEAR(r.rotation, -0.2, 1e-12);
  EXPECT_NEAR(r.action, -0.1, 1e-12);
  EXPECT_NEAR(tickReward(3, 6, 0, 0, 0.005).action, 0.0, 1e-12);
  // Desired speed: free road 6; a vehicle 7 m ahead (stop point 4.5 m, window 5): 6 * 0.5 = 3;
  // one 12 m ahead is out of range; a red light's line 3.5 m ahead: 6 * 0.5 = 3; a walker at 4 m:
  // 0.
  EXPECT_NEAR(desiredSpeed({}), 6.0, 1e-12);
  EXPECT_NEAR(desiredSpeed({7.0, std::nullopt, std::nullopt}), 3.0, 1e-12);
  EXPECT_NEAR(desiredSpeed({12.0, std::nullopt, std::nullopt}), 6.0, 1e-12);
  EXPECT_NEAR(desiredSpeed({std::nullopt, std::nullopt, 3.5}), 3.0, 1e-12);
  EXPECT_NEAR(desiredSpeed({std::nullopt, 4.0, std::nullopt}), 0.0, 1e-12);
}

TEST(Reward, CarefulDrivingEarnsMoreThanStandingStillOrCrashing) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(250, 450, 11);
  const RouteStep& s0 = route.steps.front();
  auto run = [&](Agent& agent, std::vector<Driver> others, World& w, int car) {
    RouteMonitor mon(*town, route);
    RewardMonitor rew(*town, route, mon);
    runEpisode(w, {car, &agent}, others, {&mon, &rew}, 600);
    return std::make_pair(rew.normalized(), rew.total());
  };
  World w1(town, {}, 11);
  const int c1 = w1.spawnVehicle("sedan", route.start(*town));
  RouteFollower careful(*town, route);
  const auto good = run(careful, {}, w1, c1);
  World w2(town, {}, 11);
  const int c2 = w2.spawnVehicle("sedan", route.start(*town));
  Constant still({0, 1, 0});
  const auto idle = run(still, {}, w2, c2);
  EXPECT_GT(good.first, 0.3);
  EXPECT_LT(idle.first, 0.05);  // v = 0 against v_des = 6 earns nothing
  EXPECT_GT(good.first, idle.first + 0.25);
  // A blind driver into a parked van pays the collision's terminal penalty.
  World w3(town, {}, 11);
  const Lane& L = town->lane(s0.lane);
  const int parked =
      w3.spawnVehicle("van", L.centre.poseAt(std::min(s0.s_begin + 35.0, L.length() - 4.0)));
  const int c3 = w3.spawnVehicle("sedan", L.centre.poseAt(s0.s_begin));
  FollowerOptions blind;
  blind.perception = 0.0;
  RouteFollower reckless(*town, route, blind);
  Constant hold({0, 1, 0});
  RouteMonitor mon(*town, route);
  RewardMonitor rew(*town, route, mon);
  runEpisode(w3, {c3, &reckless}, {{parked, &hold}}, {&mon, &rew}, 150);
  ASSERT_GE(count(mon.log(), "collision_vehicle"), 1);
  // -1 - speed at the impact, and -1 more for the unfinished route.
  // (Its normalised reward is not compared with the careful run's: episodes of
  // different lengths, and the careful one includes waiting at red lights.)
  EXPECT_LT(rew.terminalTotal(), -2.0);
}
