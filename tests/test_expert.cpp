#include <gtest/gtest.h>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "tests/support.h"
#include "world/util/input_error.h"

using namespace dt;
using dt::test::harbor;
using dt::test::longLane;

namespace {
// Watches the ego against a lane: its largest offset from the centreline, and
// its slowest speed while between s_lo and s_hi along the lane.
struct LaneProbe : EpisodeSink {
  const Lane& lane;
  double s_lo, s_hi;
  double max_offset = 0, slowest = 1e9;
  LaneProbe(const Lane& l, double lo = 0, double hi = 0) : lane(l), s_lo(lo), s_hi(hi) {}
  void tick(const World& w, int ego, const VehicleControl&) override {
    const ActorState a = w.actor(ego);
    const auto pr = lane.centre.project(Vec2(a.position[0], a.position[1]));
    max_offset = std::max(max_offset, std::abs(pr.d));
    if (pr.s > s_lo && pr.s < s_hi) slowest = std::min(slowest, std::abs(a.speed));
  }
};

// Harbor's long lane (room for a car behind standing vans) and a route along
// nearly all of it, from s = 3: where the tests below stand their vans.
struct ExpertOnLongLane : ::testing::Test {
  TownPtr town = harbor();
  LaneId lane = longLane(*town);
  RoutePlanner rp{*town};
  Route route;
  const Lane& L() const { return town->lane(lane); }
  void SetUp() override {
    ASSERT_NE(lane, kNone);
    route = rp.plan(lane, 3.0, lane, L().length() - 6.0);
  }
};
}  // namespace

TEST_F(ExpertOnLongLane, PlansARoundAParkedVanWithEveryPlanner) {
  const Lane& L = this->L();
  for (const std::string& planner : motionPlanners()) {
    World w(town);
    const int van = w.spawnVehicle("van", L.centre.poseAt(35.0));
    const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
    ExpertOptions opt;
    opt.planner = planner;
    Expert expert(*town, route, opt);
    dt::test::Constant hold({0, 1, 0});
    RouteMonitor mon(*town, route);
    LaneProbe probe(L);
    runEpisode(w, {car, &expert}, {{van, &hold}}, {&mon, &probe}, 400);
    EXPECT_EQ(mon.endReason(), "completed") << planner << " progress " << mon.progress();
    for (const auto& i : mon.log().infractions)
      ADD_FAILURE() << planner << ": " << i.type << " at " << i.t;
    EXPECT_FALSE(expert.planTimes().empty()) << planner << " never planned";
    EXPECT_GT(probe.max_offset, 2.0) << planner << " did not pull out round the van";
    // Wall clock: only a planner that ignores its budget (3,000 checks, about
    // 0.05 s idle, capped at 0.5 s) should fail this on a loaded machine.
    for (double t : expert.planTimes()) EXPECT_LT(t, 1.0) << planner;
  }
}

// Where the planner finds no detour (here: a budget of one state check), the
// expert changes lanes round a van standing ahead without stopping behind it;
// without the lane change it stops and waits behind the van for good.
TEST_F(ExpertOnLongLane, ChangesLanesRoundAStandingVanWithoutStopping) {
  const Lane& L = this->L();
  for (bool lane_change : {true, false}) {
    World w(town);
    const int van = w.spawnVehicle("van", L.centre.poseAt(70.0));
    const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
    ExpertOptions opt;
    opt.max_checks = 1;
    if (!lane_change) opt.lane_change_radii.clear();
    Expert expert(*town, route, opt);
    dt::test::Constant hold({0, 1, 0});
    RouteMonitor mon(*town, route);
    LaneProbe probe(L, 20.0, 90.0);  // slowest once under way (past 20 m)
    runEpisode(w, {car, &expert}, {{van, &hold}}, {&mon, &probe}, 300);
    if (lane_change) {
      EXPECT_EQ(mon.endReason(), "completed") << "progress " << mon.progress();
      for (const auto& i : mon.log().infractions) ADD_FAILURE() << i.type << " at " << i.t;
      EXPECT_GT(probe.max_offset, 2.0) << "did not change lanes";
      EXPECT_GT(probe.slowest, 2.0) << "stopped behind the van";
    } else {
      // Route progress counts from s = 3: it waits more than 10 m short of the van.
      EXPECT_LT(mon.progress(), 70.0 - 3.0 - 10.0) << "without a plan or a lane change it waits";
      EXPECT_LT(probe.slowest, 0.3);
    }
  }
}

// Two vans standing 22 m apart in the lane (as `collect --parked-every 25`
// places them): the end of a detour round the first lies at the second, so
// the expert goes round both at once instead of waiting behind the first.
TEST_F(ExpertOnLongLane, GoesRoundTwoVansStandingInARow) {
  const Lane& L = this->L();
  World w(town);
  const int van1 = w.spawnVehicle("van", L.centre.poseAt(35.0));
  const int van2 = w.spawnVehicle("van", L.centre.poseAt(57.0));
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  Expert expert(*town, route);
  dt::test::Constant hold({0, 1, 0});
  RouteMonitor mon(*town, route);
  LaneProbe probe(L, 15.0, 70.0);
  runEpisode(w, {car, &expert}, {{van1, &hold}, {van2, &hold}}, {&mon, &probe}, 400);
  EXPECT_EQ(mon.endReason(), "completed") << "progress " << mon.progress();
  for (const auto& i : mon.log().infractions) ADD_FAILURE() << i.type << " at " << i.t;
  EXPECT_GT(probe.max_offset, 2.0) << "did not go round";
  EXPECT_GT(probe.slowest, 1.0) << "stopped behind the vans";
}

TEST(Expert, OnAClearRouteItDrivesCleanly) {
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(250, 450, 11);
  World w(town, {}, 11);
  const int car = w.spawnVehicle("sedan", route.start(*town));
  Expert expert(*town, route);
  RouteMonitor mon(*town, route);
  runEpisode(w, {car, &expert}, {}, {&mon}, 3000);
  EXPECT_EQ(mon.endReason(), "completed");
  EXPECT_TRUE(mon.log().infractions.empty());
  EXPECT_TRUE(expert.planTimes().empty());  // nothing to go round
}

TEST(Expert, UnknownPlannerIsAnInputError) {
  auto town = harbor();
  RoutePlanner rp(*town);
  ExpertOptions opt;
  opt.planner = "dijkstra";
  EXPECT_THROW(Expert(*town, rp.random(200, 400, 1), opt), InputError);
}

// Stopped close behind a standing van (as a learner that crept up to it
// leaves the car in DAgger), every forward curve at the comfortable lock runs
// into it; the expert pulls out at nearly full lock instead of waiting for
// good. From 8.5 m centre to centre (3.3 m bumper to bumper) it gets round;
// without reversing no forward curve does from 7.5 m.
TEST_F(ExpertOnLongLane, PullsOutFromCloseBehindAStandingVan) {
  const Lane& L = this->L();
  for (double gap : {8.5, 7.5}) {
    const double van_s = 40.0, start = van_s - gap;
    const Route from_close = rp.plan(lane, start, lane, L.length() - 6.0);
    World w(town);
    const int van = w.spawnVehicle("van", L.centre.poseAt(van_s));
    const int car = w.spawnVehicle("sedan", L.centre.poseAt(start));
    Expert expert(*town, from_close);
    dt::test::Constant hold({0, 1, 0});
    RouteMonitor mon(*town, from_close);
    runEpisode(w, {car, &expert}, {{van, &hold}}, {&mon}, gap > 8 ? 400 : 150);
    if (gap > 8) {
      EXPECT_EQ(mon.endReason(), "completed") << "gap " << gap;
      for (const auto& i : mon.log().infractions) ADD_FAILURE() << i.type << " at " << i.t;
    } else {
      EXPECT_LT(mon.progress(), 1.0) << "a forward pull-out from " << gap << " m should not exist";
      for (const auto& i : mon.log().infractions)
        EXPECT_EQ(i.type, "timeout") << "it waits, and hits nothing";
    }
  }
}
