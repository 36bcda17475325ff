#include "world/towns/town_map.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/util/io.h"

namespace dt {

namespace {

constexpr int kShift = 3;  // sub-pixel bits for OpenCV drawing
constexpr double kSub = 1 << kShift;

struct Canvas {
  cv::Mat img;
  Vec2 lo;
  double ppm;
  int top;  // pixel rows reserved for the title
  cv::Point px(const Vec2& p) const {
    return {
        static_cast<int>(std::lround((p.x() - lo.x()) * ppm * kSub)),
        static_cast<int>(std::lround((top + (img.rows - top) - (p.y() - lo.y()) * ppm) * kSub))};
  }
  cv::Point ipx(const Vec2& p) const {
    auto q = px(p);
    return {q.x >> kShift, q.y >> kShift};
  }
  void fill(const Polygon& poly, const cv::Scalar& c) {
    std::vector<std::vector<cv::Point>> v(1);
    for (const auto& p : poly) v[0].push_back(px(p));
    cv::fillPoly(img, v, c, cv::LINE_AA, kShift);
  }
  void outline(const Polygon& poly, const cv::Scalar& c, int thick) {
    std::vector<std::vector<cv::Point>> v(1);
    for (const auto& p : poly) v[0].push_back(px(p));
    cv::polylines(img, v, true, c, thick, cv::LINE_AA, kShift);
  }
  void line(const Vec2& a, const Vec2& b, const cv::Scalar& c, int thick) {
    cv::line(img, px(a), px(b), c, thick, cv::LINE_AA, kShift);
  }
  void polyline(const Polyline& pl, const cv::Scalar& c, int thick) {
    std::vector<std::vector<cv::Point>> v(1);
    for (const auto& p : pl.points()) v[0].push_back(px(p));
    cv::polylines(img, v, false, c, thick, cv::LINE_AA, kShift);
  }
  void dashed(const Polyline& pl, const cv::Scalar& c, int thick, double on, double off) {
    for (double s = 0; s < pl.length(); s += on + off)
      polyline(pl.sub(s, std::min(s + on, pl.length())), c, thick);
  }
  void disc(const Vec2& p, double r_m, const cv::Scalar& c) {
    cv::circle(img, px(p), std::max(1, static_cast<int>(r_m * ppm * kSub)), c, cv::FILLED,
               cv::LINE_AA, kShift);
  }
};

// BGR colours.
const cv::Scalar kGround(178, 204, 186), kRoad(72, 72, 72), kSidewalk(196, 196, 196);
const cv::Scalar kWhite(245, 245, 245), kYellow(40, 200, 240), kTree(46, 120, 40);
const cv::Scalar kLamp(60, 220, 250), kPole(110, 110, 110), kStop(40, 40, 220);
const cv::Scalar kConnector(200, 150, 90);
const cv::Scalar kGroupColours[] = {{60, 200, 60}, {60, 60, 230}, {230, 120, 40}, {200, 60, 200}};

cv::Scalar buildingColour(double h) {
  // Low = warm sand, tall = deep blue-grey.
  const double t = std::clamp((h - 4.0) / 60.0, 0.0, 1.0);
  return {150 + 60 * t, 170 - 40 * t, 205 - 120 * t};
}

}  // namespace

void writeTownMap(const Town& town, const std::string& path, const MapOptions& opt) {
  Vec2 lo = town.minCorner(), hi = town.maxCorner();
  if (opt.region.size() == 4) {
    lo = Vec2(opt.region[0], opt.region[1]);
    hi = Vec2(opt.region[2], opt.region[3]);
  }
  const int title = 56;
  const int w = static_cast<int>((hi.x() - lo.x()) * opt.pixels_per_metre);
  const int h = static_cast<int>((hi.y() - lo.y()) * opt.pixels_per_metre) + title;
  Canvas cv_{cv::Mat(h, w, CV_8UC3, kGround), lo, opt.pixels_per_metre, title};
  Canvas& c = cv_;

  for (const auto& s : town.sidewalks()) c.fill(s.area, kSidewalk);
  for (const auto& s : town.sidewalkCorners()) c.fill(s.area, kSidewalk);
  for (const auto& l : town.lanes())
    if (!l.isConnector())
      c.fill(bandPolygon(l.centre, l.width / 2 + 0.05, -l.width / 2 - 0.05), kRoad);
  for (const auto& j : town.junctions()) c.fill(j.area, kRoad);
  for (const auto& l : town.lanes())
    if (l.isConnector()) c.fill(bandPolygon(l.centre, l.width / 2, -l.width / 2), kRoad);

  // Markings per road: centre line, lane dividers, edges.
  for (const auto& r : town.roads()) {
    const double hl = r.halfWidthLeft(), hr = r.halfWidthRight();
    if (!r.one_way()) {
      c.polyline(r.centre.offset(0.12), kYellow, 1);
      c.polyline(r.centre.offset(-0.12), kYellow, 1);
    } else {
      c.polyline(r.centre.offset(-0.15), kWhite, 1);
    }
    for (size_t i = 1; i < r.forward.size(); ++i)
      c.dashed(r.centre.offset(-r.lane_width * i), kWhite, 1, 3, 6);
    for (size_t i = 1; i < r.backward.size(); ++i)
      c.dashed(r.centre.offset(r.lane_width * i), kWhite, 1, 3, 6);
    c.polyline(r.centre.offset(-hr + 0.15), kWhite, 1);
    if (hl > 0) c.polyline(r.centre.offset(hl - 0.15), kWhite, 1);
  }
  if (opt.connectors)
    for (const auto& l : town.lanes())
      if (l.isConnector()) c.polyline(l.centre, kConnector, 1);

  // Crosswalks: zebra stripes parallel to the traffic.
  for (const auto& cw : town.crosswalks())
    for (const auto& stripe : cw.stripes()) c.fill(stripe, kWhite);
  for (const auto& l : town.lights()) c.line(l.stop_line_a, l.stop_line_b, kWhite, 2);
  for (const auto& s : town.stopSigns()) c.line(s.stop_line_a, s.stop_line_b, kWhite, 2);

  for (const auto& b : town.buildings()) {
    c.fill(b.footprint, buildingColour(b.height));
    c.outline(b.footprint, cv::Scalar(70, 70, 90), 1);
  }
  for (const auto& p : town.props()) {
    switch (p.kind) {
      case PropKind::Tree:
        c.disc(p.p, 1.6, kTree);
        break;
      case PropKind::StreetLight:
        c.disc(p.p, 0.6, kLamp);
        break;
      case PropKind::Pole:
        c.disc(p.p, 0.4, kPole);
        break;
      case PropKind::StopSign: {
        Polygon oct;
        for (int i = 0; i < 8; ++i)
          oct.push_back(p.p + unitFromHeading(kPi / 8 + i * kPi / 4) * 1.4);
        c.fill(oct, kStop);
        c.outline(oct, kWhite, 1);
        break;
      }
      case PropKind::TrafficLight: {
        const auto& head = town.lights()[static_cast<size_t>(p.ref)];
        c.disc(p.p, 1.3, cv::Scalar(20, 20, 20));
        c.disc(p.p, 0.9, kGroupColours[head.group % 4]);
        break;
      }
    }
  }

  // Title, legend and scale bar.
  cv::rectangle(c.img, cv::Rect(0, 0, w, title), cv::Scalar(245, 245, 245), cv::FILLED);
  const auto st = town.stats();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%s  (style %s, seed %llu)   %.1f km of road, %d lanes, %d junctions (%d "
                "signalised), %d roundabouts",
                town.name().c_str(), town.style().c_str(),
                static_cast<unsigned long long>(town.seed()), st.road_length_m / 1000, st.lanes,
                st.junctions, st.signalized_junctions, st.roundabouts);
  cv::putText(c.img, buf, {10, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(20, 20, 20), 1,
              cv::LINE_AA);
  int x = 10;
  auto legend = [&](const cv::Scalar& col, const char* text) {
    cv::rectangle(c.img, cv::Rect(x, 32, 14, 14), col, cv::FILLED);
    cv::putText(c.img, text, {x + 18, 44}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(20, 20, 20),
                1, cv::LINE_AA);
    x += 26 + 8 * static_cast<int>(std::char_traits<char>::length(text));
  };
  legend(kRoad, "road");
  legend(kSidewalk, "sidewalk");
  legend(buildingColour(8), "low building");
  legend(buildingColour(60), "tall building");
  legend(kTree, "tree");
  legend(kLamp, "street light");
  legend(kGroupColours[0], "signal group A");
  legend(kGroupColours[1], "group B");
  legend(kStop, "stop sign");
  legend(kConnector, "junction lanes");
  const int bar = static_cast<int>(50 * opt.pixels_per_metre);
  cv::rectangle(c.img, cv::Rect(w - bar - 20, h - 24, bar, 6), cv::Scalar(20, 20, 20), cv::FILLED);
  cv::putText(c.img, "50 m", {w - bar - 20, h - 30}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(20, 20, 20), 1, cv::LINE_AA);

  std::vector<uchar> png;
  if (!cv::imencode(".png", c.img, png)) throw std::runtime_error("could not encode map " + path);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace dt
