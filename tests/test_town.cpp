#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "world/towns/town_catalog.h"

using namespace dt;

namespace {

const Town& named(const std::string& name) {
  static std::map<std::string, TownPtr> cache;
  auto& t = cache[name];
  if (!t) t = makeTown(name);
  return *t;
}

class EachTown : public ::testing::TestWithParam<std::string> {};

}  // namespace

TEST_P(EachTown, LaneGraphIsStronglyConnected) {
  EXPECT_TRUE(named(GetParam()).stronglyConnected());
}

TEST_P(EachTown, NoLaneOrJunctionInsideABuilding) {
  const Town& t = named(GetParam());
  for (const auto& l : t.lanes())
    for (const auto& p : l.centre.points()) ASSERT_FALSE(t.insideBuilding(p)) << "lane " << l.id;
  for (const auto& j : t.junctions())
    for (const auto& p : j.area) ASSERT_FALSE(t.insideBuilding(p)) << "junction " << j.id;
}

TEST_P(EachTown, NoBuildingOnARoadOrSidewalk) {
  const Town& t = named(GetParam());
  for (size_t i = 0; i < t.buildings().size(); ++i) {
    const auto& b = t.buildings()[i];
    // Sample the footprint on a 1 m lattice.
    for (double u = -0.5; u <= 0.5; u += 1.0 / std::max(1.0, b.length))
      for (double v = -0.5; v <= 0.5; v += 1.0 / std::max(1.0, b.width)) {
        const Vec2 q =
            b.centre + unitFromHeading(b.yaw) * (u * b.length) + leftNormal(b.yaw) * (v * b.width);
        ASSERT_FALSE(t.isDrivable(q)) << "building " << i << " on the road at " << q.transpose();
        ASSERT_FALSE(t.isOnSidewalk(q))
            << "building " << i << " on a sidewalk at " << q.transpose();
      }
  }
}

TEST_P(EachTown, LightsOnlyAtSignalisedJunctionsAndStopSignsElsewhere) {
  const Town& t = named(GetParam());
  for (const auto& h : t.lights()) {
    const Junction& j = t.junction(h.junction);
    EXPECT_TRUE(j.signalized());
    EXPECT_FALSE(j.bend);
    EXPECT_LT((h.p - j.centre).norm(), 40.0);
    // The head stands beside the stop line of a road that ends at this junction.
    const Road& r = t.road(h.road);
    EXPECT_TRUE(r.from == h.junction || r.to == h.junction);
  }
  for (const auto& s : t.stopSigns()) EXPECT_FALSE(t.junction(s.junction).signalized());
  for (const auto& l : t.lanes()) {
    if (l.signal_group == kNone) continue;
    const Junction& j = t.junction(l.ends_at);
    ASSERT_LT(l.signal_group, static_cast<int>(j.signal_groups.size()));
    EXPECT_LT((l.centre.points().back() - j.centre).norm(), 40.0);
  }
}

TEST_P(EachTown, LanesJoinTheirSuccessorsAndSpawnsAreWhereTheySay) {
  const Town& t = named(GetParam());
  for (const auto& l : t.lanes()) {
    EXPECT_FALSE(l.successors.empty()) << "dead-end lane " << l.id;
    for (LaneId s : l.successors) {
      EXPECT_LT((t.lane(s).centre.points().front() - l.centre.points().back()).norm(), 1e-6);
      const auto& pre = t.lane(s).predecessors;
      EXPECT_NE(std::find(pre.begin(), pre.end(), l.id), pre.end());
    }
  }
  for (const auto& sp : t.vehicleSpawns()) {
    ASSERT_TRUE(t.isDrivable(sp.pose.p));
    const auto f = t.nearestLane(sp.pose.p, sp.pose.yaw);
    EXPECT_LT(f.distance, 0.05);
  }
  for (const auto& sp : t.walkerSpawns()) ASSERT_TRUE(t.isOnSidewalk(sp.pose.p));
  EXPECT_GT(t.vehicleSpawns().size(), 100u);
}

TEST_P(EachTown, PropsAndCornerPavementsStayOffTheRoad) {
  const Town& t = named(GetParam());
  for (size_t i = 0; i < t.props().size(); ++i) {
    const Prop& p = t.props()[i];
    for (int k = 0; k < 8; ++k)
      ASSERT_FALSE(t.isDrivable(p.p + unitFromHeading(k * kPi / 4) * (p.radius + 0.3)))
          << propKindName(p.kind) << " " << i << " stands on the road at " << p.p.transpose();
  }
  for (const auto& c : t.sidewalkCorners()) {
    std::vector<Vec2> samples;
    if (c.kerb.empty()) {
      samples.push_back((c.area[0] + c.area[3]) * 0.25 + (c.area[1] + c.area[2]) * 0.25);
    } else {
      const double w = (c.area.front() - c.area.back()).norm();
      for (double s = 0.5; s < c.kerb.length() - 0.5; s += 1.0)
        samples.push_back(c.kerb.pointAt(s) - leftNormal(c.kerb.headingAt(s)) * (w / 2));
    }
    for (const Vec2& q : samples) {
      ASSERT_FALSE(t.isDrivable(q))
          << "corner pavement of junction " << c.junction << " on the road at " << q.transpose();
      ASSERT_TRUE(t.isOnSidewalk(q));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, EachTown,
                         ::testing::Values("Harbor", "Maple", "Bayview", "Ringwood", "Metro",
                                           "Orbit"));

// Every named town, pinned: a fingerprint of its lanes, buildings and props as
// GCC's builds have always generated them. A clang build once drew the two
// coordinates of a lattice node in the other order (a call's arguments are
// unsequenced) and built other towns from the same seeds; the sanitizer
// build (clang) runs this test too.
TEST(Town, NamedTownsAreTheSameWhicheverCompilerBuiltThem) {
  const std::map<std::string, std::array<double, 3>> pinned = {
      // town: {lane points, building centres and sizes, prop positions and heights}
      {"Harbor", {10898935.723716, 139468.782111, 453439.173813}},
      {"Maple", {3181181.836938, 34421.454578, 163866.852515}},
      {"Bayview", {6708461.403408, 76144.025757, 289514.269459}},
      {"Ringwood", {4020551.788952, 61887.733168, 199765.307847}},
      {"Metro", {12995454.859322, 71298.117108, 272545.291829}},
      {"Orbit", {155.775774, 12058.296638, 1971.809066}},
  };
  for (const auto& n : namedTowns()) {
    const Town& t = named(n.name);
    std::array<double, 3> f{0, 0, 0};
    for (const auto& l : t.lanes())
      for (const auto& p : l.centre.points()) f[0] += p.x() + 2 * p.y();
    for (const auto& b : t.buildings())
      f[1] += b.centre.x() + 2 * b.centre.y() + b.yaw + b.length + b.width + b.height;
    for (const auto& q : t.props()) f[2] += q.p.x() + 2 * q.p.y() + q.yaw + q.height;
    std::printf("[ town ] %s {%.6f, %.6f, %.6f}\n", n.name.c_str(), f[0], f[1], f[2]);
    const auto it = pinned.find(n.name);
    if (it == pinned.end()) {
      ADD_FAILURE() << n.name << " has no pinned fingerprint";
      continue;
    }
    for (size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(f[k], it->second[k], 1e-6 * std::max(1.0, std::abs(it->second[k])))
          << n.name << " differs from the pinned town (part " << k << ")";
  }
}

TEST(Town, LaneFrameQueries) {
  const Town& t = named("Harbor");
  const Lane& l = t.lane(t.vehicleSpawns()[5].lane);
  const double s = l.length() / 2;
  const Pose2 p = l.centre.poseAt(s);
  const Vec2 q = p.p + leftNormal(p.yaw) * 1.0;
  const auto f = t.laneFrame(l.id, q);
  EXPECT_NEAR(f.s, s, 0.05);
  EXPECT_NEAR(f.d, 1.0, 1e-6);
  EXPECT_EQ(t.nearestLane(p.p, p.yaw).lane, l.id);
  // The opposite heading finds the lane of the other direction instead.
  const auto back = t.nearestLane(p.p, wrapAngle(p.yaw + kPi));
  ASSERT_NE(back.lane, kNone);
  EXPECT_NE(back.lane, l.id);
  EXPECT_NEAR(back.distance, l.width, 0.05);
  EXPECT_TRUE(t.isDrivable(p.p));
  EXPECT_FALSE(t.isDrivable(t.buildings()[0].centre));
  EXPECT_TRUE(t.insideBuilding(t.buildings()[0].centre));
  EXPECT_DOUBLE_EQ(t.groundHeight(t.walkerSpawns()[0].pose.p), kKerbHeight);
  EXPECT_DOUBLE_EQ(t.groundHeight(p.p), 0.0);
}

TEST(Town, GenerationIsDeterministicAndSeedsDiffer) {
  Town a = generateTown("grid", 5), b = generateTown("grid", 5), c = generateTown("grid", 6);
  ASSERT_EQ(a.lanes().size(), b.lanes().size());
  for (size_t i = 0; i < a.lanes().size(); ++i)
    ASSERT_EQ(a.lanes()[i].centre.points(), b.lanes()[i].centre.points());
  ASSERT_EQ(a.buildings().size(), b.buildings().size());
  const bool same = a.lanes().size() == c.lanes().size() &&
                    a.buildings().size() == c.buildings().size() &&
                    a.buildings()[0].centre == c.buildings()[0].centre;
  EXPECT_FALSE(same);
}

TEST(Town, EveryStyleBuildsValidTownsForManySeeds) {
  for (const auto& st : townStyles())
    for (uint64_t seed = 100; seed < 106; ++seed) {
      Town t = generateTown(st.name, seed);
      EXPECT_TRUE(t.stronglyConnected()) << st.name << ":" << seed;
      EXPECT_GT(t.buildings().size(), 20u) << st.name << ":" << seed;
    }
}

TEST(Town, CatalogHasTheFeaturesAndTheSplit) {
  int train = 0, test = 0;
  std::set<std::string> train_styles, test_styles;
  for (const auto& n : namedTowns()) {
    (n.split == "train" ? train : test)++;
    (n.split == "train" ? train_styles : test_styles).insert(n.style);
  }
  EXPECT_GE(train, 4);
  EXPECT_GE(test, 2);
  for (const auto& s : test_styles)
    EXPECT_EQ(train_styles.count(s), 0u) << "held-out style " << s << " in training";

  int roundabouts = 0, four_way_signal = 0, t_junctions = 0, multi_lane = 0, curved = 0,
      crosswalks = 0;
  for (const auto& n : namedTowns()) {
    const Town& t = named(n.name);
    roundabouts += t.stats().roundabouts;
    crosswalks += t.stats().crosswalks;
    for (const auto& j : t.junctions()) {
      if (j.roads.size() == 4 && j.signalized()) ++four_way_signal;
      if (j.roads.size() == 3 && !j.roundabout) ++t_junctions;
    }
    for (const auto& r : t.roads()) {
      if (r.forward.size() >= 2) ++multi_lane;
      if (std::abs(r.centre.curvatureAt(r.centre.length() / 2)) > 1e-3) ++curved;
    }
  }
  EXPECT_GE(roundabouts, 2);
  EXPECT_GT(four_way_signal, 10);
  EXPECT_GT(t_junctions, 10);
  EXPECT_GT(multi_lane, 10);
  EXPECT_GT(curved, 10);
  EXPECT_GT(crosswalks, 50);
  // Three lanes each way exist somewhere (the held-out avenues).
  bool three = false;
  for (const auto& r : named("Metro").roads()) three = three || r.forward.size() == 3;
  EXPECT_TRUE(three);
}

TEST(Town, BadNamesAndSeedsAreInputErrorsNamingTheValidChoices) {
  try {
    makeTown("Atlantis");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("Harbor"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("avenues"), std::string::npos);
  }
  EXPECT_THROW(makeTown("grid:x7"), InputError);
  EXPECT_THROW(parseSeed("-1"), InputError);
  EXPECT_THROW(parseSeed("99999999999999999999999"), InputError);
  EXPECT_EQ(parseSeed("42"), 42u);
  EXPECT_EQ(makeTown("grid:7")->seed(), 7u);
  EXPECT_EQ(makeTown("Harbor", 9)->style(), "grid");
}
