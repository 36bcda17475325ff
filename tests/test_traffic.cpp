// Traffic: junction right of way, roaming traffic vehicles, walkers and the
// episode set-up they share.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "agents/episode.h"
#include "agents/scenario.h"
#include "agents/traffic.h"
#include "agents/walkers.h"
#include "support.h"

namespace dt {
namespace {

using test::harbor;

bool vehiclesTouched(const World& w) {
  for (const ContactEvent& c : w.contacts())
    if (c.a.kind == ActorKind::Vehicle && c.b.kind == ActorKind::Vehicle) return true;
  return false;
}

// Two connectors of one unsignalised junction that cross, from different lanes.
struct Crossing {
  LaneId a = kNone, b = kNone;
};
Crossing findCrossing(const Town& town, const JunctionArbiter& arb) {
  for (const Junction& j : town.junctions()) {
    if (j.signalized() || j.roundabout || j.bend) continue;
    for (LaneId a : j.connectors)
      for (LaneId b : j.connectors) {
        const Lane &la = town.lane(a), &lb = town.lane(b);
        if (a < b && la.turn == Turn::Straight && lb.turn == Turn::Straight &&
            arb.conflicts(a, b) && town.lane(la.predecessors[0]).length() > 40 &&
            town.lane(lb.predecessors[0]).length() > 40 && !la.successors.empty() &&
            !lb.successors.empty())
          return {a, b};
      }
  }
  return {};
}

TEST(JunctionArbiter, ConflictsAreSymmetricAndSameLaneTurnsDoNotConflict) {
  auto town = makeTown("Maple");
  JunctionArbiter arb(*town);
  int conflicts = 0;
  for (const Junction& j : town->junctions())
    for (LaneId a : j.connectors)
      for (LaneId b : j.connectors) {
        if (a == b) continue;
        EXPECT_EQ(arb.conflicts(a, b), arb.conflicts(b, a));
        const Lane &la = town->lane(a), &lb = town->lane(b);
        if (la.predecessors == lb.predecessors) {
          EXPECT_FALSE(arb.conflicts(a, b));
        }
        conflicts += arb.conflicts(a, b);
      }
  EXPECT_GT(conflicts, 0);
}

TEST(JunctionArbiter, FirstComeFirstServedUntilReleased) {
  auto town = makeTown("Maple");
  JunctionArbiter arb(*town);
  const Crossing c = findCrossing(*town, arb);
  ASSERT_NE(c.a, kNone) << "no unsignalised crossing in Maple";
  World w(town);
  const Lane &pa = town->lane(town->lane(c.a).predecessors[0]),
             &pb = town->lane(town->lane(c.b).predecessors[0]);
  const int v1 = w.spawnVehicle("sedan", pa.centre.poseAt(pa.length() - 20));
  const int v2 = w.spawnVehicle("sedan", pb.centre.poseAt(pb.length() - 20));
  EXPECT_TRUE(arb.request(w, v1, c.a));
  EXPECT_TRUE(arb.request(w, v1, c.a));  // asking again keeps the grant
  EXPECT_FALSE(arb.request(w, v2, c.b));
  arb.release(v1);
  EXPECT_TRUE(arb.request(w, v2, c.b));
  EXPECT_FALSE(arb.request(w, v1, c.a));
  // A vehicle that never asks blocks by where it stands: on the connector.
  arb.release(v2);
  w.teleportVehicle(v2, town->lane(c.b).centre.poseAt(town->lane(c.b).length() / 2));
  EXPECT_FALSE(arb.request(w, v1, c.a));
}

TEST(JunctionArbiter, TwoCarsMeetingAtAnUnsignalisedCrossingTakeTurns) {
  auto town = makeTown("Maple");
  JunctionArbiter arb(*town);
  const Crossing c = findCrossing(*town, arb);
  ASSERT_NE(c.a, kNone);
  World w(town);
  RoutePlanner rp(*town);
  std::vector<int> cars;
  std::vector<std::unique_ptr<RouteFollower>> drivers;
  for (LaneId conn : {c.a, c.b}) {
    const Lane& in = town->lane(town->lane(conn).predecessors[0]);
    const Lane& out = town->lane(town->lane(conn).successors[0]);
    cars.push_back(w.spawnVehicle("sedan", in.centre.poseAt(in.length() - 30)));
    FollowerOptions fo;
    fo.arbiter = &arb;
    drivers.push_back(std::make_unique<RouteFollower>(
        *town, rp.plan(in.id, in.length() - 30, out.id, std::min(20.0, out.length() - 1)), fo));
  }
  bool touched = false;
  double both_inside = 0;
  for (int t = 0; t < 400; ++t) {
    for (size_t i = 0; i < cars.size(); ++i) w.applyControl(cars[i], drivers[i]->act(w, cars[i]));
    w.tick();
    touched = touched || vehiclesTouched(w);
    int inside = 0;
    for (size_t i = 0; i < cars.size(); ++i) {
      const ActorState a = w.actor(cars[i]);
      const LaneId conn = i == 0 ? c.a : c.b;
      inside +=
          town->lane(conn).centre.project(Vec2(a.position[0], a.position[1])).distance < 1.5 &&
          town->lane(conn).centre.project(Vec2(a.position[0], a.position[1])).s > 0.5;
    }
    both_inside += inside == 2;
  }
  EXPECT_FALSE(touched);
  EXPECT_EQ(both_inside, 0) << "both cars on crossing connectors at once";
  for (const auto& d : drivers) EXPECT_TRUE(d->finished()) << "a car did not get through";
  EXPECT_EQ(arb.claims(), 0u) << "grants are released once through";
}

TEST(Walkers, WalkSidewalksCrossAtCrosswalksOnRedAndJaywalkersCrossElsewhere) {
  auto town = harbor();
  for (const double jay : {0.0, 1.0}) {
    World w(town);
    std::vector<int> ids;
    for (size_t i = 0; i < town->walkerSpawns().size() && ids.size() < 40; i += 7)
      ids.push_back(w.spawnWalker(town->walkerSpawns()[i].pose));
    WalkerCrowd crowd(*town, ids, jay, 3);
    std::vector<WalkerCrowd::Mode> before(ids.size(), WalkerCrowd::Mode::Along);
    int off_path_ticks = 0, total = 0, starts_on_red = 0, starts = 0;
    for (int t = 0; t < 1500; ++t) {
      crowd.control(w);
      w.tick();
      for (size_t i = 0; i < ids.size(); ++i) {
        const WalkerCrowd::State& s = crowd.states()[i];
        const ActorState a = w.actor(ids[i]);
        const Vec2 p(a.position[0], a.position[1]);
        ++total;
        // Outside crossings, walkers keep off the lanes.
        if (s.mode != WalkerCrowd::Mode::Cross && town->isDrivable(p) && !town->isOnSidewalk(p))
          ++off_path_ticks;
        EXPECT_FALSE(town->insideBuilding(p)) << "walker " << ids[i] << " in a building";
        if (before[i] == WalkerCrowd::Mode::Wait && s.mode == WalkerCrowd::Mode::Cross) {
          const Crosswalk& c = town->crosswalks()[static_cast<size_t>(s.crosswalk)];
          const Junction& j = town->junction(c.junction);
          for (size_t g = 0; g < j.signal_groups.size(); ++g) {
            const auto& roads = j.signal_groups[g].roads;
            if (std::find(roads.begin(), roads.end(), c.road) == roads.end()) continue;
            ++starts;
            starts_on_red += w.lightState(c.junction, static_cast<int>(g)) == LightState::Red;
          }
        }
        before[i] = s.mode;
      }
    }
    EXPECT_LT(off_path_ticks, total / 50) << "jaywalkers " << jay;
    EXPECT_GT(crowd.crossings(), 5) << "jaywalkers " << jay;
    EXPECT_EQ(starts_on_red, starts) << "walkers started over a signalised crosswalk off red";
    if (jay == 0.0) {
      EXPECT_EQ(crowd.jaywalks(), 0);
    } else {
      EXPECT_GT(crowd.jaywalks(), 3);
    }
  }
}

TEST(Traffic, RoamsTheTownAndYieldsAtJunctionsWithoutPileUps) {
  ScenarioSpec spec;
  spec.route_seed = 5;
  spec.vehicles = 30;
  spec.walkers = 30;
  Scenario sc(harbor(), spec);
  World& w = sc.world();
  EXPECT_EQ(sc.trafficVehicles(), 30);
  std::set<std::pair<int, int>> crashes;
  double speed_sum = 0;
  int samples = 0;
  struct Hold : Agent {
    std::string name() const override { return "hold"; }
    VehicleControl act(const World&, int) override { return {0, 1, 0}; }
  } hold;
  for (int t = 0; t < 1200; ++t) {
    for (WorldController* c : sc.controllers()) c->control(w);
    for (const Driver& d : sc.others()) w.applyControl(d.vehicle, d.agent->act(w, d.vehicle));
    w.applyControl(sc.ego(), hold.act(w, sc.ego()));
    w.tick();
    for (const ContactEvent& c : w.contacts())
      if (c.a.kind == ActorKind::Vehicle && c.b.kind == ActorKind::Vehicle)
        crashes.insert({std::min(c.a.id, c.b.id), std::max(c.a.id, c.b.id)});
    if (t > 200)
      for (const Driver& d : sc.others()) {
        speed_sum += std::abs(w.actor(d.vehicle).speed);
        ++samples;
      }
  }
  EXPECT_GT(speed_sum / samples, 2.5) << "traffic hardly moves";
  EXPECT_LE(crashes.size(), 2u) << "vehicle pairs that collided in 2 minutes of traffic";
}

// The scene's traffic and walkers for `ticks` ticks (the ego stands).
void driveScene(Scenario& sc, int ticks) {
  World& w = sc.world();
  for (int t = 0; t < ticks; ++t) {
    for (WorldController* c : sc.controllers()) c->control(w);
    for (const Driver& d : sc.others()) w.applyControl(d.vehicle, d.agent->act(w, d.vehicle));
    w.tick();
  }
}

TEST(Scenario, TheSameSpecIsTheSameEpisode) {
  ScenarioSpec spec;
  spec.route_seed = 9;
  spec.vehicles = 10;
  spec.walkers = 10;
  spec.parked_per_km = 2;
  uint64_t hash[2];
  for (int k = 0; k < 2; ++k) {
    Scenario sc(harbor(), spec);
    World& w = sc.world();
    driveScene(sc, 150);
    hash[k] = w.stateHash();
  }
  EXPECT_EQ(hash[0], hash[1]);
}

// An entry's repetitions keep the route but meet other traffic and weather
// jitter (docs/evaluation.md: what the std over repetitions measures).
TEST(Scenario, RepetitionsKeepTheRouteAndVaryTheWorld) {
  ScenarioSpec spec;
  spec.route_seed = 9;
  spec.vehicles = 10;
  spec.walkers = 10;
  uint64_t hash[2];
  double route_m[2], sun[2];
  for (int rep = 0; rep < 2; ++rep) {
    spec.repetition = rep;
    Scenario sc(harbor(), spec);
    World& w = sc.world();
    driveScene(sc, 100);
    hash[rep] = w.stateHash();
    route_m[rep] = sc.route().length;
    sun[rep] = w.config().weather.sun_azimuth_deg;
  }
  EXPECT_DOUBLE_EQ(route_m[0], route_m[1]);
  EXPECT_NE(hash[0], hash[1]);
  EXPECT_NE(sun[0], sun[1]);
}

TEST(Scenario, ParkedEveryPlacesCarsAlongTheWholeRoute) {
  ScenarioSpec spec;
  spec.route_seed = 9;
  spec.min_route_m = 600;
  spec.max_route_m = 900;
  spec.parked_every_m = 60;
  Scenario sc(harbor(), spec);
  const Route& r = sc.route();
  const Town& town = *harbor();
  // Route metres of each parked car: on a road lane of the route, 15 m or more
  // from the lane's ends that meet junctions, and 45 m (0.75 x 60) or more apart.
  std::vector<double> at;
  for (int id : sc.parkedIds()) {
    const ActorState a = sc.world().actor(id);
    const Vec2 p(a.position[0], a.position[1]);
    double route_s = 0, best = 1e9, best_s = -1, lane_s = -1, lane_len = 0;
    for (const RouteStep& st : r.steps) {
      const Lane& l = town.lane(st.lane);
      const double s = l.centre.project(p).s, d = (l.centre.pointAt(s) - p).norm();
      if (!l.isConnector() && d < best && s >= st.s_begin - 0.5 && s <= st.s_end + 0.5) {
        best = d;
        best_s = route_s + s - st.s_begin;
        lane_s = s;
        lane_len = l.length();
      }
      route_s += st.s_end - st.s_begin;
    }
    EXPECT_LT(best, 0.5) << "parked car " << id << " is not in a road lane of the route";
    EXPECT_GE(lane_s, 15.0 - 0.5);
    EXPECT_LE(lane_s, lane_len - 25.0 + 0.5);
    at.push_back(best_s);
  }
  std::sort(at.begin(), at.end());
  ASSERT_FALSE(at.empty());
  EXPECT_GE(at.front(), 40.0);
  for (size_t k = 1; k < at.size(); ++k) EXPECT_GE(at[k] - at[k - 1], 45.0 - 1e-6);
  // About one a 60 m of the route: junctions and lane ends take some room.
  EXPECT_GE(static_cast<double>(at.size()), r.length / 60.0 * 0.5);
  EXPECT_LE(static_cast<double>(at.size()), r.length / 45.0 + 1);
  // The default placement is untouched: at most one car a lane.
  ScenarioSpec per_km = spec;
  per_km.parked_every_m = 0;
  per_km.parked_per_km = 10;
  Scenario few(harbor(), per_km);
  EXPECT_LT(few.parkedCars(), sc.parkedCars());
}

}  // namespace
}  // namespace dt
