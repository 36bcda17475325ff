#include <gtest/gtest.h>

#include "agents/driven_scenario.h"
#include "tests/support.h"
#include "world/util/input_error.h"
#include "world/world.h"

using namespace dt;
using dt::test::harbor;

namespace {

// Open ground south of the town: nothing to hit.
Vec2 openGround(const Town& t, double x = 0) {
  return {t.minCorner().x() + 60 + x, t.minCorner().y() - 80};
}

// An episode's scene with 20 vehicles and 20 walkers driven `ticks` ticks.
uint64_t runHash(uint64_t seed, int ticks) {
  ScenarioSpec spec;
  spec.route_seed = seed;
  spec.vehicles = 20;
  spec.walkers = 20;
  DrivenScenario scene(harbor(), spec);
  for (int i = 0; i < ticks; ++i) scene.step();
  return scene.world().stateHash();
}

}  // namespace

TEST(World, SameSeedGivesIdenticalStateAfter1000Ticks) {
  const uint64_t a = runHash(3, 1000), b = runHash(3, 1000);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, runHash(4, 1000));
}

TEST(World, VehicleSettlesOnItsWheelsAndDrivesStraight) {
  for (const auto& bp : vehicleBlueprints()) {
    World w(harbor());
    const Vec2 start = openGround(w.town());
    const int id = w.spawnVehicle(bp.name, {start, 0.3});
    for (int i = 0; i < 30; ++i) w.tick();
    ActorState a = w.actor(id);
    // Box centre at half the vehicle height above the road, level.
    EXPECT_NEAR(a.position[2], bp.height / 2, 0.15) << bp.name;
    EXPECT_NEAR(a.pitch, 0, 1e-3);
    EXPECT_NEAR(a.roll, 0, 1e-3);
    const double z = a.position[2];
    for (int i = 0; i < 10; ++i) w.tick();
    EXPECT_NEAR(w.actor(id).position[2], z, 1e-3) << bp.name << " still bouncing";
    w.applyControl(id, VehicleControl::fromAction(0.6, 0.0));
    for (int i = 0; i < 80; ++i) w.tick();
    a = w.actor(id);
    const Vec2 moved = Vec2(a.position[0], a.position[1]) - start;
    EXPECT_GT(moved.norm(), 30) << bp.name;
    EXPECT_GT(a.speed, 8) << bp.name;
    EXPECT_NEAR(wrapAngle(a.yaw - 0.3), 0, 2e-3) << bp.name;
    EXPECT_NEAR(cross2(unitFromHeading(0.3), moved), 0, 0.05) << bp.name << " drifted sideways";
  }
}

TEST(World, SteeringSignsFollowCarla) {
  World w(harbor());
  const int id = w.spawnVehicle("sedan", {openGround(w.town()), 0});
  w.applyControl(id, {0.4, 0, 0});
  for (int i = 0; i < 30; ++i) w.tick();
  w.applyControl(id, {0.3, 0, 0.5});  // positive steer = right
  for (int i = 0; i < 20; ++i) w.tick();
  EXPECT_LT(w.actor(id).yaw, -0.2);
  w.applyControl(id, {0.3, 0, -0.5});
  for (int i = 0; i < 40; ++i) w.tick();
  EXPECT_GT(w.actor(id).yaw, 0.0);
  // Braking stops it; non-finite controls are made safe.
  w.applyControl(id, {std::nan(""), 1.0, std::nan("")});
  for (int i = 0; i < 60; ++i) w.tick();
  EXPECT_LT(std::abs(w.actor(id).speed), 0.2);
  EXPECT_EQ(w.actor(id).control.throttle, 0.0);
}

TEST(World, ActionSpaceMapsToThrottleAndBrake) {
  auto c = VehicleControl::fromAction(0.5, -0.2);
  EXPECT_DOUBLE_EQ(c.throttle, 0.5);
  EXPECT_DOUBLE_EQ(c.brake, 0.0);
  EXPECT_DOUBLE_EQ(c.steer, -0.2);
  c = VehicleControl::fromAction(-0.7, 3.0);
  EXPECT_DOUBLE_EQ(c.throttle, 0.0);
  EXPECT_DOUBLE_EQ(c.brake, 0.7);
  EXPECT_DOUBLE_EQ(c.steer, 1.0);
  EXPECT_DOUBLE_EQ(c.acceleration(), -0.7);
}

TEST(World, HeadOnCollisionReportsBothVehicles) {
  World w(harbor());
  const Vec2 p = openGround(w.town());
  const int a = w.spawnVehicle("sedan", {p, 0});
  const int b = w.spawnVehicle("suv", {p + Vec2(30, 0), kPi});
  w.applyControl(a, {0.8, 0, 0});
  w.applyControl(b, {0.8, 0, 0});
  std::vector<ContactEvent> hits;
  for (int i = 0; i < 100 && hits.empty(); ++i) {
    w.tick();
    for (const auto& e : w.contacts()) hits.push_back(e);
  }
  ASSERT_FALSE(hits.empty());
  const auto& e = hits.front();
  EXPECT_EQ(e.a.kind, ActorKind::Vehicle);
  EXPECT_EQ(e.b.kind, ActorKind::Vehicle);
  EXPECT_EQ(e.a.id, a);
  EXPECT_EQ(e.b.id, b);
  EXPECT_GT(e.impulse, 100.0);
  EXPECT_GT(e.time, 1.0);
  EXPECT_LE(e.time, w.time());
  EXPECT_NEAR(e.point[0], p.x() + 15, 3.0);
}

TEST(World, DrivingIntoABuildingReportsThatBuilding) {
  auto town = harbor();
  // Find a building with a clear 12 m run-up along one of its axes.
  for (size_t bi = 0; bi < town->buildings().size(); ++bi) {
    const Building& bd = town->buildings()[bi];
    for (int k = 0; k < 4; ++k) {
      const double dir = bd.yaw + k * kPi / 2;
      const double half = (k % 2 == 0 ? bd.length : bd.width) / 2;
      const Vec2 start = bd.centre + unitFromHeading(dir) * (half + 12);
      bool clear = true;
      for (double s = 0; s <= 12 && clear; s += 0.5) {
        const Vec2 q = start - unitFromHeading(dir) * s;
        for (double lat : {-1.5, 0.0, 1.5})
          clear = clear && !town->insideBuilding(q + leftNormal(dir) * lat);
        for (const auto& pr : town->props()) clear = clear && (pr.p - q).norm() > 3.0;
      }
      if (!clear) continue;
      World w(town);
      const int id = w.spawnVehicle("compact", {start, wrapAngle(dir + kPi)});
      w.applyControl(id, {0.5, 0, 0});
      for (int i = 0; i < 80; ++i) {
        w.tick();
        for (const auto& e : w.contacts()) {
          if (e.b.kind == ActorKind::Kerb) continue;  // wheels stepping over a kerb edge
          EXPECT_EQ(e.a.id, id);
          EXPECT_EQ(e.b.kind, ActorKind::Building);
          EXPECT_EQ(e.b.id, static_cast<int>(bi));
          EXPECT_GT(e.impulse, 10.0);
          return;
        }
      }
      FAIL() << "no contact with building " << bi;
    }
  }
  FAIL() << "no building with a clear run-up";
}

TEST(World, VehicleHitsAWalker) {
  World w(harbor());
  const Vec2 p = openGround(w.town());
  const int car = w.spawnVehicle("sedan", {p, 0});
  const int walker = w.spawnWalker({p + Vec2(20, 0), kPi / 2});
  w.applyControl(car, {0.6, 0, 0});
  bool hit = false;
  for (int i = 0; i < 80 && !hit; ++i) {
    w.tick();
    for (const auto& e : w.contacts())
      hit = hit || (e.a.id == car && e.b.kind == ActorKind::Walker && e.b.id == walker);
  }
  EXPECT_TRUE(hit);
}

TEST(World, WalkersMoveAtTheirVelocityOnTheSidewalk) {
  auto town = harbor();
  World w(town);
  const auto& sp = town->walkerSpawns()[10];
  const int id = w.spawnWalker(sp.pose);
  const Vec2 v = unitFromHeading(sp.pose.yaw) * 1.4;
  w.setWalkerVelocity(id, v);
  for (int i = 0; i < 10; ++i) w.tick();
  const ActorState a = w.actor(id);
  EXPECT_NEAR((Vec2(a.position[0], a.position[1]) - sp.pose.p).norm(), 1.4, 0.05);
  EXPECT_NEAR(a.position[2], kKerbHeight + 1.75 / 2, 1e-3);
  EXPECT_NEAR(a.yaw, sp.pose.yaw, 1e-3);
}

TEST(World, LightPhasesCycleWithTheConfiguredTimings) {
  auto town = harbor();
  JunctionId jid = kNone;
  for (const auto& j : town->junctions())
    if (j.signal_groups.size() == 2) jid = j.id;
  ASSERT_NE(jid, kNone);
  World w(town, {}, 7);
  w.setLightTiming(jid, {5.0, 2.0, 1.0});
  const double cycle = 2 * (5.0 + 2.0 + 1.0);
  // Run lengths of each state, per group, over three cycles (ticks of 0.1 s).
  std::vector<std::vector<std::pair<LightState, int>>> runs(2);
  int all_red_ticks = 0;
  for (int i = 0; i < static_cast<int>(3 * cycle / 0.1); ++i) {
    const LightState s0 = w.lightState(jid, 0), s1 = w.lightState(jid, 1);
    EXPECT_TRUE(s0 == LightState::Red || s1 == LightState::Red)
        << "conflicting greens at t=" << w.time();
    all_red_ticks += (s0 == LightState::Red && s1 == LightState::Red);
    for (int g = 0; g < 2; ++g) {
      const LightState s = g == 0 ? s0 : s1;
      if (runs[g].empty() || runs[g].back().first != s) runs[g].push_back({s, 0});
      runs[g].back().second++;
    }
    w.tick();
  }
  for (int g = 0; g < 2; ++g) {
    // Skip the first and last (partial) runs.
    for (size_t r = 1; r + 1 < runs[g].size(); ++r) {
      const auto [s, n] = runs[g][r];
      if (s == LightState::Green) {
        EXPECT_NEAR(n, 50, 1);
      }
      if (s == LightState::Yellow) {
        EXPECT_NEAR(n, 20, 1);
        EXPECT_EQ(runs[g][r - 1].first, LightState::Green);
        EXPECT_EQ(runs[g][r + 1].first, LightState::Red);
      }
      if (s == LightState::Red) {
        EXPECT_NEAR(n, 90, 1);  // other group's 8 s + own all-red 1 s
      }
    }
  }
  EXPECT_NEAR(all_red_ticks, 3 * 2 * 10, 4);
  // Lanes report their group's light.
  for (const auto& l : town->lanes())
    if (l.ends_at == jid && l.signal_group != kNone) {
      ASSERT_TRUE(w.laneLight(l.id).has_value());
      EXPECT_EQ(*w.laneLight(l.id), w.lightState(jid, l.signal_group));
    }
  EXPECT_FALSE(w.laneLight(town->junction(jid).connectors.front()).has_value());
}

TEST(World, SnapshotHasEveryActorAndLight) {
  ScenarioSpec spec;
  spec.route_seed = 2;
  spec.vehicles = 4;  // and the ego
  spec.walkers = 7;
  DrivenScenario scene(harbor(), spec);
  for (int i = 0; i < 5; ++i) scene.step();
  World& w = scene.world();
  const Snapshot s = w.snapshot();
  EXPECT_EQ(s.tick, 5u);
  EXPECT_NEAR(s.time, 0.5, 1e-12);
  ASSERT_EQ(s.actors.size(), 12u);
  int vehicles = 0;
  for (const auto& a : s.actors) {
    if (a.kind == ActorKind::Vehicle) {
      ++vehicles;
      EXPECT_GE(a.blueprint, 0);
      EXPECT_GT(a.extent[0], 1.5);
    } else {
      EXPECT_EQ(a.kind, ActorKind::Walker);
      EXPECT_NEAR(a.extent[0], 0.3, 1e-9);
    }
  }
  EXPECT_EQ(vehicles, 5);
  EXPECT_EQ(s.lights.size(), w.town().lights().size());
  w.removeActor(scene.ego());
  EXPECT_EQ(w.snapshot().actors.size(), 11u);
}

TEST(World, WetRoadsGripLess) {
  auto brakeDistance = [](const char* weather) {
    WorldConfig cfg;
    cfg.weather = weatherByName(weather);
    World w(harbor(), cfg);
    const int id = w.spawnVehicle("sedan", {openGround(w.town()), 0});
    w.applyControl(id, {1, 0, 0});
    for (int i = 0; i < 300 && w.actor(id).speed < 20; ++i) w.tick();
    EXPECT_GE(w.actor(id).speed, 20) << weather;
    const double x0 = w.actor(id).position[0];
    w.applyControl(id, {0, 1, 0});
    for (int i = 0; i < 100 && w.actor(id).speed > 0.1; ++i) w.tick();
    return w.actor(id).position[0] - x0;
  };
  EXPECT_GT(brakeDistance("HardRainNoon"), 1.1 * brakeDistance("ClearNoon"));
}

TEST(Weather, RegistryHasTheEightPresetsAndTheirSplit) {
  const auto& p = weatherPresets();
  ASSERT_EQ(p.size(), 8u);
  int train = 0;
  for (const auto& w : p) train += w.split == "train";
  EXPECT_EQ(train, 4);
  EXPECT_EQ(weatherByName("ClearSunset").split, "train");
  EXPECT_EQ(weatherByName("MidRainSunset").split, "test");
  EXPECT_LT(weatherByName("ClearSunset").sun_altitude_deg,
            weatherByName("ClearNoon").sun_altitude_deg);
  EXPECT_THROW(weatherByName("Foggy"), InputError);
  const Weather j = jitterWeather(weatherByName("WetNoon"), 3);
  EXPECT_NEAR(j.sun_altitude_deg, 45, 5.0);
  EXPECT_EQ(j.name, "WetNoon");
  EXPECT_EQ(jitterWeather(weatherByName("WetNoon"), 3).sun_azimuth_deg, j.sun_azimuth_deg);
}
