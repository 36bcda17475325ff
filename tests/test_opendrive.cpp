// OpenDRIVE import: the reference-line maths against closed forms, the
// parser's errors, and the towns built from the small files in
// tests/data/opendrive (written by generate.py there).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "planners/route.h"
#include "world/opendrive/opendrive.h"
#include "world/towns/opendrive_import.h"
#include "world/towns/town_catalog.h"

namespace dt {
namespace {

using odr::buildTown;
using odr::Cubic;
using odr::evalCubics;
using odr::Geometry;
using odr::importOpenDrive;
using odr::Map;
using odr::parseOpenDrive;
using odr::RefPoint;
using odr::sampleGeometry;

std::string dataPath(const std::string& name) {
  return std::string(DT_SOURCE_DIR) + "/tests/data/opendrive/" + name;
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A copy of a test file with one substitution, in a temporary folder.
std::string edited(const std::string& name, const std::string& from, const std::string& to) {
  std::string text = readText(dataPath(name));
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  text.replace(at, from.size(), to);
  const auto dir = std::filesystem::temp_directory_path() / "dt_odr_test";
  std::filesystem::create_directories(dir);
  const std::string out = (dir / ("edited_" + name)).string();
  std::ofstream(out) << text;
  return out;
}

// Normalised Fresnel integrals C(z) = int_0^z cos(pi t^2 / 2) dt and S(z), by
// their power series (converging for the |z| < 3 used here).
void fresnel(double z, double& C, double& S) {
  C = S = 0;
  const double a = kPi / 2;
  double fact = 1;  // n!
  for (int n = 0; n < 60; ++n) {
    if (n > 0) fact *= n;
    const double term = std::pow(a, n) * std::pow(z, 2 * n + 1) / (fact * (2 * n + 1));
    const int k = n / 2;
    const double sign = (k % 2 == 0) ? 1.0 : -1.0;
    (n % 2 == 0 ? C : S) += sign * term;
  }
}

Geometry make(Geometry::Kind k, double length) {
  Geometry g;
  g.kind = k;
  g.length = length;
  g.x = 10;
  g.y = -5;
  g.hdg = 0.4;
  return g;
}

TEST(OpenDrive, LineAndArcEndWhereTheClosedFormsSay) {
  Geometry line = make(Geometry::Kind::Line, 50);
  auto pts = sampleGeometry(line, 1.0);
  EXPECT_NEAR(pts.back().p.x(), 10 + 50 * std::cos(0.4), 1e-9);
  EXPECT_NEAR(pts.back().p.y(), -5 + 50 * std::sin(0.4), 1e-9);
  EXPECT_NEAR(pts.back().s, 50, 1e-12);

  Geometry arc = make(Geometry::Kind::Arc, 100);
  arc.curvature = -0.02;  // a right-hand quarter... of radius 50 m
  pts = sampleGeometry(arc, 1.0);
  const Vec2 centre = Vec2{10, -5} + leftNormal(0.4) * (1 / arc.curvature);
  for (const RefPoint& q : pts) EXPECT_NEAR((q.p - centre).norm(), 50, 1e-9);
  EXPECT_NEAR(pts.back().hdg, wrapAngle(0.4 - 2.0), 1e-12);
}

TEST(OpenDrive, ClothoidEndPoseMatchesTheFresnelIntegrals) {
  // Curvature 0 -> k1 over L: heading c t^2 / 2 with c = k1 / L, and the end
  // (x, y) = sqrt(pi / c) (C(z), S(z)) with z = L sqrt(c / pi), in the
  // geometry's own frame.
  for (double k1 : {0.01, 0.05, -0.08}) {
    Geometry sp = make(Geometry::Kind::Spiral, 60);
    sp.curv_start = 0;
    sp.curv_end = k1;
    const auto pts = sampleGeometry(sp, 2.0);
    const double c = std::abs(k1) / 60, z = 60 * std::sqrt(c / kPi);
    double C, S;
    fresnel(z, C, S);
    const double u = std::sqrt(kPi / c) * C, v = std::sqrt(kPi / c) * S * (k1 > 0 ? 1 : -1);
    const Vec2 want = Vec2{10, -5} + unitFromHeading(0.4) * u + leftNormal(0.4) * v;
    EXPECT_NEAR(pts.back().p.x(), want.x(), 1e-6) << k1;
    EXPECT_NEAR(pts.back().p.y(), want.y(), 1e-6) << k1;
    EXPECT_NEAR(pts.back().hdg, wrapAngle(0.4 + k1 * 60 / 2), 1e-12);
    EXPECT_NEAR(Polyline([&] {
                  std::vector<Vec2> v;
                  for (const auto& q : pts) v.push_back(q.p);
                  return v;
                }())
                    .length(),
                60, 0.01);
  }
}

TEST(OpenDrive, PolynomialsEndOnTheirCurveAtTheirLength) {
  // paramPoly3 (normalised): the end is (u(1), v(1)) in the local frame, the
  // end heading the derivative's direction.
  Geometry pp = make(Geometry::Kind::ParamPoly3, 0);
  pp.bu = 120;
  pp.cv = 90;
  pp.dv = -60;
  double L = 0;
  for (int i = 0; i < 100000; ++i) {
    const double p = (i + 0.5) / 100000;
    L += std::hypot(120, 180 * p - 180 * p * p) / 100000;
  }
  pp.length = L;
  auto pts = sampleGeometry(pp, 1.0);
  const Vec2 end = Vec2{10, -5} + unitFromHeading(0.4) * 120 + leftNormal(0.4) * 30;
  EXPECT_NEAR((pts.back().p - end).norm(), 0, 1e-6);
  EXPECT_NEAR(pts.back().hdg, 0.4, 1e-9);  // v'(1) = 0
  // Half way along the arc length is the S-bend's centre, by symmetry.
  pts = sampleGeometry(pp, L / 100 * (1 + 1e-9));
  ASSERT_EQ(pts.size(), 101u);
  const RefPoint mid = pts[50];
  EXPECT_NEAR(mid.s, L / 2, 1e-9);
  EXPECT_NEAR((mid.p - (Vec2{10, -5} + unitFromHeading(0.4) * 60 + leftNormal(0.4) * 15)).norm(), 0,
              0.01);

  // poly3 v = 0.002 u^2: every sample lies on the parabola and the samples
  // are evenly spaced along the curve.
  Geometry p3 = make(Geometry::Kind::Poly3, 0);
  p3.hdg = 0;
  p3.x = p3.y = 0;
  p3.c = 0.002;
  double Lp = 0;
  for (int i = 0; i < 100000; ++i) Lp += std::hypot(1, 0.004 * (i + 0.5) * 1e-3) * 1e-3;
  p3.length = Lp;
  pts = sampleGeometry(p3, 1.0);
  for (const RefPoint& q : pts) EXPECT_NEAR(q.p.y(), 0.002 * q.p.x() * q.p.x(), 1e-9);
  EXPECT_NEAR(pts.back().p.x(), 100, 1e-4);
  EXPECT_NEAR(pts.back().hdg, std::atan(0.4), 1e-6);
}

TEST(OpenDrive, CubicRecordsApplyFromTheirStart) {
  const std::vector<Cubic> w = {{0, 3.0, 0.1, 0, 0}, {10, 4.0, 0, 0.01, 0}};
  EXPECT_DOUBLE_EQ(evalCubics(w, 5), 3.5);
  EXPECT_DOUBLE_EQ(evalCubics(w, 10), 4.0);
  EXPECT_DOUBLE_EQ(evalCubics(w, 20), 5.0);
  EXPECT_DOUBLE_EQ(evalCubics({}, 3), 0.0);
}

TEST(OpenDrive, SingleRoadsBuildTheirLanes) {
  for (const char* name : {"straight", "arc", "spiral", "parampoly3", "poly3"}) {
    const Map m = parseOpenDrive(dataPath(std::string(name) + ".xodr"));
    ASSERT_EQ(m.roads.size(), 1u) << name;
    const Town t = buildTown(m);
    const TownStats st = t.stats();
    EXPECT_EQ(st.lanes, 2) << name;
    EXPECT_NEAR(st.road_length_m, m.roads[0].length, 0.005 * m.roads[0].length) << name;
    EXPECT_NEAR(st.lane_length_m, 2 * m.roads[0].length, 0.02 * m.roads[0].length) << name;
    EXPECT_EQ(t.sidewalks().size(), 2u) << name;
    EXPECT_GT(st.buildings, 0) << name;
    EXPECT_EQ(t.name(), name);
    EXPECT_EQ(t.style(), "opendrive");
    // 50 km/h from the road's <type>.
    EXPECT_NEAR(t.lane(0).speed_limit, 50 / 3.6, 1e-9);
  }
}

TEST(OpenDrive, LaneWidthPolynomialAndOffsetPlaceTheLanes) {
  const Town t = buildTown(parseOpenDrive(dataPath("lane_width.xodr")));
  ASSERT_EQ(t.roads().size(), 1u);
  const Road& r = t.roads()[0];
  EXPECT_EQ(r.forward.size(), 2u);
  EXPECT_EQ(r.backward.size(), 2u);
  // Widths 3.4 + 0.002 s over 100 m: the mean is 3.5.
  EXPECT_NEAR(r.lane_width, 3.5, 1e-6);
  // The centre line is the reference line moved 0.5 m to its left.
  for (const Vec2& p : r.centre.points()) EXPECT_NEAR(p.y(), 0.5, 1e-9);
  // The outer forward lane's centre 1.5 lane widths right of the centre line.
  EXPECT_NEAR(t.lane(r.forward[1]).centre.pointAt(50).y(), 0.5 - 1.5 * 3.5, 1e-6);
}

TEST(OpenDrive, SignalisedFourWayJunctionFollowsItsConnections) {
  const Town t = buildTown(parseOpenDrive(dataPath("junction4.xodr")));
  const TownStats st = t.stats();
  EXPECT_EQ(st.signalized_junctions, 1);
  EXPECT_EQ(t.lights().size(), 4u);
  EXPECT_TRUE(t.stopSigns().empty());
  int connectors = 0, left = 0, right = 0, straight = 0;
  for (const Lane& l : t.lanes()) {
    if (!l.isConnector()) continue;
    ++connectors;
    left += l.turn == Turn::Left;
    right += l.turn == Turn::Right;
    straight += l.turn == Turn::Straight;
  }
  EXPECT_EQ(connectors, 12);
  EXPECT_EQ(left, 4);
  EXPECT_EQ(right, 4);
  EXPECT_EQ(straight, 4);
  EXPECT_EQ(t.crosswalks().size(), 4u);
  // The file's roads start 12 m from the junction's centre: not trimmed.
  for (const Road& r : t.roads()) EXPECT_NEAR(r.centre.length(), 100, 1e-6);

  // Without the connection 1 -> 3 (road 1's straight on), that movement is gone.
  std::string straight_on;
  for (const auto& r : parseOpenDrive(dataPath("junction4.xodr")).roads)
    if (r.inJunction() && r.predecessor->id == "1" && r.successor->id == "3") straight_on = r.id;
  ASSERT_FALSE(straight_on.empty());
  const std::string conn =
      "<connection id=\"" + straight_on + "\" incomingRoad=\"1\" connectingRoad=\"" + straight_on +
      "\" contactPoint=\"start\"><laneLink from=\"1\" to=\"-1\"/></connection>";
  const Town fewer = buildTown(parseOpenDrive(edited("junction4.xodr", conn, "")));
  int c2 = 0;
  for (const Lane& l : fewer.lanes()) c2 += l.isConnector();
  EXPECT_EQ(c2, 11);

  // A crosswalk object in the file: that one, and none of the builder's.
  const Town one = buildTown(parseOpenDrive(
      edited("junction4.xodr", "    <signals><signal s=\"3\" t=\"4\" id=\"11\"",
             "    <objects><object id=\"x\" type=\"crosswalk\" s=\"6\" t=\"0\" length=\"3\" "
             "width=\"7\"/></objects>\n    <signals><signal s=\"3\" t=\"4\" id=\"11\"")));
  ASSERT_EQ(one.crosswalks().size(), 1u);
  EXPECT_EQ(one.crosswalks()[0].road, 0);
  EXPECT_NEAR(one.crosswalks()[0].a.x(), 12 + 6, 1e-6);
}

TEST(OpenDrive, TJunctionStopSignOnItsStem) {
  const Town t = buildTown(parseOpenDrive(dataPath("tjunction.xodr")));
  EXPECT_EQ(t.stats().signalized_junctions, 0);
  ASSERT_EQ(t.stopSigns().size(), 1u);
  EXPECT_EQ(t.stopSigns()[0].road, 1);  // the file's road 2, the second road read
  int connectors = 0;
  for (const Lane& l : t.lanes()) connectors += l.isConnector();
  EXPECT_EQ(connectors, 6);
  // Routes cross the junction although the arms end in dead ends.
  const RoutePlanner planner(t);
  const Route r = planner.random(50, 250, 3);
  EXPECT_GT(r.length, 50);
}

TEST(OpenDrive, ImportIsDeterministic) {
  const Town a = importOpenDrive(dataPath("junction4.xodr"));
  const Town b = importOpenDrive(dataPath("junction4.xodr"));
  ASSERT_EQ(a.buildings().size(), b.buildings().size());
  for (size_t i = 0; i < a.buildings().size(); ++i)
    EXPECT_EQ(a.buildings()[i].centre, b.buildings()[i].centre);
  EXPECT_EQ(a.props().size(), b.props().size());
}

void expectError(const std::string& path, const std::string& pattern) {
  try {
    buildTown(parseOpenDrive(path));
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    EXPECT_TRUE(std::regex_search(std::string(e.what()), std::regex(pattern)))
        << e.what() << "\n  wanted: " << pattern;
  }
}

TEST(OpenDrive, BadFilesNameTheElementAndLine) {
  // straight.xodr's geometry is on line 7.
  expectError(edited("straight.xodr", " length=\"200.000000\">", ">"),
              R"(:7: <geometry>: missing attribute 'length')");
  expectError(edited("straight.xodr", "<line/>", "<clothoid/>"),
              R"(:7: <clothoid>: unknown geometry 'clothoid'; valid: line, arc, spiral, poly3, )"
              R"(paramPoly3)");
  expectError(edited("straight.xodr", "hdg=\"0.000000000\"", "hdg=\"north\""),
              R"(:7: <geometry>: attribute 'hdg' is not a finite number: 'north')");
  expectError(edited("junction4.xodr", "<predecessor elementType=\"junction\" elementId=\"100\"/>",
                     "<predecessor elementType=\"junction\" elementId=\"999\"/>"),
              R"(:4: <road>: road 1's predecessor names junction '999', which the file does not )"
              R"(have)");
  expectError(edited("straight.xodr", "</planView>", "</planVieww>"), R"(:8: not well-formed XML)");
  expectError(edited("straight.xodr", "length=\"200.000000\" id", "length=\"300\" id"),
              R"(road 1 is 300.000000 m long but its geometry adds up to 200)");
  expectError(edited("straight.xodr", "<OpenDRIVE>", "<OpenSCENARIO>"),
              R"(not well-formed|no <OpenDRIVE> root)");
  expectError(dataPath("missing.xodr"), R"(missing.xodr: cannot open)");
  // The CLI's path: makeTown reads a .xodr spec.
  EXPECT_THROW(makeTown(dataPath("missing.xodr")), InputError);
  EXPECT_TRUE(findTownSpec("a/b/c.xodr").has_value());
}

TEST(OpenDrive, LaneSectionsWithNewLanesSplitTheRoad) {
  const Town t = buildTown(parseOpenDrive(dataPath("lane_sections.xodr")));
  ASSERT_EQ(t.roads().size(), 2u);
  EXPECT_EQ(t.roads()[0].forward.size(), 1u);
  EXPECT_EQ(t.roads()[1].forward.size(), 2u);
  EXPECT_EQ(t.roads()[0].backward.size(), 1u);
  // Each piece cut back 1.5 m at the split for the connectors joining them.
  EXPECT_NEAR(t.roads()[0].centre.length(), 98.5, 1e-6);
  EXPECT_NEAR(t.roads()[1].centre.length(), 98.5, 1e-6);
  int connectors = 0;
  for (const Lane& l : t.lanes()) connectors += l.isConnector();
  EXPECT_EQ(connectors, 3);  // the one lane into both new ones, and one back
  const LaneId one = t.roads()[0].forward[0];
  ASSERT_EQ(t.lane(one).successors.size(), 2u);
}

TEST(OpenDrive, RoadsLinkedWithoutAJunctionMeetAtABend) {
  const Town t = buildTown(parseOpenDrive(dataPath("two_roads.xodr")));
  ASSERT_EQ(t.roads().size(), 2u);
  int bends = 0;
  for (const dt::Junction& j : t.junctions()) bends += j.bend;
  EXPECT_EQ(bends, 1);
  EXPECT_EQ(t.stats().junctions, 0);
  const Route r = RoutePlanner(t).random(100, 220, 1);
  EXPECT_GT(r.length, 100);
}

TEST(OpenDrive, RoundaboutRingIsDrivable) {
  const Town t = buildTown(parseOpenDrive(dataPath("roundabout.xodr")));
  EXPECT_EQ(t.stats().junctions, 4);
  EXPECT_EQ(t.stats().signalized_junctions, 0);
  EXPECT_TRUE(t.stopSigns().empty());  // no signs in the file: right of way
  int one_way = 0;
  for (const Road& r : t.roads()) one_way += r.one_way();
  EXPECT_EQ(one_way, 4);
  const std::vector<char> part = largestStronglyConnected(t.lanes());
  EXPECT_EQ(std::count(part.begin(), part.end(), 1), 8);  // the ring and its connectors
  // From a spoke into the ring and out at another spoke.
  const Route r = RoutePlanner(t).random(120, 260, 5);
  EXPECT_GT(r.steps.size(), 3u);
}

TEST(OpenDrive, RoadMarksSayWhereLanesMayBeChanged) {
  const Town t = buildTown(parseOpenDrive(dataPath("lane_change.xodr")));
  const Road& r = t.roads().at(0);
  ASSERT_EQ(r.forward.size(), 3u);
  ASSERT_EQ(r.backward.size(), 2u);
  EXPECT_TRUE(t.lane(r.forward[0]).may_change_right);  // -1 / -2: both ways
  EXPECT_TRUE(t.lane(r.forward[1]).may_change_left);
  EXPECT_FALSE(t.lane(r.forward[1]).may_change_right);  // -2 / -3: solid
  EXPECT_FALSE(t.lane(r.forward[2]).may_change_left);
  EXPECT_EQ(t.lane(r.forward[1]).right_marking, Marking::Solid);
  EXPECT_FALSE(t.lane(r.backward[0]).may_change_right);  // 1 / 2: towards the centre only
  EXPECT_TRUE(t.lane(r.backward[1]).may_change_left);
  // The route planner keeps to them: from the outer lane it cannot reach the
  // others, and the inner two lanes reach each other.
  const RoutePlanner planner(t);
  EXPECT_THROW(planner.plan(r.forward[2], 10, r.forward[0], 120), NoRoute);
  EXPECT_NO_THROW(planner.plan(r.forward[1], 10, r.forward[0], 120));
  EXPECT_NO_THROW(planner.plan(r.forward[0], 10, r.forward[1], 120));
  EXPECT_NO_THROW(planner.plan(r.backward[1], 10, r.backward[0], 120));
  EXPECT_THROW(planner.plan(r.backward[0], 10, r.backward[1], 120), NoRoute);
}

TEST(OpenDrive, StrayPiecesAreLeftOutOfRoutesWithAWarning) {
  // Harbor's export and one road on its own, far away.
  const TownPtr harbor = makeTown("Harbor");
  const auto dir = std::filesystem::temp_directory_path() / "dt_odr_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "stray.xodr").string();
  odr::exportOpenDrive(*harbor, path);
  std::string text = readText(path);
  const std::string stray = readText(dataPath("straight.xodr"));
  const size_t a = stray.find("  <road "), b = stray.find("</OpenDRIVE>");
  std::string road = stray.substr(a, b - a);
  auto swap = [](std::string& in, const std::string& from, const std::string& to) {
    in.replace(in.find(from), from.size(), to);
  };
  swap(road, "id=\"1\"", "id=\"9999\"");
  swap(road, "x=\"0.000000\" y=\"0.000000\"", "x=\"-900\" y=\"-900\"");
  swap(text, "</OpenDRIVE>", road + "</OpenDRIVE>");
  std::ofstream(path) << text;
  std::vector<std::string> warnings;
  const Town t = buildTown(parseOpenDrive(path), &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("2 of " + std::to_string(t.lanes().size()) +
                             " lanes (on roads 9999) lie outside"),
            std::string::npos)
      << warnings[0];
  const Road& last = t.roads().back();
  for (const SpawnPoint& sp : t.vehicleSpawns())
    EXPECT_TRUE(sp.lane != last.forward[0] && sp.lane != last.backward[0]);
  EXPECT_EQ(t.vehicleSpawns().size(), harbor->vehicleSpawns().size());
}

// Every named town written as OpenDRIVE and read back: the same roads and
// lanes (lengths within 1 %), the same connectors between the same lanes, the
// same control.
class RoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(RoundTrip, ImportOfTheExportGivesTheSameLaneGraph) {
  const TownPtr orig = makeTown(GetParam());
  const auto dir = std::filesystem::temp_directory_path() / "dt_odr_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / (GetParam() + ".xodr")).string();
  odr::exportOpenDrive(*orig, path);
  const Town back = importOpenDrive(path);
  ASSERT_EQ(back.roads().size(), orig->roads().size());
  for (size_t i = 0; i < orig->roads().size(); ++i) {
    const Road &a = orig->roads()[i], &b = back.roads()[i];
    ASSERT_EQ(a.forward, b.forward) << i;  // the same lane ids: roads' lanes come first
    ASSERT_EQ(a.backward, b.backward) << i;
    EXPECT_NEAR(a.lane_width, b.lane_width, 1e-9);
    EXPECT_NEAR(a.speed_limit, b.speed_limit, 1e-9);
  }
  std::map<std::pair<LaneId, LaneId>, double> ca, cb;
  for (const Lane& l : orig->lanes())
    if (l.isConnector()) ca[{l.predecessors.at(0), l.successors.at(0)}] = l.length();
  for (const Lane& l : back.lanes())
    if (l.isConnector()) cb[{l.predecessors.at(0), l.successors.at(0)}] = l.length();
  ASSERT_EQ(ca.size(), cb.size());
  for (const auto& [k, len] : ca) {
    ASSERT_TRUE(cb.count(k)) << k.first << " -> " << k.second;
    EXPECT_NEAR(cb.at(k), len, 0.01 * len);
  }
  for (const Lane& l : orig->lanes()) {
    if (l.isConnector()) continue;
    const Lane& m = back.lane(l.id);
    EXPECT_NEAR(m.length(), l.length(), 0.01 * l.length());
    EXPECT_EQ(m.left, l.left);
    EXPECT_EQ(m.right, l.right);
    EXPECT_EQ(m.may_change_left, l.may_change_left);
    EXPECT_EQ(m.may_change_right, l.may_change_right);
    EXPECT_EQ(m.left_marking, l.left_marking);
    EXPECT_EQ(m.right_marking, l.right_marking);
  }
  const TownStats sa = orig->stats(), sb = back.stats();
  EXPECT_EQ(sa.lanes, sb.lanes);
  EXPECT_EQ(sa.junctions, sb.junctions);
  EXPECT_EQ(sa.signalized_junctions, sb.signalized_junctions);
  EXPECT_EQ(sa.roundabouts, sb.roundabouts);
  EXPECT_EQ(sa.crosswalks, sb.crosswalks);
  for (const Crosswalk& a : orig->crosswalks()) {
    bool found = false;
    for (const Crosswalk& b : back.crosswalks())
      found = found || (b.road == a.road && (b.a - a.a).norm() < 0.01 && (b.b - a.b).norm() < 0.01);
    EXPECT_TRUE(found) << "crosswalk on road " << a.road;
  }
  EXPECT_TRUE(sb.strongly_connected);
  EXPECT_NEAR(sb.lane_length_m, sa.lane_length_m, 0.01 * sa.lane_length_m);
  ASSERT_EQ(back.lights().size(), orig->lights().size());
  // The same heads (junctions come in another order) in the same groups.
  for (const TrafficLightHead& a : orig->lights()) {
    const TrafficLightHead* twin = nullptr;
    for (const TrafficLightHead& b : back.lights())
      if (b.road == a.road && (b.stop_line_a - a.stop_line_a).norm() < 1e-6) twin = &b;
    ASSERT_NE(twin, nullptr) << "light on road " << a.road;
    EXPECT_EQ(twin->group, a.group) << "light on road " << a.road;
  }
  EXPECT_EQ(back.stopSigns().size(), orig->stopSigns().size());
  auto groups = [](const Town& t) {
    std::vector<size_t> n;
    for (const dt::Junction& j : t.junctions()) n.push_back(j.signal_groups.size());
    std::sort(n.begin(), n.end());
    return n;
  };
  EXPECT_EQ(groups(back), groups(*orig));
  EXPECT_EQ(back.sidewalks().size(), orig->sidewalks().size());
  // The scenery comes back as the file's objects (grouped by road), not a new
  // scatter: each building and prop has its twin.
  ASSERT_EQ(back.buildings().size(), orig->buildings().size());
  double worst = 0;
  for (const Building& a : orig->buildings()) {
    const Building* twin = nullptr;
    for (const Building& b : back.buildings())
      if (!twin || (b.centre - a.centre).norm() < (twin->centre - a.centre).norm()) twin = &b;
    worst = std::max(worst, (twin->centre - a.centre).norm());
    EXPECT_NEAR(std::abs(wrapAngle(a.yaw - twin->yaw)), 0, 0.02);
    EXPECT_NEAR(a.height, twin->height, 1e-9);
    EXPECT_EQ(a.colour, twin->colour);
  }
  EXPECT_LT(worst, 0.05);
  ASSERT_EQ(back.props().size(), orig->props().size());
  worst = 0;
  for (const Prop& a : orig->props()) {
    const Prop* twin = nullptr;
    for (const Prop& b : back.props())
      if (b.kind == a.kind && (!twin || (b.p - a.p).norm() < (twin->p - a.p).norm())) twin = &b;
    ASSERT_NE(twin, nullptr);
    if ((twin->p - a.p).norm() > 0.05)
      ADD_FAILURE() << propKindName(a.kind) << " at " << a.p.transpose() << " came back at "
                    << twin->p.transpose();
    worst = std::max(worst, (twin->p - a.p).norm());
  }
  EXPECT_LT(worst, 0.05);
}

INSTANTIATE_TEST_SUITE_P(NamedTowns, RoundTrip,
                         ::testing::Values("Harbor", "Maple", "Bayview", "Ringwood", "Metro",
                                           "Orbit"));

}  // namespace
}  // namespace dt
