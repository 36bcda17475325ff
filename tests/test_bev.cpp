#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>

#include "tests/support.h"
#include "world/bev.h"
#include "world/towns/town_catalog.h"
#include "world/world.h"

using namespace dt;
using dt::test::harbor;

namespace {

const BevRenderer& renderer() {
  static BevRenderer r(harbor());
  return r;
}

// Open ground south of the town: nothing to hit, no road.
Vec2 openGround(const Town& t) { return {t.minCorner().x() + 60, t.minCorner().y() - 80}; }

Vec2 egoToWorld(const Pose2& ego, const Vec2& e) {
  return ego.p + unitFromHeading(ego.yaw) * e.x() + leftNormal(ego.yaw) * e.y();
}

struct Px {
  int row, col;
};
Px pixelOf(const Pose2& ego, const Vec2& world) {
  const BevPoint p = egoToBev(worldToEgo(ego, world));
  return {static_cast<int>(std::lround(p.row)), static_cast<int>(std::lround(p.col))};
}
bool inside(const Px& p) {
  return p.row >= 0 && p.row < kBevSize && p.col >= 0 && p.col < kBevSize;
}

// Bounding box (rows, cols) of the pixels with `cls` within `r` pixels of `c`.
struct Span {
  int rows = 0, cols = 0, count = 0;
};
Span spanAround(const BevLabel& l, int cls, Px c, int r) {
  int r0 = 1 << 30, r1 = -1, c0 = 1 << 30, c1 = -1, n = 0;
  for (int i = std::max(0, c.row - r); i <= std::min(kBevSize - 1, c.row + r); ++i)
    for (int j = std::max(0, c.col - r); j <= std::min(kBevSize - 1, c.col + r); ++j)
      if (l.has(i, j, cls))
        r0 = std::min(r0, i), r1 = std::max(r1, i), c0 = std::min(c0, j), c1 = std::max(c1, j), ++n;
  return n ? Span{r1 - r0 + 1, c1 - c0 + 1, n} : Span{};
}

// A spawn in the middle of a two-way road, its lane next to the centre line.
const SpawnPoint& midRoadSpawn(const Town& t) {
  for (const auto& sp : t.vehicleSpawns()) {
    const Lane& l = t.lane(sp.lane);
    if (l.isConnector() || l.index != 0 || sp.s < 15 || sp.s > l.length() - 25) continue;
    const Road& r = t.road(l.road);
    if (!r.one_way() && std::abs(l.centre.curvatureAt(sp.s)) < 0.005) return sp;
  }
  throw std::runtime_error("no straight mid-road spawn");
}

}  // namespace

TEST(Bev, FrameConventions) {
  const BevPoint p = egoToBev({10, 2});
  EXPECT_DOUBLE_EQ(p.row, 110);
  EXPECT_DOUBLE_EQ(p.col, 86);
  const Vec2 e = bevToEgo(110, 86);
  EXPECT_NEAR(e.x(), 10, 1e-12);
  EXPECT_NEAR(e.y(), 2, 1e-12);
  const Pose2 ego{{100, -50}, 0.7};
  const Vec2 back = worldToEgo(ego, egoToWorld(ego, {3, -4}));
  EXPECT_NEAR(back.x(), 3, 1e-12);
  EXPECT_NEAR(back.y(), -4, 1e-12);
}

TEST(Bev, VehicleLandsAtItsPixelsAndTheEgoIsExcluded) {
  World w(harbor());
  const Pose2 start{openGround(w.town()), 0.3};
  const int ego = w.spawnVehicle("sedan", start);
  const int car = w.spawnVehicle("sedan", {egoToWorld(start, {10, 2}), 0.3});
  const int turned = w.spawnVehicle("van", {egoToWorld(start, {20, -6}), 0.3 + kPi / 2});
  for (int i = 0; i < 20; ++i) w.tick();
  const Snapshot snap = w.snapshot();
  const ActorState ea = w.actor(ego), ca = w.actor(car);
  const Pose2 ep = poseOf(ea);
  const BevLabel l = renderer().label(snap, ep, ego);

  const Px c = pixelOf(ep, poseOf(ca).p);
  EXPECT_NEAR(c.row, 110, 1);
  EXPECT_NEAR(c.col, 86, 1);
  EXPECT_TRUE(l.has(c.row, c.col, kBevVehicle));
  EXPECT_FALSE(l.has(c.row, c.col, kBevBackground));
  const Vec2 fwd = unitFromHeading(ca.yaw), left = leftNormal(ca.yaw);
  const Vec2 outside[4] = {fwd * (ca.extent[0] + 1.0), -fwd * (ca.extent[0] + 1.0),
                           left * (ca.extent[1] + 0.8), -left * (ca.extent[1] + 0.8)};
  for (const Vec2& off : outside) {
    const Px q = pixelOf(ep, poseOf(ca).p + off);
    EXPECT_FALSE(l.has(q.row, q.col, kBevVehicle)) << q.row << "," << q.col;
  }
  const Span s = spanAround(l, kBevVehicle, c, 20);
  const double area_px = 4 * ca.extent[0] * ca.extent[1] / (kBevResolution * kBevResolution);
  EXPECT_NEAR(s.count, area_px, 0.15 * area_px);
  // Same heading as the ego: its long axis runs along the rows.
  EXPECT_NEAR(s.rows, 2 * ca.extent[0] / kBevResolution, 2);
  EXPECT_NEAR(s.cols, 2 * ca.extent[1] / kBevResolution, 2);
  // Turned 90 degrees: along the columns.
  const ActorState ta = w.actor(turned);
  const Span t = spanAround(l, kBevVehicle, pixelOf(ep, poseOf(ta).p), 25);
  EXPECT_NEAR(t.cols, 2 * ta.extent[0] / kBevResolution, 2);
  EXPECT_NEAR(t.rows, 2 * ta.extent[1] / kBevResolution, 2);
  EXPECT_GT(t.cols, t.rows + 10);

  // The ego: left out when named, there when not.
  EXPECT_FALSE(l.has(160, 96, kBevVehicle));
  EXPECT_FALSE(renderer().label(snap, ea).has(160, 96, kBevVehicle));
  const BevLabel all = renderer().label(snap, ep, kNone);
  EXPECT_TRUE(all.has(160, 96, kBevVehicle));
  EXPECT_NEAR(spanAround(all, kBevVehicle, {160, 96}, 20).count, area_px, 0.15 * area_px);
  // Open ground: nothing static in view.
  EXPECT_EQ(l.count(kBevRoad), 0);
}

TEST(Bev, BackgroundIsExactlyWhereNothingElseIs) {
  const auto& sp = midRoadSpawn(*harbor());
  World w(harbor());
  const int ego = w.spawnVehicle("compact", sp.pose);
  w.spawnWalker({egoToWorld(sp.pose, {6, 4}), 0});
  w.tick();
  const BevLabel l = renderer().label(w.snapshot(), w.actor(ego));
  int bg = 0;
  for (uint8_t b : l.bits) {
    EXPECT_EQ(b & 1, (b & 0xFE) == 0 ? 1 : 0);
    bg += b & 1;
  }
  EXPECT_GT(bg, 0);
  EXPECT_GT(l.count(kBevRoad), 1000);
  EXPECT_GT(l.count(kBevPedestrian), 3);
  EXPECT_TRUE(l.has(130, 76, kBevPedestrian));  // 6 m ahead, 4 m left
}

TEST(Bev, RoadAndMarkingsFollowTheLanes) {
  const Town& t = *harbor();
  const auto& sp = midRoadSpawn(t);
  const Lane& lane = t.lane(sp.lane);
  const Snapshot empty;
  const BevLabel l = renderer().label(empty, sp.pose);
  EXPECT_TRUE(l.has(160, 96, kBevRoad));
  for (double ahead : {5.0, 10.0, 20.0}) {
    const Px q = pixelOf(sp.pose, lane.centre.pointAt(sp.s + ahead));
    ASSERT_TRUE(inside(q));
    EXPECT_TRUE(l.has(q.row, q.col, kBevRoad)) << ahead;
    EXPECT_FALSE(l.has(q.row, q.col, kBevLaneMarking)) << ahead;
  }
  // The double centre line, half a lane to the left; the road edge half a lane to the right.
  for (double ahead : {0.0, 4.0, 8.0}) {
    const Pose2 p = lane.centre.poseAt(sp.s + ahead);
    for (double side : {lane.width / 2, -lane.width / 2 + 0.15}) {
      const Px q = pixelOf(sp.pose, p.p + leftNormal(p.yaw) * side);
      bool hit = false;
      for (int dc = -1; dc <= 1; ++dc) hit = hit || l.has(q.row, q.col + dc, kBevLaneMarking);
      EXPECT_TRUE(hit) << "ahead " << ahead << " side " << side;
    }
  }
  // The opposing lane is road, the kerb side beyond the edge is not.
  EXPECT_TRUE(l.has(160, static_cast<int>(96 - lane.width / kBevResolution), kBevRoad));
  EXPECT_FALSE(l.has(160, static_cast<int>(96 + 1.5 * lane.width / kBevResolution), kBevRoad));

  // A building centre in view from some spawn has no road bit.
  int buildings = 0;
  for (const auto& s2 : t.vehicleSpawns()) {
    const BevLabel l2 = renderer().label(empty, s2.pose);
    for (const auto& b : t.buildings()) {
      const Px q = pixelOf(s2.pose, b.centre);
      if (!inside(q)) continue;
      EXPECT_FALSE(l2.has(q.row, q.col, kBevRoad));
      EXPECT_TRUE(l2.has(q.row, q.col, kBevBackground));
      ++buildings;
    }
    if (buildings >= 5) break;
  }
  EXPECT_GE(buildings, 5);
}

// Random points of the town: the static raster's road bit is isDrivable (at
// least `min_drivable` of the 4000 points on the road).
void expectRasterAgrees(const Town& t, const BevRenderer& r, int min_drivable) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(t.minCorner().x(), t.maxCorner().x());
  std::uniform_real_distribution<double> uy(t.minCorner().y(), t.maxCorner().y());
  int agree = 0, n = 4000, drivable = 0;
  for (int i = 0; i < n; ++i) {
    const Vec2 q(ux(rng), uy(rng));
    const int col = static_cast<int>(std::lround((q.x() - r.staticOrigin().x()) / kBevResolution));
    const int row = static_cast<int>(std::lround((q.y() - r.staticOrigin().y()) / kBevResolution));
    const bool road = (r.staticAt(row, col) >> kBevRoad) & 1;
    agree += road == t.isDrivable(q);
    drivable += t.isDrivable(q);
  }
  EXPECT_GT(drivable, min_drivable);
  EXPECT_GT(agree, 0.97 * n);
}

TEST(Bev, StaticRasterAgreesWithTheTown) { expectRasterAgrees(*harbor(), renderer(), 200); }

TEST(Bev, StaticRasterAgreesWithAnImportedTown) {
  const TownPtr t = makeTown(std::string(DT_SOURCE_DIR) + "/tests/data/opendrive/roundabout.xodr");
  expectRasterAgrees(*t, BevRenderer(t), 100);  // a small town in open ground: 3 % road
}

TEST(Bev, LightBandsShowTheLightState) {
  auto town = harbor();
  const Lane* lane = nullptr;
  for (const auto& l : town->lanes())
    if (l.signal_group != kNone && l.length() > 25) {
      lane = &l;
      break;
    }
  ASSERT_NE(lane, nullptr);
  const double stop = lane->length() - 5.0;
  const Pose2 ego = lane->centre.poseAt(stop - 15.0);
  const Px band = pixelOf(ego, lane->centre.pointAt(stop - 1.5));
  const Px before = pixelOf(ego, lane->centre.pointAt(stop - 5.0));
  const Px after = pixelOf(ego, lane->centre.pointAt(stop + 1.0));
  EXPECT_NEAR(band.row, 160 - 13.5 / kBevResolution, 2);
  World w(town);
  w.setLightTiming(lane->ends_at, {2.0, 1.0, 1.0});
  auto stepUntil = [&](LightState s) {
    for (int i = 0; i < 200 && w.laneLight(lane->id) != s; ++i) w.tick();
    ASSERT_EQ(w.laneLight(lane->id), s);
  };
  const struct {
    LightState state;
    int cls;
  } cases[] = {{LightState::Green, kBevGreen},
               {LightState::Yellow, kBevYellow},
               {LightState::Red, kBevRed},
               {LightState::Green, kBevGreen}};
  for (const auto& c : cases) {
    stepUntil(c.state);
    const BevLabel l = renderer().label(w.snapshot(), ego);
    for (int cls : {kBevGreen, kBevYellow, kBevRed})
      EXPECT_EQ(l.has(band.row, band.col, cls), cls == c.cls) << lightStateName(c.state) << cls;
    EXPECT_TRUE(l.has(band.row, band.col, kBevRoad));
    for (int cls : {kBevGreen, kBevYellow, kBevRed}) {
      EXPECT_FALSE(l.has(before.row, before.col, cls));
      EXPECT_FALSE(l.has(after.row, after.col, cls));
    }
  }
}

TEST(Bev, StopSignLanesAreRed) {
  auto town = harbor();
  const Lane* lane = nullptr;
  for (const auto& l : town->lanes())
    if (l.stop_sign && l.length() > 25) lane = &l;
  if (!lane) GTEST_SKIP() << "Harbor has no stop-sign lane";
  const double stop = lane->length() - 5.0;
  const Pose2 ego = lane->centre.poseAt(stop - 15.0);
  const Px band = pixelOf(ego, lane->centre.pointAt(stop - 1.5));
  const BevLabel l = renderer().label(World(town).snapshot(), ego);
  EXPECT_TRUE(l.has(band.row, band.col, kBevRed));
  EXPECT_FALSE(l.has(band.row, band.col, kBevGreen));
}

TEST(Bev, InstanceCentresOffsetsAndFlow) {
  const Pose2 ego{{100, -50}, 0.7};
  auto actor = [&](int id, ActorKind kind, const Vec2& e, double rel_yaw) {
    ActorState a;
    a.id = id;
    a.kind = kind;
    const Vec2 p = egoToWorld(ego, e);
    a.position = {p.x(), p.y(), 0.7};
    a.yaw = ego.yaw + rel_yaw;
    a.extent = kind == ActorKind::Vehicle ? std::array<double, 3>{2.4, 0.9, 0.7}
                                          : std::array<double, 3>{0.3, 0.3, 0.875};
    return a;
  };
  Snapshot now, next;
  now.actors = {actor(0, ActorKind::Vehicle, {0, 0}, 0),  // the ego
                actor(5, ActorKind::Vehicle, {10, 2}, 0), actor(7, ActorKind::Walker, {20, -6}, 0),
                actor(9, ActorKind::Vehicle, {4, -10}, kPi / 2)};
  const double v = 8.0;  // m/s forward, along the ego's heading
  next.actors = {now.actors[0], actor(5, ActorKind::Vehicle, {10 + v * 0.1, 2}, 0),
                 actor(7, ActorKind::Walker, {20, -6 + 0.14}, 0)};  // 9 has gone
  const BevInstances in = renderer().instances(now, &next, ego, 0);

  EXPECT_EQ(in.idAt(110, 86), 6);
  EXPECT_EQ(in.idAt(60, 126), 8);
  EXPECT_EQ(in.idAt(140, 146), 10);
  EXPECT_EQ(in.idAt(160, 96), 0);  // the ego
  EXPECT_EQ(in.idAt(110, 60), 0);
  EXPECT_NEAR(in.centreAt(110, 86), 1.0, 1e-3);
  EXPECT_NEAR(in.centreAt(60, 126), 1.0, 1e-3);
  const double one = std::exp(-1.0 / (2 * 9)), two = std::exp(-4.0 / (2 * 9));
  EXPECT_NEAR(in.centreAt(111, 86), one, 1e-4);
  EXPECT_NEAR(in.centreAt(110, 85), one, 1e-4);
  EXPECT_NEAR(in.centreAt(112, 86), two, 1e-4);
  EXPECT_NEAR(in.centreAt(111, 87), std::exp(-2.0 / 18), 1e-4);
  EXPECT_LT(in.centreAt(0, 0), 1e-6);
  EXPECT_NEAR(in.centreAt(160, 96), 0.0, 1e-6);  // no ego peak

  EXPECT_NEAR(in.offsetAt(112, 86, 0), -2, 1e-4);
  EXPECT_NEAR(in.offsetAt(112, 86, 1), 0, 1e-4);
  EXPECT_NEAR(in.offsetAt(108, 88, 0), 2, 1e-4);
  EXPECT_NEAR(in.offsetAt(108, 88, 1), -2, 1e-4);
  EXPECT_EQ(in.offsetAt(110, 60, 0), 0);

  // 0.8 m forward in 0.1 s: 4 rows up; the walker steps 0.7 px to the left.
  for (int r : {102, 110, 118}) {
    EXPECT_NEAR(in.flowAt(r, 86, 0), -v * 0.1 / kBevResolution, 1e-4) << r;
    EXPECT_NEAR(in.flowAt(r, 86, 1), 0, 1e-4);
  }
  EXPECT_NEAR(in.flowAt(60, 126, 0), 0, 1e-4);
  EXPECT_NEAR(in.flowAt(60, 126, 1), -0.7, 1e-4);
  EXPECT_EQ(in.flowAt(140, 146, 0), 0);  // gone by the next tick
  EXPECT_EQ(in.flowAt(140, 146, 1), 0);
  EXPECT_EQ(in.flowAt(110, 60, 0), 0);

  // The rotated vehicle's instance is long across the columns.
  int cols = 0, rows = 0;
  for (int c = 0; c < kBevSize; ++c) cols += in.idAt(140, c) == 10;
  for (int r = 0; r < kBevSize; ++r) rows += in.idAt(r, 146) == 10;
  EXPECT_NEAR(cols, 24, 2);
  EXPECT_NEAR(rows, 9, 2);

  // Without a next snapshot, no flow.
  const BevInstances still = renderer().instances(now, nullptr, ego, 0);
  for (float f : still.flow) ASSERT_EQ(f, 0.0f);
  EXPECT_EQ(still.id, in.id);
}

TEST(Bev, FlowOfADrivingVehicle) {
  World w(harbor());
  const Pose2 start{openGround(w.town()), -0.4};
  const int car = w.spawnVehicle("sedan", start);
  w.applyControl(car, VehicleControl::fromAction(0.5, 0.0));
  for (int i = 0; i < 40; ++i) w.tick();
  const Snapshot now = w.snapshot();
  const ActorState a = w.actor(car);
  w.tick();
  const Snapshot next = w.snapshot();
  const double v = (poseOf(w.actor(car)).p - poseOf(a).p).norm() / 0.1;
  EXPECT_GT(v, 3.0);
  // The ego watches from 12 m behind, same heading.
  const Pose2 ego{poseOf(a).p - unitFromHeading(a.yaw) * 12.0, a.yaw};
  const BevInstances in = renderer().instances(now, &next, ego);
  const Px c = pixelOf(ego, poseOf(a).p);
  EXPECT_EQ(c.row, 100);
  EXPECT_EQ(in.idAt(c.row, c.col), car + 1);
  EXPECT_NEAR(in.flowAt(c.row, c.col, 0), -v * 0.1 / kBevResolution, 0.05);
  EXPECT_NEAR(in.flowAt(c.row, c.col, 1), 0, 0.05);
}

TEST(Bev, RouteMapFollowsTheRoute) {
  const Pose2 ego{{30, 40}, -1.1};
  const std::vector<Vec2> route = {egoToWorld(ego, {-20, 0}), egoToWorld(ego, {60, 0})};
  const auto m = renderRouteMap(route, ego);
  ASSERT_EQ(m.size(), static_cast<size_t>(kRouteSize * kRouteSize));
  auto at = [&](int r, int c) { return m[static_cast<size_t>(r * kRouteSize + c)]; };
  for (int r : {0, 10, 20, 40, 53, 63}) {
    EXPECT_EQ(at(r, 32), 255) << r;
    EXPECT_EQ(at(r, 17), 0) << r;
    EXPECT_EQ(at(r, 47), 0) << r;
    int width = 0;
    for (int c = 0; c < kRouteSize; ++c) width += at(r, c) == 255;
    EXPECT_NEAR(width, kRouteWidth / kRouteResolution, 1.5);
  }
  for (uint8_t v : m) EXPECT_TRUE(v == 0 || v == 255);
  // A route turning left 20 m ahead: lit to the left, not to the right.
  const auto turn = renderRouteMap(
      {egoToWorld(ego, {0, 0}), egoToWorld(ego, {20, 0}), egoToWorld(ego, {20, 30})}, ego);
  const int row20 = static_cast<int>(std::lround(kRouteEgoRow - 20 / kRouteResolution));
  EXPECT_EQ(turn[static_cast<size_t>(row20 * kRouteSize + 10)], 255);
  EXPECT_EQ(turn[static_cast<size_t>(row20 * kRouteSize + 55)], 0);
  EXPECT_EQ(turn[static_cast<size_t>(5 * kRouteSize + 32)], 0);
  // One waypoint: a disc of the route's width.
  const auto dot = renderRouteMap({egoToWorld(ego, {10, 0})}, ego);
  const int row10 = static_cast<int>(std::lround(kRouteEgoRow - 10 / kRouteResolution));
  EXPECT_EQ(dot[static_cast<size_t>(row10 * kRouteSize + 32)], 255);
  EXPECT_EQ(dot[static_cast<size_t>((row10 + 5) * kRouteSize + 32)], 0);
  EXPECT_EQ(dot[static_cast<size_t>(row10 * kRouteSize + 38)], 0);
  EXPECT_TRUE(renderRouteMap({}, ego) == std::vector<uint8_t>(kRouteSize * kRouteSize, 0));
  // A route far away shows nothing.
  const auto far = renderRouteMap({egoToWorld(ego, {500, 0}), egoToWorld(ego, {900, 0})}, ego);
  for (uint8_t v : far) ASSERT_EQ(v, 0);
}

TEST(Bev, RouteFromLanesIsTheirCentreLines) {
  const Town& t = *harbor();
  const auto& sp = midRoadSpawn(t);
  const Lane& a = t.lane(sp.lane);
  const Lane& b = t.lane(a.successors.front());
  const auto pts = routeFromLanes(t, {a.id, b.id});
  EXPECT_EQ(pts.size(), a.centre.size() + b.centre.size() - 1);
  EXPECT_NEAR((pts.front() - a.centre.points().front()).norm(), 0, 1e-12);
  EXPECT_NEAR((pts.back() - b.centre.points().back()).norm(), 0, 1e-12);
  const auto m = renderRouteMap(pts, sp.pose);
  EXPECT_EQ(m[static_cast<size_t>(20 * kRouteSize + 32)], 255);  // 20 m along the lane, straight
  EXPECT_THROW(routeFromLanes(t, {a.id, 1 << 20}), InputError);
  EXPECT_THROW(renderRouteMap(pts, {{std::nan(""), 0}, 0}), std::runtime_error);
  EXPECT_THROW(renderer().label(Snapshot{}, Pose2{{0, 0}, std::nan("")}), std::runtime_error);
  // Far outside the town: nothing static, no crash.
  const BevLabel far = renderer().label(Snapshot{}, Pose2{{1e9, -1e9}, 1.0});
  EXPECT_EQ(far.count(kBevBackground), kBevSize * kBevSize);
}

TEST(Bev, SameInputsGiveIdenticalBuffers) {
  World w(harbor(), {}, 3);
  const auto& spawns = harbor()->vehicleSpawns();
  const int ego = w.spawnVehicle("suv", spawns[3].pose);
  for (size_t i = 10; i < 60; i += 5) w.spawnVehicle("compact", spawns[i].pose);
  for (size_t i = 0; i < 40; i += 4) w.spawnWalker(harbor()->walkerSpawns()[i].pose);
  w.tick();
  const Snapshot now = w.snapshot();
  w.tick();
  const Snapshot next = w.snapshot();
  const auto route = routeFromLanes(*harbor(), {spawns[3].lane});
  const BevRenderer other(harbor());
  const BevFrame a = renderer().frame(now, &next, w.actor(ego), route);
  const BevFrame b = renderer().frame(now, &next, w.actor(ego), route);
  const BevFrame c = other.frame(now, &next, poseOf(w.actor(ego)), ego, route);
  for (const BevFrame* f : {&b, &c}) {
    EXPECT_EQ(a.label.bits, f->label.bits);
    EXPECT_EQ(a.instances.id, f->instances.id);
    EXPECT_EQ(a.instances.centre, f->instances.centre);
    EXPECT_EQ(a.instances.offset, f->instances.offset);
    EXPECT_EQ(a.instances.flow, f->instances.flow);
    EXPECT_EQ(a.route, f->route);
  }
  EXPECT_GT(a.label.count(kBevRoad), 0);
  EXPECT_GT(std::count(a.route.begin(), a.route.end(), 255), 0);
}

TEST(Bev, ColourImagesAndPngFiles) {
  BevLabel l;
  l.bits.assign(kBevSize * kBevSize, 1 << kBevBackground);
  l.bits[0] = (1 << kBevRoad) | (1 << kBevLaneMarking);
  l.bits[1] = (1 << kBevRoad) | (1 << kBevVehicle) | (1 << kBevRed);
  l.bits[2] = (1 << kBevRoad) | (1 << kBevGreen);
  l.bits[3] = 1 << kBevRoad;
  const auto rgb = bevToRgb(l);
  auto colourAt = [&](const std::vector<uint8_t>& img, int i) {
    return std::array<int, 3>{img[3 * i], img[3 * i + 1], img[3 * i + 2]};
  };
  auto expect = [&](int cls) {
    const BevColour c = bevPalette(cls);
    return std::array<int, 3>{c.r, c.g, c.b};
  };
  EXPECT_EQ(colourAt(rgb, 0), expect(kBevLaneMarking));
  EXPECT_EQ(colourAt(rgb, 1), expect(kBevVehicle));
  EXPECT_EQ(colourAt(rgb, 2), expect(kBevGreen));
  EXPECT_EQ(colourAt(rgb, 3), expect(kBevRoad));
  EXPECT_EQ(colourAt(rgb, 4), expect(kBevBackground));

  const auto dir =
      std::filesystem::temp_directory_path() / ("dt_bev_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string bev = (dir / "bev.png").string(), route = (dir / "route.png").string(),
                    heat = (dir / "heat.png").string();
  writeBevPng(bev, l);
  const Image img = readPng(bev);
  EXPECT_EQ(img.rows, kBevSize);
  EXPECT_EQ(img.cols, kBevSize);
  ASSERT_EQ(img.channels, 3);
  EXPECT_EQ(img.data, rgb);
  EXPECT_FALSE(std::filesystem::exists(bev + ".partial"));

  std::vector<uint8_t> r(kRouteSize * kRouteSize, 0);
  r[5] = 255;
  writeRoutePng(route, r);
  const Image ri = readPng(route);
  EXPECT_EQ(ri.channels, 1);
  EXPECT_EQ(ri.data, r);
  std::vector<float> h(kBevSize * kBevSize, 0.0f);
  h[7] = 1.0f;
  h[8] = 0.5f;
  writeHeatmapPng(heat, h);
  const Image hi = readPng(heat);
  EXPECT_EQ(hi.data[7], 255);
  EXPECT_EQ(hi.data[8], 128);
  EXPECT_EQ(hi.data[9], 0);
  EXPECT_THROW(writeRoutePng(route, {1, 2, 3}), std::runtime_error);
  EXPECT_THROW(writeBevPng((dir / "no" / "such" / "dir.png").string(), l), std::runtime_error);
  std::filesystem::remove_all(dir);
}
