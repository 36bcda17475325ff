#include <gtest/gtest.h>

#include "world/geometry.h"

using namespace dt;

TEST(Polyline, LineAndArcLengthsAreExact) {
  auto l = Polyline::line({0, 0}, {10, 0});
  EXPECT_NEAR(l.length(), 10.0, 1e-9);
  // Quarter circle of radius 20 turning left.
  auto a = Polyline::arc({0, 0}, 0, 1.0 / 20, 20 * kPi / 2);
  EXPECT_NEAR((a.points().back() - Vec2(20, 20)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(a.headingAt(a.length()), kPi / 2, 0.03);
  EXPECT_NEAR(a.curvatureAt(a.length() / 2), 1.0 / 20, 1e-3);
  // Chord error of the sampling is tiny at 0.5 m steps.
  EXPECT_NEAR(a.length(), 20 * kPi / 2, 0.01);
}

TEST(Polyline, ProjectionGivesArcLengthAndSignedOffset) {
  auto l = Polyline::line({0, 0}, {10, 0});
  auto p = l.project({4, 1.5});
  EXPECT_NEAR(p.s, 4.0, 1e-9);
  EXPECT_NEAR(p.d, 1.5, 1e-9);  // left is positive
  EXPECT_NEAR(l.project({4, -2}).d, -2.0, 1e-9);
  // A hinted search finds the same point near the hint, and only looks there.
  auto a = Polyline::arc({0, 0}, 0, 1.0 / 20, 20 * kPi);
  const Vec2 q = a.pointAt(17.3) + leftNormal(a.headingAt(17.3)) * 0.4;
  EXPECT_NEAR(a.project(q, 15.0, 5.0).s, a.project(q).s, 1e-9);
  EXPECT_NEAR(a.project(q, 15.0, 5.0).s, 17.3, 0.01);
  EXPECT_LT(a.project(q, 50.0, 3.0).s, 53.5);
  EXPECT_GT(a.project(q, 50.0, 3.0).s, 46.5);
}

TEST(Polyline, OffsetOfArcIsConcentric) {
  const double R = 30;
  auto a = Polyline::arc({0, 0}, 0, 1.0 / R, R * kPi / 2);
  auto o = a.offset(-3.5);  // to the right: the outside of a left turn
  const Vec2 centre(0, R);
  for (const auto& p : o.points()) EXPECT_NEAR((p - centre).norm(), R + 3.5, 1e-6);
}

TEST(Polyline, TransitionJoinsPosesWithMatchingHeadings) {
  // A right turn through a junction: east-bound to south-bound.
  Pose2 from{{0, 0}, 0}, to{{8, -8}, -kPi / 2};
  auto t = Polyline::transition(from, to);
  EXPECT_NEAR((t.points().front() - from.p).norm(), 0, 1e-9);
  EXPECT_NEAR((t.points().back() - to.p).norm(), 0, 1e-9);
  EXPECT_NEAR(wrapAngle(t.headingAt(0.01) - from.yaw), 0, 0.05);
  EXPECT_NEAR(wrapAngle(t.headingAt(t.length() - 0.01) - to.yaw), 0, 0.05);
  // Line-arc-line with equal legs: a pure quarter circle of radius 8.
  EXPECT_NEAR(t.length(), 8 * kPi / 2, 0.02);
  // A lateral shift between parallel lanes falls back to a smooth curve.
  auto s = Polyline::transition({{0, 0}, 0}, {{20, 3.5}, 0});
  EXPECT_NEAR((s.points().back() - Vec2(20, 3.5)).norm(), 0, 1e-9);
  EXPECT_GT(s.length(), 20.0);
}

TEST(Polygon, HullAreaAndContainment) {
  auto h = convexHull({{0, 0}, {4, 0}, {4, 3}, {0, 3}, {2, 1}});
  EXPECT_EQ(h.size(), 4u);
  EXPECT_NEAR(std::abs(polygonArea(h)), 12.0, 1e-9);
  EXPECT_TRUE(pointInPolygon(h, {1, 1}));
  EXPECT_FALSE(pointInPolygon(h, {5, 1}));
  auto r = orientedRect({0, 0}, kPi / 4, 4, 2);
  EXPECT_NEAR(std::abs(polygonArea(r)), 8.0, 1e-9);
  EXPECT_TRUE(polygonsOverlap(r, orientedRect({1, 1}, 0, 1, 1)));
  EXPECT_FALSE(polygonsOverlap(r, orientedRect({5, 5}, 0, 1, 1)));
}
