// The TownBuilder's scenery: an occupancy raster of everything to keep clear,
// buildings along the roads, props (lights, signs, street lights, trees,
// poles) and the spawn points of vehicles and walkers.
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "world/towns/town_builder_impl.h"

namespace dt {

std::vector<cv::Point> TownBuilder::toPixels(const Polygon& poly) const {
  std::vector<cv::Point> pts;
  for (const auto& p : poly)
    pts.emplace_back(static_cast<int>(std::lround((p.x() - origin_.x()) / kRes)),
                     static_cast<int>(std::lround((p.y() - origin_.y()) / kRes)));
  return pts;
}

void TownBuilder::reserve(const Polygon& poly) {
  std::vector<std::vector<cv::Point>> v{toPixels(poly)};
  cv::fillPoly(reserved_, v, cv::Scalar(255));
}

bool TownBuilder::isFree(const Polygon& poly) const {
  auto pts = toPixels(poly);
  cv::Rect box = cv::boundingRect(pts) & cv::Rect(0, 0, reserved_.cols, reserved_.rows);
  if (box.area() == 0) return false;
  cv::Mat mask = cv::Mat::zeros(box.size(), CV_8U);
  for (auto& p : pts) p -= box.tl();
  std::vector<std::vector<cv::Point>> v{pts};
  cv::fillPoly(mask, v, cv::Scalar(255));
  cv::Mat overlap;
  cv::bitwise_and(mask, reserved_(box), overlap);
  // The footprint must lie wholly inside the raster, too.
  return cv::countNonZero(overlap) == 0 && cv::countNonZero(mask) > 0 &&
         box.area() == cv::boundingRect(toPixels(poly)).area();
}

void TownBuilder::rasteriseReserved() {
  lo_ = Vec2(1e18, 1e18);
  hi_ = Vec2(-1e18, -1e18);
  for (const auto& n : g_.nodes) {
    lo_ = lo_.cwiseMin(n.p);
    hi_ = hi_.cwiseMax(n.p);
  }
  const double margin = 45;
  lo_ -= Vec2(margin, margin);
  hi_ += Vec2(margin, margin);
  origin_ = lo_;
  reserved_ = cv::Mat::zeros(static_cast<int>((hi_.y() - lo_.y()) / kRes) + 1,
                             static_cast<int>((hi_.x() - lo_.x()) / kRes) + 1, CV_8U);
  for (const Road& r : t_.roads_) {
    const auto& ed = g_.edges[r.id];
    const double l = r.halfWidthLeft() + (ed.sidewalk_left ? r.sidewalk_width : 0) + 1.0;
    const double rr = r.halfWidthRight() + (ed.sidewalk_right ? r.sidewalk_width : 0) + 1.0;
    reserve(bandPolygon(r.centre, l, -rr));
  }
  for (const Junction& j : t_.junctions_) {
    // The junction box grown a little, so corners stay clear.
    Polygon grown;
    for (const auto& p : j.area)
      grown.push_back(j.centre + (p - j.centre) * 1.25 + (p - j.centre).normalized() * 2.0);
    reserve(grown);
  }
  for (const auto& c : t_.corners_) reserve(c.area);
  for (const auto& [c, R] : island_centres_) {
    Polygon disc;
    for (int i = 0; i < 24; ++i) disc.push_back(c + unitFromHeading(2 * kPi * i / 24) * (R + 1));
    reserve(disc);
  }
}

void TownBuilder::placeBuildings() {
  if (g_.scenery) {
    for (const Building& b : g_.buildings) {
      reserve(b.footprint);
      t_.buildings_.push_back(b);
    }
    return;
  }
  for (const Sidewalk& s : t_.sidewalks_) {
    const Road& r = t_.roads_[s.road];
    const double hw = (s.side > 0 ? r.halfWidthLeft() : r.halfWidthRight()) + r.sidewalk_width;
    const Polyline edge = r.centre.offset(s.side * hw);
    double pos = uni(1, 5);
    while (pos < edge.length() - 4) {
      const double w = uni(p_.building_width_min, p_.building_width_max);
      const double dpt = uni(p_.building_depth_min, p_.building_depth_max);
      const double setback = uni(1.0, 3.0);
      if (uni(0, 1) < p_.building_gap_probability) {
        pos += uni(8, 20);
        continue;
      }
      const double sm = pos + w / 2;
      if (sm > edge.length()) break;
      const double yaw = edge.headingAt(sm);
      const Vec2 out = leftNormal(yaw) * static_cast<double>(s.side);
      const Vec2 c = edge.pointAt(sm) + out * (setback + dpt / 2);
      Polygon fp = orientedRect(c, yaw, w, dpt);
      if (isFree(orientedRect(c, yaw, w + 1.0, dpt + 1.0))) {
        Building b;
        b.footprint = fp;
        b.centre = c;
        b.yaw = yaw;
        b.length = w;
        b.width = dpt;
        b.height = uni(p_.building_height_min, p_.building_height_max);
        b.colour = static_cast<int>(rng_() % 8);
        reserve(orientedRect(c, yaw, w + 1.0, dpt + 1.0));
        t_.buildings_.push_back(std::move(b));
        pos += w + uni(1.0, 4.0);
      } else {
        pos += 2.0;
      }
    }
  }
}

void TownBuilder::addProp(PropKind k, const Vec2& p, double yaw, double height, double radius,
                          int ref, double scale) {
  Prop pr;
  pr.scale = scale;
  pr.kind = k;
  pr.p = p;
  pr.yaw = yaw;
  pr.height = height;
  pr.radius = radius;
  pr.ref = ref;
  t_.props_.push_back(pr);
}

bool TownBuilder::nearCrosswalkOrEnd(const Road& r, double s) const {
  return s < 9 || s > r.centre.length() - 9;
}

void TownBuilder::placeProps() {
  for (size_t i = 0; i < t_.lights_.size(); ++i) {
    const TrafficLightHead& h = t_.lights_[i];
    addProp(PropKind::TrafficLight, h.p, h.yaw, 5.5, 0.15, static_cast<int>(i));
    if (h.has_far)
      addProp(PropKind::TrafficLight, h.far_p, h.yaw, 5.5, 0.15, static_cast<int>(i),
              kFarHeadScale);
  }
  for (const auto& s : t_.stop_signs_) addProp(PropKind::StopSign, s.p, s.yaw, 2.3, 0.05);
  if (g_.scenery) {
    t_.props_.insert(t_.props_.end(), g_.props.begin(), g_.props.end());
    return;
  }
  for (const Sidewalk& s : t_.sidewalks_) {
    const Road& r = t_.roads_[s.road];
    const double hw = s.side > 0 ? r.halfWidthLeft() : r.halfWidthRight();
    if (p_.street_light_spacing > 0) {
      const Polyline kerb = r.centre.offset(s.side * (hw + 0.5));
      for (double pos = uni(4, 12); pos < kerb.length(); pos += p_.street_light_spacing)
        if (!nearCrosswalkOrEnd(r, pos))
          addProp(PropKind::StreetLight, kerb.pointAt(pos), kerb.headingAt(pos) + s.side * kPi / 2,
                  7.5, 0.12);
    }
    if (p_.tree_spacing > 0) {
      const Polyline line = r.centre.offset(s.side * (hw + r.sidewalk_width - 0.7));
      for (double pos = uni(2, p_.tree_spacing); pos < line.length();
           pos += p_.tree_spacing * uni(0.7, 1.3))
        if (!nearCrosswalkOrEnd(r, pos))
          addProp(PropKind::Tree, line.pointAt(pos), 0, uni(4, 9), 0.25);
    }
  }
  for (const auto& c : t_.corners_) {
    // A sign pole in the middle of the pavement, half way between kerb and back edge.
    if (std::abs(polygonArea(c.area)) <= 6) continue;
    Vec2 m;
    if (c.kerb.empty()) {
      m = (c.area[0] + c.area[3]) * 0.25 + (c.area[1] + c.area[2]) * 0.25;
    } else {
      const double sm = c.kerb.length() / 2;
      m = c.kerb.pointAt(sm) - leftNormal(c.kerb.headingAt(sm)) * 1.2;
    }
    addProp(PropKind::Pole, m, 0, 3.0, 0.08);
  }
  // Parks: trees on open ground, and on roundabout islands.
  for (const auto& [c, R] : island_centres_) addProp(PropKind::Tree, c, 0, 9, 0.4);
  int placed = 0;
  for (int tries = 0; tries < p_.park_trees * 30 && placed < p_.park_trees; ++tries) {
    // Separate statements (a call's arguments are unsequenced): y first, as GCC drew it.
    const double qy = uni(lo_.y() + 5, hi_.y() - 5), qx = uni(lo_.x() + 5, hi_.x() - 5);
    const Vec2 q(qx, qy);
    Polygon box = orientedRect(q, 0, 4.0, 4.0);
    if (!isFree(box)) continue;
    reserve(box);
    addProp(PropKind::Tree, q, 0, uni(5, 11), 0.3);
    ++placed;
  }
}

void TownBuilder::makeSpawns() {
  std::vector<char> usable(t_.lanes_.size(), 1);
  if (p_.spawns_in_largest_part) {
    const std::vector<char> part = largestStronglyConnected(t_.lanes_);
    if (2 * static_cast<size_t>(std::count(part.begin(), part.end(), 1)) >= part.size())
      usable = part;
  }
  for (const Lane& l : t_.lanes_) {
    if (l.isConnector() || !usable[static_cast<size_t>(l.id)]) continue;
    for (double s = 8; s < l.length() - 12; s += 15) {
      SpawnPoint sp;
      sp.pose = l.centre.poseAt(s);
      sp.lane = l.id;
      sp.s = s;
      t_.vehicle_spawns_.push_back(sp);
    }
  }
  for (size_t i = 0; i < t_.sidewalks_.size(); ++i) {
    const auto& path = t_.sidewalks_[i].path;
    for (double s = 3; s < path.length() - 3; s += 10) {
      SpawnPoint sp;
      sp.pose = path.poseAt(s);
      sp.sidewalk = static_cast<int>(i);
      sp.s = s;
      t_.walker_spawns_.push_back(sp);
    }
  }
}

}  // namespace dt
