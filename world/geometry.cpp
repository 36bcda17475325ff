#include "world/geometry.h"

#include <algorithm>

namespace dt {

Polyline::Polyline(std::vector<Vec2> pts) : pts_(std::move(pts)) { computeArcLength(); }

void Polyline::computeArcLength() {
  s_.assign(pts_.size(), 0.0);
  for (size_t i = 1; i < pts_.size(); ++i) s_[i] = s_[i - 1] + (pts_[i] - pts_[i - 1]).norm();
}

Polyline Polyline::line(const Vec2& a, const Vec2& b) {
  const double L = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(L / kSampleStep)));
  std::vector<Vec2> pts;
  pts.reserve(n + 1);
  for (int i = 0; i <= n; ++i) pts.push_back(a + (b - a) * (static_cast<double>(i) / n));
  return Polyline(std::move(pts));
}

Polyline Polyline::arc(const Vec2& start, double yaw, double k, double length) {
  const int n = std::max(1, static_cast<int>(std::ceil(length / kSampleStep)));
  std::vector<Vec2> pts;
  pts.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double s = length * i / n;
    if (std::abs(k) < 1e-9) {
      pts.push_back(start + unitFromHeading(yaw) * s);
    } else {
      const double r = 1.0 / k;
      // centre to the left for k > 0
      const Vec2 c = start + leftNormal(yaw) * r;
      const double a0 = yaw - kPi / 2;
      pts.push_back(c + unitFromHeading(a0 + k * s) * r);
    }
  }
  return Polyline(std::move(pts));
}

static Polyline hermite(const Pose2& from, const Pose2& to) {
  const double L = (to.p - from.p).norm();
  const Vec2 m0 = unitFromHeading(from.yaw) * L;
  const Vec2 m1 = unitFromHeading(to.yaw) * L;
  const int n = std::max(4, static_cast<int>(std::ceil(1.5 * L / Polyline::kSampleStep)));
  std::vector<Vec2> pts;
  pts.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n, t2 = t * t, t3 = t2 * t;
    pts.push_back((2 * t3 - 3 * t2 + 1) * from.p + (t3 - 2 * t2 + t) * m0 +
                  (-2 * t3 + 3 * t2) * to.p + (t3 - t2) * m1);
  }
  return Polyline(std::move(pts));
}

Polyline Polyline::transition(const Pose2& from, const Pose2& to) {
  const Vec2 u0 = unitFromHeading(from.yaw), u1 = unitFromHeading(to.yaw);
  const double theta = wrapAngle(to.yaw - from.yaw);
  const Vec2 delta = to.p - from.p;
  if (std::abs(theta) < 1e-3) {
    // Parallel: a straight line when aligned, otherwise a smooth lateral shift.
    if (std::abs(cross2(u0, delta)) < 1e-3) return line(from.p, to.p);
    return hermite(from, to);
  }
  // from.p + t u0 = to.p - r u1, i.e. t u0 + r u1 = delta (Cramer's rule).
  const double den = cross2(u0, u1);
  const double t = cross2(delta, u1) / den;
  const double r = cross2(u0, delta) / den;
  if (t <= 1e-6 || r <= 1e-6) return hermite(from, to);
  const Vec2 corner = from.p + u0 * t;
  const double T = std::min(t, r);
  const double R = T / std::tan(std::abs(theta) / 2);
  const Vec2 a = corner - u0 * T;
  const Vec2 b = corner + u1 * T;
  Polyline out;
  if ((a - from.p).norm() > 1e-6) out = line(from.p, a);
  out.append(arc(a, from.yaw, (theta > 0 ? 1.0 : -1.0) / R, R * std::abs(theta)));
  if ((to.p - b).norm() > 1e-6) out.append(line(b, to.p));
  return out;
}

void Polyline::append(const Polyline& o) {
  if (o.pts_.empty()) return;
  size_t start = 0;
  if (!pts_.empty() && (pts_.back() - o.pts_.front()).norm() < 1e-6) start = 1;
  pts_.insert(pts_.end(), o.pts_.begin() + start, o.pts_.end());
  computeArcLength();
}

Polyline Polyline::offset(double d) const {
  const size_t n = pts_.size();
  std::vector<Vec2> out(n);
  if (n < 2) return Polyline(pts_);
  std::vector<double> seg(n - 1);
  for (size_t i = 0; i + 1 < n; ++i)
    seg[i] = std::atan2(pts_[i + 1].y() - pts_[i].y(), pts_[i + 1].x() - pts_[i].x());
  for (size_t i = 0; i < n; ++i) {
    double h;
    if (n == 2) {
      h = seg[0];
    } else if (i == 0) {  // extrapolate the turning of the first two segments back to the end point
      h = seg[0] - 0.5 * wrapAngle(seg[1] - seg[0]);
    } else if (i == n - 1) {
      h = seg[n - 2] + 0.5 * wrapAngle(seg[n - 2] - seg[n - 3]);
    } else {  // bisector of the adjacent segments: exact on sampled arcs
      h = seg[i - 1] + 0.5 * wrapAngle(seg[i] - seg[i - 1]);
    }
    out[i] = pts_[i] + leftNormal(h) * d;
  }
  return Polyline(std::move(out));
}

Polyline Polyline::reversed() const {
  std::vector<Vec2> r(pts_.rbegin(), pts_.rend());
  return Polyline(std::move(r));
}

size_t Polyline::segmentAt(double s) const {
  if (pts_.size() < 2) return 0;
  auto it = std::upper_bound(s_.begin(), s_.end(), s);
  size_t i = static_cast<size_t>(std::distance(s_.begin(), it));
  if (i == 0) return 0;
  return std::min(i - 1, pts_.size() - 2);
}

Vec2 Polyline::pointAt(double s) const {
  if (pts_.size() < 2) return pts_.empty() ? Vec2(0, 0) : pts_[0];
  s = std::clamp(s, 0.0, length());
  const size_t i = segmentAt(s);
  const double len = s_[i + 1] - s_[i];
  const double f = len > 0 ? (s - s_[i]) / len : 0.0;
  return pts_[i] + (pts_[i + 1] - pts_[i]) * f;
}

double Polyline::headingAt(double s) const {
  if (pts_.size() < 2) return 0;
  const size_t i = segmentAt(std::clamp(s, 0.0, length()));
  const Vec2 d = pts_[i + 1] - pts_[i];
  return std::atan2(d.y(), d.x());
}

double Polyline::curvatureAt(double s) const {
  const double w = 1.0;
  const double a = std::max(0.0, s - w), b = std::min(length(), s + w);
  if (b - a < 1e-6) return 0;
  return wrapAngle(headingAt(b) - headingAt(a)) / (b - a);
}

Polyline Polyline::sub(double s0, double s1) const {
  s0 = std::clamp(s0, 0.0, length());
  s1 = std::clamp(s1, 0.0, length());
  std::vector<Vec2> out;
  out.push_back(pointAt(s0));
  for (size_t i = 0; i < pts_.size(); ++i)
    if (s_[i] > s0 + 1e-6 && s_[i] < s1 - 1e-6) out.push_back(pts_[i]);
  out.push_back(pointAt(s1));
  return Polyline(std::move(out));
}

Polyline::Projection Polyline::projectSegment(const Vec2& q, size_t i) const {
  Projection pr;
  const Vec2 a = pts_[i], b = pts_[i + 1];
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double f = len2 > 0 ? (q - a).dot(ab) / len2 : 0.0;
  const double fc = std::clamp(f, 0.0, 1.0);
  const Vec2 c = a + ab * fc;
  const double len = std::sqrt(len2);
  pr.segment = i;
  pr.s = s_[i] + fc * len;
  pr.d = len > 0 ? cross2(ab / len, q - a) : 0.0;
  // Inside the segment's span the distance is lateral; past the ends it is radial.
  pr.distance = (q - c).norm();
  return pr;
}

Polyline::Projection Polyline::project(const Vec2& q) const {
  Projection best;
  for (size_t i = 0; i + 1 < pts_.size(); ++i) {
    Projection p = projectSegment(q, i);
    if (p.distance < best.distance) best = p;
  }
  return best;
}

Polyline::Projection Polyline::project(const Vec2& q, double s_hint, double window) const {
  if (pts_.size() < 2) return {};
  const size_t first = segmentAt(std::max(0.0, s_hint - window));
  const size_t last = segmentAt(std::min(length(), s_hint + window));
  Projection best;
  for (size_t i = first; i <= last; ++i) {
    Projection p = projectSegment(q, i);
    if (p.distance < best.distance) best = p;
  }
  return best;
}

bool pointInPolygon(const Polygon& poly, const Vec2& q) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 &a = poly[i], &b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < (b.x() - a.x()) * (q.y() - a.y()) / (b.y() - a.y()) + a.x())
      in = !in;
  }
  return in;
}

double polygonArea(const Polygon& poly) {
  double a = 0;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) a += cross2(poly[j], poly[i]);
  return 0.5 * a;
}

Polygon convexHull(std::vector<Vec2> p) {
  std::sort(p.begin(), p.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  Polygon h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross2(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross2(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

Polygon orientedRect(const Vec2& c, double yaw, double length, double width) {
  const Vec2 u = unitFromHeading(yaw) * (length / 2), v = leftNormal(yaw) * (width / 2);
  return {c - u - v, c + u - v, c + u + v, c - u + v};
}

Polygon bandPolygon(const Polyline& centre, double d_left, double d_right) {
  Polyline l = centre.offset(d_left), r = centre.offset(d_right);
  Polygon out(r.points().begin(), r.points().end());
  out.insert(out.end(), l.points().rbegin(), l.points().rend());
  return out;
}

bool segmentsIntersect(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
  const double d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

bool polygonsOverlap(const Polygon& a, const Polygon& b) {
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j)
      if (segmentsIntersect(a[i], a[(i + 1) % a.size()], b[j], b[(j + 1) % b.size()])) return true;
  return pointInPolygon(a, b[0]) || pointInPolygon(b, a[0]);
}

}  // namespace dt
