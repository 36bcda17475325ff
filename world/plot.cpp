#include "world/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/io.h"

namespace dt {

namespace {

constexpr int kW = 480, kH = 320;
constexpr int kLeft = 62, kRight = 14, kTop = 30, kBottom = 44;

const cv::Scalar kPalette[] = {{180, 119, 31},  {14, 127, 255}, {44, 160, 44},   {40, 39, 214},
                               {189, 103, 148}, {75, 86, 140},  {194, 119, 227}, {127, 127, 127}};

// A tick label with as many decimals as the spacing of the ticks needs
// (ticks 0.5 apart print 12.5, not 13).
std::string tick(double v, double step) {
  char buf[32];
  step = std::abs(step);
  if (step > 0 && std::abs(v) < step * 1e-6) v = 0;
  const double a = std::abs(v);
  if (a >= 1e5 || (a != 0 && step > 0 && step < 1e-3)) {
    std::snprintf(buf, sizeof buf, "%.1e", v);
  } else {
    const int decimals =
        step > 0 ? std::clamp(static_cast<int>(std::ceil(-std::log10(step))), 0, 6) : 2;
    if (a < 0.5 * std::pow(10.0, -decimals)) v = 0;  // no "-0.0"
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  }
  return buf;
}

void text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.4,
          cv::Scalar colour = {40, 40, 40}) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

struct Axis {
  double lo, hi;
  double at(double v, int a, int b) const {  // value -> pixel between a and b
    return a + (v - lo) / (hi - lo) * (b - a);
  }
};

Axis niceAxis(double lo, double hi) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, 1};
  if (hi - lo < 1e-12) {
    const double pad = std::max(std::abs(lo) * 0.1, 1e-6);
    return {lo - pad, hi + pad};
  }
  const double pad = (hi - lo) * 0.05;
  return {lo - pad, hi + pad};
}

void frame(cv::Mat& img, const PlotPanel& p, const Axis& ya, bool y_log) {
  const int x0 = kLeft, x1 = kW - kRight, y0 = kTop, y1 = kH - kBottom;
  cv::rectangle(img, {x0, y0}, {x1, y1}, {90, 90, 90}, 1);
  // The y label sits above the axis at the left; the title starts after it.
  int base = 0;
  const int ylabel_w = cv::getTextSize(p.ylabel, cv::FONT_HERSHEY_SIMPLEX, 0.4, 1, &base).width;
  text(img, p.title, {std::max(x0, 4 + ylabel_w + 16), 20}, 0.5, {0, 0, 0});
  text(img, p.xlabel, {x0 + (x1 - x0) / 2 - 4 * static_cast<int>(p.xlabel.size()), kH - 8});
  text(img, p.ylabel, {4, y0 - 8});
  for (int i = 0; i <= 4; ++i) {
    const double v = ya.lo + (ya.hi - ya.lo) * i / 4.0;
    const int y = static_cast<int>(std::lround(ya.at(v, y1, y0)));
    cv::line(img, {x0 - 3, y}, {x0, y}, {90, 90, 90});
    const double step = (ya.hi - ya.lo) / 4.0;
    text(img, y_log ? "1e" + tick(v, step) : tick(v, step), {2, y + 4}, 0.35);
  }
}

cv::Mat linesPanel(const PlotPanel& p) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  double xl = 1e300, xh = -1e300, yl = 1e300, yh = -1e300;
  auto yv = [&](double y) { return p.log_y ? std::log10(y) : y; };
  for (const auto& s : p.series) {
    if (s.x.size() != s.y.size())
      throw std::invalid_argument("plot '" + p.title + "': series '" + s.name +
                                  "' has x and y of different sizes");
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (p.log_y && s.y[i] <= 0)) continue;
      xl = std::min(xl, s.x[i]), xh = std::max(xh, s.x[i]);
      yl = std::min(yl, yv(s.y[i])), yh = std::max(yh, yv(s.y[i]));
    }
  }
  const Axis xa = niceAxis(xl, xh), ya = niceAxis(yl, yh);
  frame(img, p, ya, p.log_y);
  const int x0 = kLeft, x1 = kW - kRight, y0 = kTop, y1 = kH - kBottom;
  for (int i = 0; i <= 4; ++i) {
    const double v = xa.lo + (xa.hi - xa.lo) * i / 4.0;
    const int x = static_cast<int>(std::lround(xa.at(v, x0, x1)));
    cv::line(img, {x, y1}, {x, y1 + 3}, {90, 90, 90});
    text(img, tick(v, (xa.hi - xa.lo) / 4.0), {x - 10, y1 + 15}, 0.35);
  }
  for (size_t k = 0; k < p.series.size(); ++k) {
    const auto& s = p.series[k];
    const cv::Scalar c = kPalette[k % 8];
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.x.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (p.log_y && s.y[i] <= 0)) continue;
      pts.emplace_back(static_cast<int>(std::lround(xa.at(s.x[i], x0, x1))),
                       static_cast<int>(std::lround(ya.at(yv(s.y[i]), y1, y0))));
    }
    if (pts.size() == 1) cv::circle(img, pts[0], 3, c, cv::FILLED, cv::LINE_AA);
    if (pts.size() > 1) cv::polylines(img, pts, false, c, 1, cv::LINE_AA);
    if (p.series.size() > 1) {
      const int ly = y0 + 14 + 14 * static_cast<int>(k);
      cv::line(img, {x1 - 110, ly - 4}, {x1 - 92, ly - 4}, c, 2);
      text(img, s.name, {x1 - 88, ly}, 0.35);
    }
  }
  return img;
}

cv::Mat barsPanel(const PlotPanel& p) {
  cv::Mat img(kH, kW, CV_8UC3, cv::Scalar(255, 255, 255));
  const size_t n = p.categories.size();
  double yh = 0;
  for (const auto& s : p.series) {
    if (s.y.size() != n)
      throw std::invalid_argument("plot '" + p.title + "': series '" + s.name + "' has " +
                                  std::to_string(s.y.size()) + " values for " + std::to_string(n) +
                                  " categories");
    if ((!s.lo.empty() || !s.hi.empty()) && (s.lo.size() != n || s.hi.size() != n))
      throw std::invalid_argument("plot '" + p.title + "': series '" + s.name +
                                  "' has whiskers for other categories than its bars");
    for (double v : s.y)
      if (std::isfinite(v)) yh = std::max(yh, v);
    for (double v : s.hi)
      if (std::isfinite(v)) yh = std::max(yh, v);
  }
  const Axis ya{0, yh > 0 ? yh * 1.05 : 1};
  frame(img, p, ya, false);
  const int x0 = kLeft, x1 = kW - kRight, y1 = kH - kBottom;
  if (n == 0) return img;
  const double slot = static_cast<double>(x1 - x0) / static_cast<double>(n);
  const size_t ns = std::max<size_t>(1, p.series.size());
  size_t longest = 1;
  for (const std::string& c : p.categories) longest = std::max(longest, c.size());
  const size_t label_px = 7 * longest + 6;  // FONT_HERSHEY_SIMPLEX at 0.33
  const size_t span = static_cast<size_t>(x1 - x0);
  const size_t every = std::max<size_t>(1, (n * label_px + span - 1) / span);
  for (size_t i = 0; i < n; ++i) {
    for (size_t k = 0; k < p.series.size(); ++k) {
      const double v = std::isfinite(p.series[k].y[i]) ? p.series[k].y[i] : 0;
      const double w = slot * 0.8 / static_cast<double>(ns);
      const double bx = x0 + slot * i + slot * 0.1 + w * k;
      const int top = static_cast<int>(std::lround(ya.at(v, y1, kTop)));
      cv::rectangle(img, cv::Point(static_cast<int>(bx), top),
                    cv::Point(static_cast<int>(bx + std::max(w - 1, 1.0)), y1), kPalette[k % 8],
                    cv::FILLED);
      const PlotSeries& s = p.series[k];
      if (!s.lo.empty() && std::isfinite(s.lo[i]) && std::isfinite(s.hi[i])) {
        const int cx = static_cast<int>(std::lround(bx + w / 2));
        const int a = static_cast<int>(std::lround(ya.at(s.lo[i], y1, kTop)));
        const int b = static_cast<int>(std::lround(ya.at(s.hi[i], y1, kTop)));
        const int cap = std::max(2, static_cast<int>(w / 5));
        cv::line(img, {cx, a}, {cx, b}, {30, 30, 30}, 1, cv::LINE_AA);
        cv::line(img, {cx - cap, a}, {cx + cap, a}, {30, 30, 30}, 1, cv::LINE_AA);
        cv::line(img, {cx - cap, b}, {cx + cap, b}, {30, 30, 30}, 1, cv::LINE_AA);
      }
    }
    if (i % every == 0)
      text(img, p.categories[i], {static_cast<int>(x0 + slot * i), y1 + 15}, 0.33);
  }
  for (size_t k = 0; p.series.size() > 1 && k < p.series.size(); ++k) {
    const int ly = kTop + 14 + 14 * static_cast<int>(k);
    cv::rectangle(img, {x1 - 110, ly - 9}, {x1 - 96, ly - 1}, kPalette[k % 8], cv::FILLED);
    text(img, p.series[k].name, {x1 - 90, ly}, 0.35);
  }
  return img;
}

}  // namespace

void writePlots(const std::string& png_path, const std::vector<PlotPanel>& panels, int cols) {
  if (panels.empty()) throw std::invalid_argument("writePlots(" + png_path + "): no panels");
  cols = std::max(1, std::min(cols, static_cast<int>(panels.size())));
  const int rows = (static_cast<int>(panels.size()) + cols - 1) / cols;
  cv::Mat sheet(rows * kH, cols * kW, CV_8UC3, cv::Scalar(255, 255, 255));
  for (size_t i = 0; i < panels.size(); ++i) {
    const cv::Mat img =
        panels[i].kind == PlotPanel::Kind::Bars ? barsPanel(panels[i]) : linesPanel(panels[i]);
    const int r = static_cast<int>(i) / cols, c = static_cast<int>(i) % cols;
    img.copyTo(sheet(cv::Rect(c * kW, r * kH, kW, kH)));
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", sheet, png)) throw std::runtime_error("cannot encode " + png_path);
  writeFileAtomic(png_path,
                  std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace dt
