#include "world/town.h"

#include <algorithm>
#include <functional>
#include <opencv2/imgproc.hpp>

namespace dt {

const char* markingName(Marking m) {
  switch (m) {
    case Marking::None:
      return "none";
    case Marking::Solid:
      return "solid";
    case Marking::Dashed:
      return "dashed";
    case Marking::DoubleSolid:
      return "double_solid";
  }
  return "?";
}

const char* turnName(Turn t) {
  switch (t) {
    case Turn::None:
      return "none";
    case Turn::Straight:
      return "straight";
    case Turn::Left:
      return "left";
    case Turn::Right:
      return "right";
  }
  return "?";
}

const char* propKindName(PropKind k) {
  switch (k) {
    case PropKind::Tree:
      return "tree";
    case PropKind::StreetLight:
      return "street_light";
    case PropKind::Pole:
      return "pole";
    case PropKind::TrafficLight:
      return "traffic_light";
    case PropKind::StopSign:
      return "stop_sign";
  }
  return "?";
}

std::vector<Polygon> Crosswalk::stripes() const {
  std::vector<Polygon> out;
  const Vec2 ab = b - a;
  const double len = ab.norm();
  if (len < 1e-6) return out;
  const Vec2 u = ab / len, n(-u.y(), u.x());
  for (double t = 0.4; t < len - 0.3; t += 1.0) {
    const Vec2 p = a + u * t;
    out.push_back({p - n * 1.6, p - n * 1.6 + u * 0.5, p + n * 1.6 + u * 0.5, p + n * 1.6});
  }
  return out;
}

static void extend(Vec2& lo, Vec2& hi, const Vec2& p) {
  lo = lo.cwiseMin(p);
  hi = hi.cwiseMax(p);
}

void Town::buildIndex() {
  min_ = Vec2(1e18, 1e18);
  max_ = Vec2(-1e18, -1e18);
  for (const auto& l : lanes_)
    for (const auto& p : l.centre.points()) extend(min_, max_, p);
  for (const auto& s : sidewalks_)
    for (const auto& p : s.area) extend(min_, max_, p);
  for (const auto& b : buildings_)
    for (const auto& p : b.footprint) extend(min_, max_, p);
  for (const auto& p : props_) extend(min_, max_, p.p);
  min_ -= Vec2(10, 10);
  max_ += Vec2(10, 10);
  nx_ = static_cast<int>(std::ceil((max_.x() - min_.x()) / cell_));
  ny_ = static_cast<int>(std::ceil((max_.y() - min_.y()) / cell_));
  grid_.assign(static_cast<size_t>(nx_) * ny_, Cell{});

  auto cellIndex = [&](int ix, int iy) { return static_cast<size_t>(iy) * nx_ + ix; };
  auto forBox = [&](Vec2 lo, Vec2 hi, const std::function<void(Cell&)>& f) {
    const int x0 = std::max(0, static_cast<int>((lo.x() - min_.x()) / cell_));
    const int y0 = std::max(0, static_cast<int>((lo.y() - min_.y()) / cell_));
    const int x1 = std::min(nx_ - 1, static_cast<int>((hi.x() - min_.x()) / cell_));
    const int y1 = std::min(ny_ - 1, static_cast<int>((hi.y() - min_.y()) / cell_));
    for (int iy = y0; iy <= y1; ++iy)
      for (int ix = x0; ix <= x1; ++ix) f(grid_[cellIndex(ix, iy)]);
  };
  auto polyBox = [&](const Polygon& poly, const std::function<void(Cell&)>& f) {
    Vec2 lo(1e18, 1e18), hi(-1e18, -1e18);
    for (const auto& p : poly) extend(lo, hi, p);
    forBox(lo, hi, f);
  };
  for (const auto& l : lanes_) {
    const auto& pts = l.centre.points();
    const double m = l.width / 2;
    for (size_t i = 0; i + 1 < pts.size(); ++i) {
      Vec2 lo = pts[i].cwiseMin(pts[i + 1]) - Vec2(m, m);
      Vec2 hi = pts[i].cwiseMax(pts[i + 1]) + Vec2(m, m);
      forBox(lo, hi,
             [&](Cell& c) { c.lane_segments.emplace_back(l.id, static_cast<uint32_t>(i)); });
    }
  }
  for (size_t i = 0; i < junctions_.size(); ++i)
    polyBox(junctions_[i].area, [&](Cell& c) { c.junctions.push_back(static_cast<int>(i)); });
  for (size_t i = 0; i < sidewalks_.size(); ++i)
    polyBox(sidewalks_[i].area, [&](Cell& c) { c.sidewalks.push_back(static_cast<int>(i)); });
  for (size_t i = 0; i < corners_.size(); ++i)
    polyBox(corners_[i].area, [&](Cell& c) { c.corners.push_back(static_cast<int>(i)); });
  for (size_t i = 0; i < buildings_.size(); ++i)
    polyBox(buildings_[i].footprint, [&](Cell& c) { c.buildings.push_back(static_cast<int>(i)); });
  buildSurface();
}

void Town::buildSurface() {
  sx_ = static_cast<int>(std::ceil((max_.x() - min_.x()) / kSurfaceRes));
  sy_ = static_cast<int>(std::ceil((max_.y() - min_.y()) / kSurfaceRes));
  cv::Mat m = cv::Mat::zeros(sy_, sx_, CV_8U);
  auto fill = [&](const Polygon& poly) {
    std::vector<std::vector<cv::Point>> v(1);
    for (const auto& p : poly)
      v[0].emplace_back(static_cast<int>(std::lround((p.x() - min_.x()) / kSurfaceRes * 16)),
                        static_cast<int>(std::lround((p.y() - min_.y()) / kSurfaceRes * 16)));
    cv::fillPoly(m, v, cv::Scalar(1), cv::LINE_8, 4);
  };
  for (const auto& s : sidewalks_) fill(s.area);
  for (const auto& c : corners_) fill(c.area);
  surface_.assign(m.datastart, m.dataend);
}

double Town::groundHeight(const Vec2& q) const {
  const int ix = static_cast<int>((q.x() - min_.x()) / kSurfaceRes);
  const int iy = static_cast<int>((q.y() - min_.y()) / kSurfaceRes);
  if (ix < 0 || iy < 0 || ix >= sx_ || iy >= sy_) return 0.0;
  return surface_[static_cast<size_t>(iy) * sx_ + ix] ? kKerbHeight : 0.0;
}

const Town::Cell* Town::cellAt(const Vec2& q) const {
  const int ix = static_cast<int>(std::floor((q.x() - min_.x()) / cell_));
  const int iy = static_cast<int>(std::floor((q.y() - min_.y()) / cell_));
  if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return nullptr;
  return &grid_[static_cast<size_t>(iy) * nx_ + ix];
}

template <typename F>
void Town::forCellsAround(const Vec2& q, double radius, F&& f) const {
  const int x0 = std::max(0, static_cast<int>(std::floor((q.x() - radius - min_.x()) / cell_)));
  const int y0 = std::max(0, static_cast<int>(std::floor((q.y() - radius - min_.y()) / cell_)));
  const int x1 =
      std::min(nx_ - 1, static_cast<int>(std::floor((q.x() + radius - min_.x()) / cell_)));
  const int y1 =
      std::min(ny_ - 1, static_cast<int>(std::floor((q.y() + radius - min_.y()) / cell_)));
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) f(grid_[static_cast<size_t>(iy) * nx_ + ix]);
}

LaneFrame Town::laneFrame(LaneId id, const Vec2& q) const {
  const Lane& l = lane(id);
  auto p = l.centre.project(q);
  return {id, p.s, p.d, p.distance, l.centre.headingAt(p.s)};
}

LaneFrame Town::nearestLane(const Vec2& q, std::optional<double> heading,
                            double max_distance) const {
  LaneFrame best;
  auto consider = [&](LaneId id, uint32_t seg) {
    const Lane& l = lanes_[static_cast<size_t>(id)];
    auto p = l.centre.projectSegment(q, seg);
    if (p.distance >= best.distance || p.distance > max_distance) return;
    const double h = l.centre.headingAt(p.s);
    if (heading && std::abs(wrapAngle(h - *heading)) > kPi / 2) return;
    // Prefer road lanes over connectors overlapping them at equal distance.
    best = {id, p.s, p.d, p.distance, h};
  };
  // Search rings of growing radius until something is found or max_distance passed.
  for (double r = cell_;; r *= 2) {
    forCellsAround(q, r, [&](const Cell& c) {
      for (auto [id, seg] : c.lane_segments) consider(id, seg);
    });
    if (best.lane != kNone && best.distance <= r) break;
    if (r >= max_distance) break;
  }
  return best;
}

bool Town::isDrivable(const Vec2& q) const {
  const Cell* c = cellAt(q);
  if (!c) return false;
  for (int j : c->junctions)
    if (pointInPolygon(junctions_[static_cast<size_t>(j)].area, q)) return true;
  for (auto [id, seg] : c->lane_segments) {
    const Lane& l = lanes_[static_cast<size_t>(id)];
    auto p = l.centre.projectSegment(q, seg);
    if (p.distance <= l.width / 2 + 1e-6) return true;
  }
  return false;
}

bool Town::isOnSidewalk(const Vec2& q) const {
  const Cell* c = cellAt(q);
  if (!c) return false;
  for (int i : c->sidewalks)
    if (pointInPolygon(sidewalks_[static_cast<size_t>(i)].area, q)) return true;
  for (int i : c->corners)
    if (pointInPolygon(corners_[static_cast<size_t>(i)].area, q)) return true;
  return false;
}

bool Town::insideBuilding(const Vec2& q) const {
  const Cell* c = cellAt(q);
  if (!c) return false;
  for (int i : c->buildings)
    if (pointInPolygon(buildings_[static_cast<size_t>(i)].footprint, q)) return true;
  return false;
}

namespace {

// The lanes one step from lane i: successors and the lane changes allowed
// (reverse: predecessors and the lanes allowed to change into i).
std::vector<LaneId> laneNeighbours(const std::vector<Lane>& lanes, size_t i, bool reverse) {
  const Lane& l = lanes[i];
  std::vector<LaneId> out = reverse ? l.predecessors : l.successors;
  if (l.left != kNone &&
      (reverse ? lanes[static_cast<size_t>(l.left)].may_change_right : l.may_change_left))
    out.push_back(l.left);
  if (l.right != kNone &&
      (reverse ? lanes[static_cast<size_t>(l.right)].may_change_left : l.may_change_right))
    out.push_back(l.right);
  return out;
}

}  // namespace

std::vector<char> largestStronglyConnected(const std::vector<Lane>& lanes) {
  // Kosaraju: finishing order on the graph, then components on its reverse.
  const size_t n = lanes.size();
  auto next = [&](size_t i, bool reverse) { return laneNeighbours(lanes, i, reverse); };
  std::vector<char> seen(n, 0);
  std::vector<size_t> order;
  for (size_t r = 0; r < n; ++r) {
    if (seen[r]) continue;
    std::vector<std::pair<size_t, size_t>> stack{{r, 0}};  // lane, next child
    seen[r] = 1;
    while (!stack.empty()) {
      auto& [v, k] = stack.back();
      const auto out = next(v, false);
      if (k < out.size()) {
        const auto m = static_cast<size_t>(out[k++]);
        if (!seen[m]) {
          seen[m] = 1;
          stack.push_back({m, 0});
        }
      } else {
        order.push_back(v);
        stack.pop_back();
      }
    }
  }
  std::vector<int> comp(n, -1);
  std::vector<size_t> size;
  for (auto it = order.rbegin(); it != order.rend(); ++it) {
    if (comp[*it] >= 0) continue;
    const int c = static_cast<int>(size.size());
    size.push_back(0);
    std::vector<size_t> stack{*it};
    comp[*it] = c;
    while (!stack.empty()) {
      const size_t v = stack.back();
      stack.pop_back();
      ++size[static_cast<size_t>(c)];
      for (LaneId m : next(v, true))
        if (comp[static_cast<size_t>(m)] < 0) {
          comp[static_cast<size_t>(m)] = c;
          stack.push_back(static_cast<size_t>(m));
        }
    }
  }
  std::vector<char> mask(n, 0);
  if (size.empty()) return mask;
  const int best = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
  for (size_t i = 0; i < n; ++i) mask[i] = comp[i] == best;
  return mask;
}

bool Town::stronglyConnected() const {
  const size_t n = lanes_.size();
  if (n == 0) return false;
  auto reach = [&](bool reverse) {
    std::vector<char> seen(n, 0);
    std::vector<LaneId> stack{0};
    seen[0] = 1;
    size_t count = 1;
    while (!stack.empty()) {
      const auto v = static_cast<size_t>(stack.back());
      stack.pop_back();
      for (LaneId m : laneNeighbours(lanes_, v, reverse))
        if (!seen[static_cast<size_t>(m)]) {
          seen[static_cast<size_t>(m)] = 1;
          ++count;
          stack.push_back(m);
        }
    }
    return count == n;
  };
  return reach(false) && reach(true);
}

TownStats Town::stats() const {
  TownStats s;
  for (const auto& r : roads_) s.road_length_m += r.centre.length();
  s.lanes = static_cast<int>(lanes_.size());
  for (const auto& l : lanes_)
    if (!l.isConnector()) s.lane_length_m += l.length();
  for (const auto& j : junctions_) {
    if (j.bend) continue;
    if (j.roundabout) continue;
    if (j.roads.size() < 2) continue;  // a dead end (imported maps)
    ++s.junctions;
    if (j.signalized()) ++s.signalized_junctions;
  }
  // A roundabout is a ring of junction nodes; the generator counts rings.
  s.roundabouts = roundabouts_;
  s.crosswalks = static_cast<int>(crosswalks_.size());
  s.buildings = static_cast<int>(buildings_.size());
  s.spawn_points = static_cast<int>(vehicle_spawns_.size() + walker_spawns_.size());
  s.strongly_connected = stronglyConnected();
  return s;
}

}  // namespace dt
