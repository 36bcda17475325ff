#include "world/bev.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/util/input_error.h"
#include "world/util/io.h"

namespace dt {

namespace {

constexpr int kShift = 3;  // sub-pixel bits for OpenCV drawing
constexpr double kSub = 1 << kShift;
constexpr int kPixels = kBevSize * kBevSize;
constexpr double kStopLineBack = 5.0;  // stop line this far before a lane's end (town_builder)
constexpr double kBandLength = 3.0;    // light band: this much lane before the stop line
constexpr double kStaticMargin = 2.0;  // metres of raster around the town's bounding box
// A 2 km x 2 km town is 10^8 pixels; beyond a few times that, something is wrong.
constexpr double kMaxStaticPixels = 1.0e9;

cv::Point subPixel(double col, double row) {
  return {static_cast<int>(std::lround(col * kSub)), static_cast<int>(std::lround(row * kSub))};
}

// Ego frame -> BEV image coordinates as (x = col, y = row), for drawing.
Vec2 bevPixel(const Vec2& ego_xy) {
  const BevPoint p = egoToBev(ego_xy);
  return {p.col, p.row};
}

Vec2 xyOf(const ActorState& a) { return {a.position[0], a.position[1]}; }

bool finiteActor(const ActorState& a) {
  return std::isfinite(a.position[0]) && std::isfinite(a.position[1]) && std::isfinite(a.yaw) &&
         std::isfinite(a.extent[0]) && std::isfinite(a.extent[1]);
}

// Roughly in the window (pixel coordinates within `margin` of it)?
bool nearWindow(const BevPoint& p, double margin) {
  return p.row > -margin && p.row < kBevSize - 1 + margin && p.col > -margin &&
         p.col < kBevSize - 1 + margin;
}

void checkEgo(const Pose2& ego) {
  if (!ego.p.allFinite() || !std::isfinite(ego.yaw))
    throw std::runtime_error("BEV: the ego pose is not finite");
}

// Fills the pixels whose CENTRES lie inside `poly` (image coordinates: x =
// column, y = row; non-zero winding, so self-overlapping lane bands on tight
// curves stay solid), calling paint(row, col0, col1) per run. OpenCV's
// fillPoly also paints every pixel its outline touches, which grows a car's
// footprint by about half a pixel all round (+20 % of its area at 0.2 m).
struct Crossing {
  int row;
  int dir;
  double x;
  bool operator<(const Crossing& o) const { return row != o.row ? row < o.row : x < o.x; }
};
template <typename Paint>
void fillCentres(const std::vector<Vec2>& poly, int rows, int cols, std::vector<Crossing>& xs,
                 Paint&& paint) {
  xs.clear();
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = poly[i];
    const Vec2& b = poly[(i + 1) % n];
    if (a.y() == b.y()) continue;
    // Half-open in y, so edges shared by neighbouring polygons tile without gaps.
    const double lo = std::max(0.0, std::ceil(std::min(a.y(), b.y())));
    const double hi = std::min(rows - 1.0, std::ceil(std::max(a.y(), b.y())) - 1);
    const double slope = (b.x() - a.x()) / (b.y() - a.y());
    const int dir = b.y() > a.y() ? 1 : -1;
    for (int r = static_cast<int>(lo); r <= static_cast<int>(hi) && lo <= hi; ++r)
      xs.push_back({r, dir, a.x() + (r - a.y()) * slope});
  }
  std::sort(xs.begin(), xs.end());
  int winding = 0;
  double start = 0;
  for (size_t k = 0; k < xs.size(); ++k) {
    if (k > 0 && xs[k].row != xs[k - 1].row) winding = 0;
    const int before = winding;
    winding += xs[k].dir;
    if (before == 0 && winding != 0) start = xs[k].x;
    if (before != 0 && winding == 0) {
      const double c0 = std::max(0.0, std::ceil(start));
      const double c1 = std::min(cols - 1.0, std::ceil(xs[k].x) - 1);
      if (c0 <= c1) paint(xs[k].row, static_cast<int>(c0), static_cast<int>(c1));
    }
  }
}

// An actor's footprint in BEV image coordinates: vehicles as their oriented
// box, walkers as a disc of their radius.
struct Footprint {
  std::vector<Vec2> poly;  // (col, row) corners; empty for discs
  double radius = 0;       // pixels, discs only
  double reach = 0;        // pixels from the centre that bound it
  BevPoint exact;          // the actor's centre
};
// False when the actor is not finite or cannot reach the window.
bool footprint(const ActorState& a, const Pose2& ego, Footprint& f) {
  if (!finiteActor(a)) return false;
  const Vec2 c = worldToEgo(ego, xyOf(a));
  f.exact = egoToBev(c);
  f.reach = std::hypot(a.extent[0], a.extent[1]) / kBevResolution + 2;
  if (!nearWindow(f.exact, f.reach)) return false;
  f.poly.clear();
  if (a.kind == ActorKind::Walker) {
    f.radius = std::max(a.extent[0], a.extent[1]) / kBevResolution;
    return true;
  }
  const double rel = a.yaw - ego.yaw;
  const Vec2 u = unitFromHeading(rel) * a.extent[0], v = leftNormal(rel) * a.extent[1];
  const Vec2 corners[4] = {c + u + v, c - u + v, c - u - v, c + u - v};
  for (const Vec2& k : corners) f.poly.push_back(bevPixel(k));
  return true;
}

// paint(row, col0, col1) over the footprint's pixels. A walker smaller than a
// pixel still gets the pixel it stands in.
template <typename Paint>
void fillFootprint(const Footprint& f, std::vector<Crossing>& xs, Paint&& paint) {
  if (!f.poly.empty()) return fillCentres(f.poly, kBevSize, kBevSize, xs, paint);
  const double r = f.radius, cr = f.exact.row, cc = f.exact.col;
  for (int row = std::max(0, static_cast<int>(std::ceil(cr - r)));
       row <= std::min(kBevSize - 1, static_cast<int>(std::floor(cr + r))); ++row) {
    const double dx = std::sqrt(std::max(0.0, r * r - (row - cr) * (row - cr)));
    const int c0 = std::max(0, static_cast<int>(std::ceil(cc - dx)));
    const int c1 = std::min(kBevSize - 1, static_cast<int>(std::floor(cc + dx)));
    if (c0 <= c1) paint(row, c0, c1);
  }
  const long nr = std::lround(cr), nc = std::lround(cc);
  if (nr >= 0 && nr < kBevSize && nc >= 0 && nc < kBevSize)
    paint(static_cast<int>(nr), static_cast<int>(nc), static_cast<int>(nc));
}

}  // namespace

const char* bevClassName(int cls) {
  static const char* names[kBevClasses] = {
      "background", "road",        "lane_marking", "vehicle",
      "pedestrian", "green_light", "yellow_light", "red_light_stop_sign"};
  if (cls < 0 || cls >= kBevClasses)
    throw std::runtime_error("no BEV class " + std::to_string(cls));
  return names[cls];
}

BevPoint egoToBev(const Vec2& e) {
  return {kBevEgoRow - e.x() / kBevResolution, kBevEgoCol - e.y() / kBevResolution};
}

Vec2 bevToEgo(double row, double col) {
  return {(kBevEgoRow - row) * kBevResolution, (kBevEgoCol - col) * kBevResolution};
}

Vec2 worldToEgo(const Pose2& ego, const Vec2& w) {
  const Vec2 d = w - ego.p;
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

Pose2 poseOf(const ActorState& a) { return {xyOf(a), a.yaw}; }

int BevLabel::count(int cls) const {
  int n = 0;
  for (uint8_t b : bits) n += (b >> cls) & 1;
  return n;
}

BevRenderer::BevRenderer(TownPtr town) : town_(std::move(town)) {
  if (!town_) throw std::runtime_error("BevRenderer: no town");
  rasteriseStatic();
  // Light bands: the lane's last 3 m before its stop line.
  for (const Lane& l : town_->lanes()) {
    const bool signal = l.signal_group != kNone && l.ends_at != kNone;
    if (!signal && !l.stop_sign) continue;
    const double s1 = l.length() - kStopLineBack, s0 = std::max(0.0, s1 - kBandLength);
    if (s1 <= 0) continue;
    LightBand b;
    b.poly = bandPolygon(l.centre.sub(s0, s1), l.width / 2, -l.width / 2);
    b.centre = l.centre.pointAt((s0 + s1) / 2);
    for (const Vec2& p : b.poly) b.radius = std::max(b.radius, (p - b.centre).norm());
    if (signal) {
      const auto& g =
          town_->junction(l.ends_at).signal_groups.at(static_cast<size_t>(l.signal_group));
      if (g.heads.empty()) continue;  // no head to read the state from
      b.head = g.heads.front();
    }
    bands_.push_back(std::move(b));
  }
}

void BevRenderer::rasteriseStatic() {
  const Town& t = *town_;
  origin_ = t.minCorner() - Vec2(kStaticMargin, kStaticMargin);
  const Vec2 span = t.maxCorner() + Vec2(kStaticMargin, kStaticMargin) - origin_;
  const double cols = std::ceil(span.x() / kBevResolution) + 1;
  const double rows = std::ceil(span.y() / kBevResolution) + 1;
  if (!(cols * rows <= kMaxStaticPixels))
    throw std::runtime_error("BevRenderer: town " + t.name() + " is too large to rasterise");
  cols_ = static_cast<int>(cols), rows_ = static_cast<int>(rows);
  static_bits_.assign(static_cast<size_t>(rows_) * static_cast<size_t>(cols_), 0);

  // World-aligned: pixel (r, c) centred at origin + (c, r) * resolution (no flip).
  auto px = [&](const Vec2& p) {
    return subPixel((p.x() - origin_.x()) / kBevResolution, (p.y() - origin_.y()) / kBevResolution);
  };
  std::vector<Crossing> xs;
  std::vector<Vec2> pts;
  auto fill = [&](const Polygon& poly, uint8_t v) {
    pts.clear();
    for (const auto& p : poly) pts.push_back((p - origin_) / kBevResolution);
    fillCentres(pts, rows_, cols_, xs, [&](int row, int c0, int c1) {
      uint8_t* line = &static_bits_[static_cast<size_t>(row) * static_cast<size_t>(cols_)];
      for (int c = c0; c <= c1; ++c) line[c] |= v;
    });
  };
  // Lines stay OpenCV's: 1 px wide and unbroken, however thin the paint.
  auto line = [&](cv::Mat& img, const Polyline& pl, uint8_t v) {
    std::vector<cv::Point> ipts;
    for (const auto& p : pl.points()) ipts.push_back(px(p));
    if (ipts.size() < 2) return;
    const cv::Point* data = ipts.data();
    const int n = static_cast<int>(ipts.size());
    cv::polylines(img, &data, &n, 1, false, cv::Scalar(v), 1, cv::LINE_8, kShift);
  };

  // Road as the town map paints it: lanes slightly widened so neighbours meet.
  cv::Mat road(rows_, cols_, CV_8U, static_bits_.data());
  const uint8_t kRoadBit = 1 << kBevRoad, kMarkBit = 1 << kBevLaneMarking;
  for (const auto& l : t.lanes()) {
    const double pad = l.isConnector() ? 0.0 : 0.05;
    fill(bandPolygon(l.centre, l.width / 2 + pad, -l.width / 2 - pad), kRoadBit);
  }
  for (const auto& j : t.junctions()) fill(j.area, kRoadBit);

  // Markings per road as world/towns/town_map.cpp draws them: the (double) centre
  // line, dashed dividers (3 m on, 6 m off), both edges.
  cv::Mat mark = cv::Mat::zeros(rows_, cols_, CV_8U);
  auto dashed = [&](const Polyline& pl) {
    for (double s = 0; s < pl.length(); s += 9.0)
      line(mark, pl.sub(s, std::min(s + 3.0, pl.length())), kMarkBit);
  };
  for (const auto& r : t.roads()) {
    const double hl = r.halfWidthLeft(), hr = r.halfWidthRight();
    if (!r.one_way()) {
      line(mark, r.centre.offset(0.12), kMarkBit);
      line(mark, r.centre.offset(-0.12), kMarkBit);
    } else {
      line(mark, r.centre.offset(-0.15), kMarkBit);
    }
    for (size_t i = 1; i < r.forward.size(); ++i) dashed(r.centre.offset(-r.lane_width * i));
    for (size_t i = 1; i < r.backward.size(); ++i) dashed(r.centre.offset(r.lane_width * i));
    line(mark, r.centre.offset(-hr + 0.15), kMarkBit);
    if (hl > 0) line(mark, r.centre.offset(hl - 0.15), kMarkBit);
  }
  cv::bitwise_or(road, mark, road);
}

BevLabel BevRenderer::label(const Snapshot& now, const Pose2& ego, int ego_id) const {
  checkEgo(ego);
  BevLabel out;
  out.bits.assign(kPixels, 0);
  cv::Mat dst(kBevSize, kBevSize, CV_8U, out.bits.data());

  // Static layers: inverse map from a BEV pixel (col u, row v) to the raster:
  // ego (x, y) = ((160 - v), (96 - u)) * res, world = ego.p + R(yaw) (x, y).
  const double c = std::cos(ego.yaw), s = std::sin(ego.yaw);
  const double tx = (ego.p.x() - origin_.x()) / kBevResolution + kBevEgoRow * c - kBevEgoCol * s;
  const double ty = (ego.p.y() - origin_.y()) / kBevResolution + kBevEgoRow * s + kBevEgoCol * c;
  // Only the raster around the window goes to OpenCV (it indexes sources
  // with shorts): the disc around the window's centre that holds its corners.
  const double mid_u = (kBevSize - 1) / 2.0, mid_v = mid_u, reach = kBevSize / std::sqrt(2.0) + 2;
  const double mx = s * mid_u - c * mid_v + tx, my = -c * mid_u - s * mid_v + ty;
  const int c0 = static_cast<int>(std::clamp(std::floor(mx - reach), 0.0, cols_ - 1.0));
  const int c1 = static_cast<int>(std::clamp(std::ceil(mx + reach), -1.0, cols_ - 1.0));
  const int r0 = static_cast<int>(std::clamp(std::floor(my - reach), 0.0, rows_ - 1.0));
  const int r1 = static_cast<int>(std::clamp(std::ceil(my + reach), -1.0, rows_ - 1.0));
  if (c0 <= c1 && r0 <= r1) {
    const cv::Mat all(rows_, cols_, CV_8U, const_cast<uint8_t*>(static_bits_.data()));
    const cv::Mat roi = all(cv::Rect(c0, r0, c1 - c0 + 1, r1 - r0 + 1));
    const cv::Matx23d m(s, -c, tx - c0, -c, -s, ty - r0);
    cv::warpAffine(roi, dst, m, dst.size(), cv::INTER_NEAREST | cv::WARP_INVERSE_MAP,
                   cv::BORDER_CONSTANT, cv::Scalar(0));
  }
  drawDynamic(now, ego, ego_id, out);
  for (auto& b : out.bits)
    if ((b & 0xFE) == 0) b = 1 << kBevBackground;
  return out;
}

void BevRenderer::drawDynamic(const Snapshot& now, const Pose2& ego, int ego_id,
                              BevLabel& out) const {
  std::vector<Crossing> xs;
  auto orBit = [&](uint8_t bit) {
    return [&out, bit](int row, int c0, int c1) {
      uint8_t* line = &out.bits[static_cast<size_t>(row * kBevSize)];
      for (int c = c0; c <= c1; ++c) line[c] |= bit;
    };
  };
  Footprint f;
  for (const auto& a : now.actors) {
    if (a.id == ego_id || (a.kind != ActorKind::Vehicle && a.kind != ActorKind::Walker) ||
        !footprint(a, ego, f))
      continue;
    fillFootprint(f, xs, orBit(1 << (a.kind == ActorKind::Vehicle ? kBevVehicle : kBevPedestrian)));
  }

  // Light bands, culled by the distance from the window's centre (12.7 m ahead).
  const Vec2 window_centre =
      ego.p + unitFromHeading(ego.yaw) * ((kBevEgoRow - (kBevSize - 1) / 2.0) * kBevResolution);
  const double half_diagonal = kBevSize * kBevResolution / std::sqrt(2.0);
  std::vector<Vec2> pts;
  for (const auto& b : bands_) {
    if ((b.centre - window_centre).norm() > b.radius + half_diagonal) continue;
    int cls = kBevRed;  // stop signs
    if (b.head != kNone) {
      // World::snapshot lists heads in order; other snapshots are searched.
      const auto hi = static_cast<size_t>(b.head);
      const LightHeadState* h =
          hi < now.lights.size() && now.lights[hi].head == b.head ? &now.lights[hi] : nullptr;
      for (size_t k = 0; !h && k < now.lights.size(); ++k)
        if (now.lights[k].head == b.head) h = &now.lights[k];
      if (!h) continue;  // a snapshot without lights: nothing to show
      cls = h->state == LightState::Green    ? kBevGreen
            : h->state == LightState::Yellow ? kBevYellow
                                             : kBevRed;
    }
    pts.clear();
    for (const Vec2& p : b.poly) pts.push_back(bevPixel(worldToEgo(ego, p)));
    fillCentres(pts, kBevSize, kBevSize, xs, orBit(static_cast<uint8_t>(1 << cls)));
  }
}

BevLabel BevRenderer::label(const Snapshot& now, const ActorState& ego) const {
  return label(now, poseOf(ego), ego.id);
}

BevInstances BevRenderer::instances(const Snapshot& now, const Snapshot* next, const Pose2& ego,
                                    int ego_id) const {
  checkEgo(ego);
  BevInstances out;
  out.id.assign(kPixels, 0);
  out.centre.assign(kPixels, 0.0f);
  out.offset.assign(2 * kPixels, 0.0f);
  out.flow.assign(2 * kPixels, 0.0f);

  std::vector<std::pair<int, const ActorState*>> later;
  if (next) {
    for (const auto& a : next->actors) later.emplace_back(a.id, &a);
    std::sort(later.begin(), later.end(),
              [](const auto& x, const auto& y) { return x.first < y.first; });
  }
  struct Inst {
    uint16_t value;
    Footprint f;
    float flow_row = 0, flow_col = 0;
  };
  std::vector<Inst> inst;
  for (const auto& a : now.actors) {
    if ((a.kind != ActorKind::Vehicle && a.kind != ActorKind::Walker) || a.id == ego_id) continue;
    if (a.id < 0 || a.id >= 0xFFFF) throw std::runtime_error("BEV: actor id out of range");
    Inst in{static_cast<uint16_t>(a.id + 1), {}};
    if (!footprint(a, ego, in.f)) continue;
    auto it = std::lower_bound(later.begin(), later.end(), std::make_pair(a.id, nullptr),
                               [](const auto& x, const auto& y) { return x.first < y.first; });
    if (it != later.end() && it->first == a.id && finiteActor(*it->second)) {
      const BevPoint p = egoToBev(worldToEgo(ego, xyOf(*it->second)));
      in.flow_row = static_cast<float>(p.row - in.f.exact.row);
      in.flow_col = static_cast<float>(p.col - in.f.exact.col);
    }
    inst.push_back(std::move(in));
  }
  // Higher ids over lower ones where footprints overlap, whatever the snapshot's order.
  std::sort(inst.begin(), inst.end(),
            [](const Inst& x, const Inst& y) { return x.value < y.value; });
  std::vector<Crossing> xs;
  for (const auto& in : inst)
    fillFootprint(in.f, xs, [&](int row, int c0, int c1) {
      std::fill(&out.id[static_cast<size_t>(row * kBevSize + c0)],
                &out.id[static_cast<size_t>(row * kBevSize + c1)] + 1, in.value);
    });

  // Heatmap over +-5 sigma (beyond it, below 4e-6), separable in rows and columns.
  const int reach = static_cast<int>(std::ceil(5 * kBevCentreSigma));
  const double k = 1.0 / (2 * kBevCentreSigma * kBevCentreSigma);
  std::vector<float> gr(2 * reach + 2), gc(2 * reach + 2);
  for (const auto& in : inst) {
    const double cr = in.f.exact.row, cc = in.f.exact.col;
    const int r0 = std::max(0, static_cast<int>(std::floor(cr)) - reach);
    const int r1 = std::min(kBevSize - 1, static_cast<int>(std::ceil(cr)) + reach);
    const int c0 = std::max(0, static_cast<int>(std::floor(cc)) - reach);
    const int c1 = std::min(kBevSize - 1, static_cast<int>(std::ceil(cc)) + reach);
    if (r1 >= r0 && c1 >= c0) {
      for (int r = r0; r <= r1; ++r)
        gr[r - r0] = static_cast<float>(std::exp(-k * (r - cr) * (r - cr)));
      for (int c = c0; c <= c1; ++c)
        gc[c - c0] = static_cast<float>(std::exp(-k * (c - cc) * (c - cc)));
      for (int r = r0; r <= r1; ++r) {
        float* row = &out.centre[static_cast<size_t>(r * kBevSize)];
        for (int c = c0; c <= c1; ++c) row[c] = std::max(row[c], gr[r - r0] * gc[c - c0]);
      }
    }
    const double e = in.f.reach;
    for (int r = std::max(0, int(cr - e)); r <= std::min(kBevSize - 1, int(cr + e)); ++r)
      for (int c = std::max(0, int(cc - e)); c <= std::min(kBevSize - 1, int(cc + e)); ++c) {
        const size_t i = static_cast<size_t>(r * kBevSize + c);
        if (out.id[i] != in.value) continue;
        out.offset[2 * i] = static_cast<float>(cr - r);
        out.offset[2 * i + 1] = static_cast<float>(cc - c);
        out.flow[2 * i] = in.flow_row;
        out.flow[2 * i + 1] = in.flow_col;
      }
  }
  return out;
}

BevInstances BevRenderer::instances(const Snapshot& now, const Snapshot* next,
                                    const ActorState& ego) const {
  return instances(now, next, poseOf(ego), ego.id);
}

BevFrame BevRenderer::frame(const Snapshot& now, const Snapshot* next, const Pose2& ego, int ego_id,
                            const std::vector<Vec2>& route) const {
  return {label(now, ego, ego_id), instances(now, next, ego, ego_id), renderRouteMap(route, ego)};
}

BevFrame BevRenderer::frame(const Snapshot& now, const Snapshot* next, const ActorState& ego,
                            const std::vector<Vec2>& route) const {
  return frame(now, next, poseOf(ego), ego.id, route);
}

std::vector<uint8_t> renderRouteMap(const std::vector<Vec2>& route, const Pose2& ego) {
  checkEgo(ego);
  std::vector<uint8_t> out(kRouteSize * kRouteSize, 0);
  cv::Mat img(kRouteSize, kRouteSize, CV_8U, out.data());
  const int thick = static_cast<int>(std::lround(kRouteWidth / kRouteResolution));
  auto toPx = [&](const Vec2& w) {
    const Vec2 e = worldToEgo(ego, w);
    return Vec2(kRouteEgoCol - e.y() / kRouteResolution, kRouteEgoRow - e.x() / kRouteResolution);
  };
  // Keep the segments whose box meets the window (plus the line's half width),
  // drawn as runs, so a long route costs a transform per point and little else.
  const double lo = -thick, hi = kRouteSize - 1 + thick;
  std::vector<cv::Point> run;
  auto flush = [&] {
    // A thick line has round caps, so a one-point route shows as a disc.
    if (run.size() == 1) run.push_back(run.front());
    const cv::Point* data = run.data();
    const int n = static_cast<int>(run.size());
    if (n > 1) cv::polylines(img, &data, &n, 1, false, cv::Scalar(255), thick, cv::LINE_8, kShift);
    run.clear();
  };
  Vec2 prev(0, 0);
  bool prev_in = false;
  for (size_t i = 0; i < route.size(); ++i) {
    if (!route[i].allFinite()) throw std::runtime_error("route map: a waypoint is not finite");
    const Vec2 p = toPx(route[i]);
    if (route.size() == 1) prev = p;  // a point: a segment of length 0
    if (i > 0 || route.size() == 1) {
      const bool meets = std::max(prev.x(), p.x()) > lo && std::min(prev.x(), p.x()) < hi &&
                         std::max(prev.y(), p.y()) > lo && std::min(prev.y(), p.y()) < hi;
      if (meets) {
        if (!prev_in) run.push_back(subPixel(prev.x(), prev.y()));
        run.push_back(subPixel(p.x(), p.y()));
      } else {
        flush();
      }
      prev_in = meets;
    }
    prev = p;
  }
  flush();
  return out;
}

std::vector<Vec2> routeFromLanes(const Town& town, const std::vector<LaneId>& lanes) {
  std::vector<Vec2> pts;
  for (LaneId id : lanes) {
    if (id < 0 || static_cast<size_t>(id) >= town.lanes().size())
      throw InputError("route: town " + town.name() + " has no lane " + std::to_string(id));
    for (const Vec2& p : town.lane(id).centre.points())
      if (pts.empty() || (pts.back() - p).norm() > 1e-6) pts.push_back(p);
  }
  return pts;
}

}  // namespace dt
