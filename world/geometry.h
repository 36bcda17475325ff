// Plane geometry shared by the town, the world and its sensors: poses, sampled
// centrelines (polylines with arc length and heading) and polygons.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

namespace dt {

using Vec2 = Eigen::Vector2d;

constexpr double kPi = 3.14159265358979323846;

inline double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0) a += 2.0 * kPi;
  return a - kPi;
}

inline Vec2 unitFromHeading(double h) { return {std::cos(h), std::sin(h)}; }
// Left normal of a heading (world frame z up, so left = +90 degrees).
inline Vec2 leftNormal(double h) { return {-std::sin(h), std::cos(h)}; }
inline double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

struct Pose2 {
  Vec2 p{0, 0};
  double yaw = 0;  // rad, counter-clockwise from +x
};

// A centreline sampled densely from exact line / arc / transition pieces.
// Points are spaced at most `kSampleStep` apart; s is the arc length.
class Polyline {
 public:
  static constexpr double kSampleStep = 0.5;

  Polyline() = default;
  explicit Polyline(std::vector<Vec2> pts);

  // Exact primitives, sampled.
  static Polyline line(const Vec2& a, const Vec2& b);
  // Arc from `start` with heading `yaw`, signed curvature k (>0 turns left), length L.
  static Polyline arc(const Vec2& start, double yaw, double k, double length);
  // Line-arc-line fillet between two poses whose tangent lines meet ahead of
  // `from` and behind `to`; falls back to a cubic Hermite transition otherwise.
  static Polyline transition(const Pose2& from, const Pose2& to);

  void append(const Polyline& other);  // joins end to start (drops a duplicate point)
  Polyline offset(double d) const;     // parallel curve, d > 0 to the left
  Polyline sub(double s0, double s1) const;
  Polyline reversed() const;

  const std::vector<Vec2>& points() const { return pts_; }
  template <class A>
  void state(A& a) {
    a(pts_, s_);
  }
  size_t size() const { return pts_.size(); }
  bool empty() const { return pts_.size() < 2; }
  double length() const { return s_.empty() ? 0.0 : s_.back(); }
  double sAt(size_t i) const { return s_[i]; }

  Vec2 pointAt(double s) const;
  double headingAt(double s) const;
  Pose2 poseAt(double s) const { return {pointAt(s), headingAt(s)}; }
  // Signed curvature (1/m) estimated over a window around s.
  double curvatureAt(double s) const;

  // Closest point: arc length s, signed lateral offset d (left positive), distance |d|
  // (or the distance to an end point when the projection falls off an end).
  struct Projection {
    double s = 0, d = 0, distance = 1e18;
    size_t segment = 0;
  };
  Projection project(const Vec2& q) const;
  // Same, searching only the segments within `window` metres of arc length
  // `s_hint` (for callers that follow a path and know roughly where they are).
  Projection project(const Vec2& q, double s_hint, double window) const;
  Projection projectSegment(const Vec2& q, size_t seg) const;

 private:
  void computeArcLength();
  size_t segmentAt(double s) const;
  std::vector<Vec2> pts_;
  std::vector<double> s_;
};

using Polygon = std::vector<Vec2>;

bool pointInPolygon(const Polygon& poly, const Vec2& q);
double polygonArea(const Polygon& poly);
Polygon convexHull(std::vector<Vec2> pts);
// Oriented rectangle centred at c, length along yaw, width across.
Polygon orientedRect(const Vec2& c, double yaw, double length, double width);
// Band of a polyline from lateral offset dl to dr (dl > dr), as one polygon.
Polygon bandPolygon(const Polyline& centre, double d_left, double d_right);
bool segmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d);
bool polygonsOverlap(const Polygon& a, const Polygon& b);

}  // namespace dt
