#include <gtest/gtest.h>

#include "agents/collect/dagger.h"
#include "agents/collect/steer_noise.h"
#include "agents/route_follower.h"
#include "planners/speed.h"
#include "tests/support.h"

using namespace dt;
using dt::test::harbor;

namespace {

// Drives `agent` on `vehicle` for one tick.
void step(World& w, Agent& agent, int vehicle) { w.applyControl(vehicle, agent.act(w, vehicle)); }

SpeedInputs at(double speed, double limit) {
  SpeedInputs s;
  s.speed = speed;
  s.speed_limit = limit;
  return s;
}

bool touched(const World& w, int a, int b) {
  for (const auto& e : w.contacts())
    if ((e.a.id == a && e.b.id == b) || (e.a.id == b && e.b.id == a)) return true;
  return false;
}

}  // namespace

TEST(Speed, IdmStopsShortOfAStopPointAndFollowsALeader) {
  // Free road below the limit accelerates; at the limit it coasts.
  EXPECT_GT(plannedAcceleration(at(5.0, 13.9)), 1.5);
  EXPECT_NEAR(plannedAcceleration(at(13.9, 13.9)), 0.0, 1e-6);
  // A stop point 10 m ahead at 10 m/s brakes hard; 100 m ahead barely.
  SpeedInputs in = at(10.0, 13.9);
  in.stop_distance = 10.0;
  EXPECT_LT(plannedAcceleration(in), -3.0);
  in.stop_distance = 100.0;
  EXPECT_GT(plannedAcceleration(in), -0.5);
  // Integrating the IDM towards a stop point halts before it, not past it.
  double v = 12.0, x = 0.0;
  for (int i = 0; i < 400; ++i) {
    SpeedInputs s = at(v, 13.9);
    s.stop_distance = 60.0 - x;
    v = std::max(0.0, v + plannedAcceleration(s) * 0.1);
    x += v * 0.1;
  }
  EXPECT_LT(x, 60.0);
  EXPECT_GT(x, 56.0);
  EXPECT_LT(v, 0.1);
  // Curvature lowers the speed wanted: 2 m/s^2 on a 20 m radius is 6.3 m/s.
  SpeedInputs c = at(10.0, 13.9);
  c.curvature_ahead = 1.0 / 20;
  EXPECT_LT(plannedAcceleration(c), 0.0);
}

TEST(RouteFollower, StopsAtARedLightAndGoesOnGreen) {
  auto town = harbor();
  const uint64_t seed = 7;
  // A signalised lane whose light stays red for the first 12 s of this seed.
  LaneId lane = kNone;
  {
    World probe(town, {}, seed);
    std::vector<std::vector<LightState>> seen(town->lanes().size());
    for (int t = 0; t < 120; ++t, probe.tick())
      for (const auto& l : town->lanes())
        if (l.signal_group != kNone && l.length() > 50)
          seen[l.id].push_back(*probe.laneLight(l.id));
    for (const auto& l : town->lanes())
      if (!seen[l.id].empty() && std::all_of(seen[l.id].begin(), seen[l.id].end(),
                                             [](LightState s) { return s == LightState::Red; }))
        lane = l.id;
  }
  ASSERT_NE(lane, kNone);
  const Lane& L = town->lane(lane);
  const LaneId after = town->lane(L.successors.front()).successors.front();
  RoutePlanner rp(*town);
  const Route route = rp.plan(lane, 3.0, after, 20.0);
  World w(town, {}, seed);
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  RouteFollower f(*town, route);
  const double stop_line = L.length() - 5.0 - 3.0;  // along the follower's path
  bool stopped_at_red = false, crossed = false;
  LightState at_crossing = LightState::Red;
  for (int t = 0; t < 900 && f.progress() < stop_line + 15; ++t) {
    step(w, f, car);
    w.tick();
    const ActorState a = w.actor(car);
    const double front = f.progress() + a.extent[0];
    const LightState ls = *w.laneLight(lane);
    if (ls == LightState::Red && !crossed) {
      ASSERT_LT(front, stop_line + 0.5) << "ran the red light at t=" << w.time();
    }
    if (ls == LightState::Red && std::abs(a.speed) < 0.2 && front > stop_line - 4.0)
      stopped_at_red = true;
    if (!crossed && front > stop_line) {
      crossed = true;
      at_crossing = ls;
    }
    for (const auto& e : w.contacts()) ASSERT_EQ(e.b.kind, ActorKind::Kerb) << "hit something";
  }
  EXPECT_TRUE(stopped_at_red);
  ASSERT_TRUE(crossed) << "never went on after the red";
  EXPECT_NE(at_crossing, LightState::Red);
  EXPECT_GT(f.progress(), stop_line + 15);
}

TEST(RouteFollower, FollowsASlowerLeaderWithoutCollision) {
  auto town = harbor();
  RoutePlanner rp(*town);
  // From the start of a long lane to the farthest spawn point.
  LaneId start = kNone;
  for (const auto& l : town->lanes())
    if (!l.isConnector() && l.length() > 70) start = l.id;
  ASSERT_NE(start, kNone);
  const SpawnPoint* far = &town->vehicleSpawns().front();
  for (const auto& sp : town->vehicleSpawns())
    if ((sp.pose.p - town->lane(start).centre.pointAt(0)).norm() >
        (far->pose.p - town->lane(start).centre.pointAt(0)).norm())
      far = &sp;
  const Route route = rp.plan(start, 4.0, far->lane, far->s);
  const RouteStep& first = route.steps.front();
  const Lane& L = town->lane(first.lane);
  World w(town, {}, 3);
  const int lead = w.spawnVehicle("van", L.centre.poseAt(first.s_begin + 22.0));
  const int car = w.spawnVehicle("compact", L.centre.poseAt(first.s_begin));
  FollowerOptions slow;
  slow.max_speed = 4.0;
  RouteFollower leader(
      *town,
      rp.plan(first.lane, first.s_begin + 22.0, route.steps.back().lane, route.steps.back().s_end),
      slow);
  RouteFollower follower(*town, route);
  double min_gap = 1e9;
  for (int t = 0; t < 400; ++t) {
    step(w, leader, lead);
    step(w, follower, car);
    w.tick();
    ASSERT_FALSE(touched(w, lead, car)) << "collision at t=" << w.time();
    const ActorState a = w.actor(car), b = w.actor(lead);
    const double gap =
        (Vec2(a.position[0], a.position[1]) - Vec2(b.position[0], b.position[1])).norm() -
        a.extent[0] - b.extent[0];
    min_gap = std::min(min_gap, gap);
  }
  EXPECT_GT(min_gap, 1.5);
  // It caught up and now follows: close behind, not much faster than the leader.
  ASSERT_TRUE(follower.lastInputs().leader_gap.has_value());
  EXPECT_LT(*follower.lastInputs().leader_gap, 20.0);
  EXPECT_LT(w.actor(car).speed, w.actor(lead).speed + 1.0);
  EXPECT_GT(follower.progress(), 60.0);
}

TEST(RouteFollower, StopsForAWalkerInItsPathThenGoesOn) {
  auto town = harbor();
  // A long lane with no stop line in its first 45 m.
  LaneId lane = kNone;
  for (const auto& l : town->lanes())
    if (!l.isConnector() && l.length() > 70) {
      lane = l.id;
      break;
    }
  ASSERT_NE(lane, kNone);
  const Lane& L = town->lane(lane);
  RoutePlanner rp(*town);
  const Route route = rp.plan(lane, 3.0, lane, L.length() - 8.0);
  World w(town);
  const int car = w.spawnVehicle("sedan", L.centre.poseAt(3.0));
  const Pose2 spot = L.centre.poseAt(33.0);
  const int walker = w.spawnWalker(spot);
  RouteFollower f(*town, route);
  double min_front_gap = 1e9;
  int stopped_ticks = 0;
  for (int t = 0; t < 200; ++t) {
    step(w, f, car);
    w.tick();
    ASSERT_FALSE(touched(w, car, walker)) << "hit the walker at t=" << w.time();
    const ActorState a = w.actor(car);
    min_front_gap = std::min(min_front_gap, 30.0 - (f.progress() + a.extent[0]) - 0.3);
    stopped_ticks += std::abs(a.speed) < 0.1 && f.progress() > 10;
  }
  EXPECT_GT(stopped_ticks, 20) << "did not wait for the walker";
  EXPECT_GT(min_front_gap, 0.5);
  // The walker steps off the lane: the car goes on past where the walker stood.
  w.setWalkerVelocity(walker, leftNormal(spot.yaw) * 1.5);
  for (int t = 0; t < 40; ++t) {
    step(w, f, car);
    w.tick();
  }
  w.setWalkerVelocity(walker, Vec2(0, 0));
  for (int t = 0; t < 200 && f.progress() < 40; ++t) {
    step(w, f, car);
    w.tick();
    ASSERT_FALSE(touched(w, car, walker));
  }
  EXPECT_GT(f.progress(), 40.0);
}

TEST(SteerNoise, ImpulsesCoverTheAskedShareAndTheIntendedControlIsTheExperts) {
  auto town = harbor();
  World w(town, {}, 1);
  const int car = w.spawnVehicle("sedan", town->lanes().front().centre.poseAt(2.0));
  test::Constant inner({0.4, 0.0, 0.1});
  SteerNoiseOptions o;
  o.share = 0.3;
  o.min_speed = 0.0;  // the car stands: impulses may start at any speed here
  o.seed = 5;
  auto run = [&](const SteerNoiseOptions& opt) {
    SteerNoise n(inner, opt, 0.1);
    std::vector<double> offsets;
    for (int t = 0; t < 20000; ++t) {
      const VehicleControl c = n.act(w, car);
      EXPECT_DOUBLE_EQ(n.intended().steer, 0.1);
      EXPECT_DOUBLE_EQ(n.intended().throttle, 0.4);
      EXPECT_DOUBLE_EQ(c.throttle, 0.4);
      EXPECT_NEAR(c.steer - 0.1, n.steerOffset(), 1e-12);
      EXPECT_LE(std::abs(n.steerOffset()), opt.max_peak + 1e-12);
      offsets.push_back(n.steerOffset());
    }
    EXPECT_EQ(n.ticks(), 20000u);
    return std::make_pair(offsets, static_cast<double>(n.perturbedTicks()) / n.ticks());
  };
  const auto [a, share] = run(o);
  EXPECT_NEAR(share, 0.3, 0.03);
  // Each impulse rises from near 0 and comes back: no jump larger than the
  // steepest triangle's step (peak 0.5 over 2.5 ticks up and 2.5 down).
  for (size_t t = 1; t < a.size(); ++t) ASSERT_LE(std::abs(a[t] - a[t - 1]), 0.2 + 1e-9) << t;
  EXPECT_EQ(run(o).first, a);  // the same seed, the same impulses
  SteerNoiseOptions other = o;
  other.seed = 6;
  EXPECT_NE(run(other).first, a);
  SteerNoiseOptions off = o;
  off.share = 0.0;
  EXPECT_EQ(run(off).second, 0.0);
  SteerNoiseOptions bad = o;
  bad.share = 1.0;
  EXPECT_THROW(SteerNoise(inner, bad, 0.1), std::invalid_argument);
}

TEST(DaggerMix, TheLearnerDrivesItsShareInSegmentsAndTheExpertsControlIsRecorded) {
  auto town = harbor();
  World w(town, {}, 1);
  const int car = w.spawnVehicle("sedan", town->lanes().front().centre.poseAt(2.0));
  // The learner is told the control of every tick the expert drove.
  struct Told : test::Constant {
    using test::Constant::Constant;
    std::vector<VehicleControl> told;
    void drove(const VehicleControl& c) override { told.push_back(c); }
  };
  test::Constant expert({0.4, 0.0, 0.1});
  Told learner({0.0, 0.7, -0.3});
  DaggerOptions o;
  o.share = 0.4;
  o.seed = 3;
  auto run = [&](const DaggerOptions& opt) {
    DaggerMix m(expert, learner, opt, 0.1);
    learner.told.clear();
    std::vector<int> driver;
    for (int t = 0; t < 20000; ++t) {
      const VehicleControl c = m.act(w, car);
      EXPECT_DOUBLE_EQ(m.intended().throttle, 0.4);  // always the expert's
      EXPECT_DOUBLE_EQ(m.intended().steer, 0.1);
      const bool l = m.learnerDriving();
      EXPECT_DOUBLE_EQ(c.brake, l ? 0.7 : 0.0);
      EXPECT_NEAR(m.steerOffset(), l ? -0.4 : 0.0, 1e-12);
      driver.push_back(l);
    }
    EXPECT_EQ(m.ticks(), 20000u);
    EXPECT_EQ(learner.told.size(), m.ticks() - m.learnerTicks());
    for (const VehicleControl& c : learner.told) EXPECT_DOUBLE_EQ(c.throttle, 0.4);
    return std::make_pair(driver, static_cast<double>(m.learnerTicks()) / m.ticks());
  };
  const auto [d, share] = run(o);
  EXPECT_NEAR(share, 0.4, 0.05);
  // Segments of 2-6 s (20-60 ticks): a run of one driver is never shorter
  // than 20 ticks, except where two segments of the same driver follow.
  int shortest = 1 << 30, len = 1;
  for (size_t t = 1; t < d.size(); ++t)
    if (d[t] == d[t - 1]) {
      ++len;
    } else {
      shortest = std::min(shortest, len);
      len = 1;
    }
  EXPECT_GE(shortest, 20);
  EXPECT_EQ(run(o).first, d);  // the same seed, the same segments
  DaggerOptions other = o;
  other.seed = 4;
  EXPECT_NE(run(other).first, d);
  DaggerOptions never = o;
  never.share = 0.0;
  EXPECT_EQ(run(never).second, 0.0);
  DaggerOptions always = o;
  always.share = 1.0;
  EXPECT_EQ(run(always).second, 1.0);
  DaggerOptions bad = o;
  bad.share = 1.5;
  EXPECT_THROW(DaggerMix(expert, learner, bad, 0.1), std::invalid_argument);
}

TEST(DaggerMix, TheExpertTakesOverBeforeTheLearnerRunsIntoAStandingVan) {
  auto town = harbor();
  const LaneId id = test::longLane(*town);
  ASSERT_NE(id, kNone);
  const Lane* lane = &town->lane(id);
  // The learner drives at full throttle into a van 40 m on; the expert brakes.
  auto drive = [&](double takeover) {
    World w(town, {}, 1);
    const int van = w.spawnVehicle("van", lane->centre.poseAt(50.0));
    const int car = w.spawnVehicle("sedan", lane->centre.poseAt(10.0));
    test::Constant expert({0.0, 1.0, 0.0}), learner({1.0, 0.0, 0.0}), hold({0, 1, 0});
    DaggerOptions o;
    o.share = 1.0;
    o.takeover_gap = takeover;
    DaggerMix m(expert, learner, o, w.config().tick_s);
    bool hit = false;
    for (int t = 0; t < 200; ++t) {
      w.applyControl(van, hold.act(w, van));
      w.applyControl(car, m.act(w, car));
      w.tick();
      for (const auto& c : w.contacts())
        hit = hit || (c.a.id == car && c.b.id == van) || (c.a.id == van && c.b.id == car);
    }
    return std::make_pair(hit, m.takeovers());
  };
  const auto [hit_without, takeovers_without] = drive(0.0);
  EXPECT_TRUE(hit_without);
  EXPECT_EQ(takeovers_without, 0u);
  const auto [hit_with, takeovers_with] = drive(4.0);
  EXPECT_FALSE(hit_with);
  EXPECT_GE(takeovers_with, 1u);
}

TEST(SteerNoise, TheFollowerRecoversFromImpulses) {
  // Driven with a third of its time under impulses, the follower is pushed off
  // its lane centre (more often than without them), yet corrects: it ends its
  // route within its lane and hits nothing but kerbs.
  auto town = harbor();
  RoutePlanner rp(*town);
  const Route route = rp.random(200.0, 300.0, 11);
  const auto wps = route.waypoints(*town, 1.0);
  ASSERT_GT(wps.size(), 100u);
  struct Drive {
    double worst = 0;
    int off_centre = 0;  // ticks more than 0.5 m from the route
    uint64_t perturbed = 0, ticks = 0;
  };
  auto drive = [&](double share) {
    World w(town, {}, 11);
    const int car = w.spawnVehicle("sedan", wps.front().pose);
    RouteFollower f(*town, route);
    SteerNoiseOptions o;
    o.share = share;
    o.seed = 2;
    SteerNoise n(f, o, w.config().tick_s);
    Drive r;
    for (int t = 0; t < 3000 && f.progress() < f.pathLength() - 10; ++t) {
      step(w, n, car);
      w.tick();
      const ActorState a = w.actor(car);
      double d = 1e9;
      for (const auto& p : wps)
        d = std::min(d, (p.pose.p - Vec2(a.position[0], a.position[1])).norm());
      r.worst = std::max(r.worst, d);
      if (d > 0.5) ++r.off_centre;
      for (const auto& e : w.contacts()) EXPECT_EQ(e.b.kind, ActorKind::Kerb) << "hit something";
    }
    EXPECT_GT(f.progress(), f.pathLength() - 10) << "did not finish the route";
    r.perturbed = n.perturbedTicks();
    r.ticks = n.ticks();
    return r;
  };
  const Drive clean = drive(0.0), noisy = drive(0.3);
  EXPECT_EQ(clean.perturbed, 0u);
  EXPECT_GT(noisy.perturbed, noisy.ticks / 5);
  EXPECT_GT(noisy.off_centre, 2 * clean.off_centre + 20);
  EXPECT_GT(noisy.worst, clean.worst);
  EXPECT_LT(noisy.worst, 1.75) << "drifted out of its lane";
}
