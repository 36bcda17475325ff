#include <gtest/gtest.h>

#include <limits>
#include <queue>
#include <random>

#include "planners/route.h"
#include "world/towns/town_catalog.h"
#include "world/towns/town_generator.h"

using namespace dt;

namespace {

// A hand-made town: two 100 m blocks side by side (T-junctions where they
// meet, bends at the corners) and a spur from the bottom-right corner to a
// dead end (no U-turns, so nothing comes back out of it).
//   3 ---- 4 ---- 5
//   |      |      |
//   0 ---- 1 ---- 2 ---- 6
Town ladderWithSpur() {
  RoadGraph g;
  for (Vec2 p : {Vec2(0, 0), Vec2(100, 0), Vec2(200, 0), Vec2(0, 100), Vec2(100, 100),
                 Vec2(200, 100), Vec2(300, 0)}) {
    RoadGraph::Node n;
    n.p = p;
    g.nodes.push_back(n);
  }
  auto e = [&](int a, int b) {
    RoadGraph::Edge ed;
    ed.a = a;
    ed.b = b;
    g.edges.push_back(ed);
  };
  e(0, 1);  // road 0
  e(1, 2);  // road 1
  e(3, 4);  // road 2
  e(4, 5);  // road 3
  e(0, 3);  // road 4
  e(1, 4);  // road 5
  e(2, 5);  // road 6
  e(2, 6);  // road 7: the spur
  return buildTown(g, StyleParams{}, "ladder", "test", 1);
}

LaneId laneOf(const Town& t, RoadId road, bool forward) {
  const Road& r = t.road(road);
  return forward ? r.forward.at(0) : r.backward.at(0);
}

// Reference: Dijkstra over (lane, entry) states with the same costs, no heuristic.
double dijkstra(const Town& t, LaneId a, double sa, LaneId b, double sb, double lc) {
  const size_t n = t.lanes().size();
  std::vector<double> d(2 * n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  d[2 * a + 1] = 0;
  q.push({0, 2 * static_cast<size_t>(a) + 1});
  double best = std::numeric_limits<double>::infinity();
  while (!q.empty()) {
    const double g = q.top().first;  // not a structured binding: `go` captures g
    const size_t st = q.top().second;
    q.pop();
    if (g > d[st]) continue;
    const Lane& l = t.lane(static_cast<LaneId>(st / 2));
    const double entry = st % 2 ? sa : 0;
    if (l.id == b && entry <= sb) best = std::min(best, g + sb - entry);
    auto go = [&](size_t m, double c) {
      if (g + c < d[m]) q.push({d[m] = g + c, m});
    };
    for (LaneId m : l.successors) go(2 * static_cast<size_t>(m), l.length() - entry);
    if (l.left != kNone) go(2 * static_cast<size_t>(l.left) + st % 2, lc);
    if (l.right != kNone) go(2 * static_cast<size_t>(l.right) + st % 2, lc);
  }
  return best;
}

}  // namespace

TEST(Route, ShortestOnAHandMadeLadder) {
  const Town t = ladderWithSpur();
  RoutePlanner rp(t);
  const LaneId east = laneOf(t, 0, true), west = laneOf(t, 0, false);
  // Same lane, ahead: just drive on.
  Route r = rp.plan(east, 10, east, 60);
  ASSERT_EQ(r.steps.size(), 1u);
  EXPECT_NEAR(r.length, 50, 1e-9);
  // Back the other way on the same road: the only way is up the middle (left),
  // right along the top, down the right side and back west through node 1.
  r = rp.plan(east, 10, west, t.lane(west).length() - 10);
  EXPECT_NEAR(r.length, dijkstra(t, east, 10, west, t.lane(west).length() - 10, 15.0), 1e-6);
  EXPECT_GT(r.length, 480);
  EXPECT_LT(r.length, 620);
  std::string turns;
  for (const auto& st : r.steps) {
    EXPECT_NE(t.lane(st.lane).road, 7) << "route went into the dead-end spur";
    if (st.command == Command::Left) turns += 'L';
    if (st.command == Command::Right) turns += 'R';
    if (st.command == Command::Straight) turns += 'S';
  }
  EXPECT_EQ(turns, "LRRRS");
  // The route is continuous: each lane is a successor of the one before.
  for (size_t i = 1; i < r.steps.size(); ++i) {
    const auto& succ = t.lane(r.steps[i - 1].lane).successors;
    EXPECT_NE(std::find(succ.begin(), succ.end(), r.steps[i].lane), succ.end());
  }
}

TEST(Route, RefusesImpossibleRoutesClearly) {
  const Town t = ladderWithSpur();
  RoutePlanner rp(t);
  // Out along the spur, the dead end has no way back.
  const LaneId out = laneOf(t, 7, true), back = laneOf(t, 7, false);
  try {
    rp.plan(out, 5, back, 5);
    FAIL() << "expected NoRoute";
  } catch (const NoRoute& e) {
    EXPECT_NE(std::string(e.what()).find("no route from lane " + std::to_string(out)),
              std::string::npos);
  }
  // Behind the start on the same lane is not reachable either (no loop back here).
  EXPECT_THROW(rp.plan(out, 30, out, 10), NoRoute);
  EXPECT_THROW(rp.plan(999999, 0, out, 0), std::out_of_range);
}

TEST(Route, AStarMatchesDijkstraInANamedTown) {
  auto town = makeTown("Metro");  // multi-lane: lane changes matter
  RoutePlanner rp(*town);
  std::mt19937_64 rng(5);
  const auto& sp = town->vehicleSpawns();
  int changes = 0;
  for (int k = 0; k < 40; ++k) {
    const auto& a = sp[rng() % sp.size()];
    const auto& b = sp[rng() % sp.size()];
    const Route r = rp.plan(a.lane, a.s, b.lane, b.s);  // strongly connected: always a route
    EXPECT_NEAR(r.length, dijkstra(*town, a.lane, a.s, b.lane, b.s, 15.0), 1e-6);
    for (const auto& st : r.steps)
      changes += st.command == Command::ChangeLaneLeft || st.command == Command::ChangeLaneRight;
    const auto wps = r.waypoints(*town);
    ASSERT_FALSE(wps.empty());
    EXPECT_LT((wps.front().pose.p - a.pose.p).norm(), 0.5);
    EXPECT_LT((wps.back().pose.p - town->lane(b.lane).centre.pointAt(b.s)).norm(), 2.5);
  }
  EXPECT_GT(changes, 0) << "no route in a multi-lane town used a lane change";
}

TEST(Route, RandomRoutesHaveTheRequestedLength) {
  auto town = makeTown("Harbor");
  RoutePlanner rp(*town);
  for (uint64_t s = 0; s < 5; ++s) {
    const Route r = rp.random(500, 2000, s);
    EXPECT_GE(r.length, 500);
    EXPECT_LE(r.length, 2000);
    EXPECT_EQ(rp.random(500, 2000, s).length, r.length);  // seeded
  }
  EXPECT_THROW(rp.random(50000, 60000, 1), NoRoute);
}
