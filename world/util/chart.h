// Charts for the jobs' reports (training curves, dataset statistics, the
// benchmark's scores): what to draw, described here, drawn by matplotlib in a
// Python process (python/dreamtown/charts.py, built into the binary), each as
// STEM.png and STEM.svg. docs/architecture.md says why matplotlib.
//
// Drawing is never on a job's hot path: jobs draw at their end, or when
// asked (`dreamtown plot`), from figures already written to their files.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace dt {

struct ChartSeries {
  std::string name;                 // in the legend when a panel has several
  std::vector<double> x, y;         // lines: points; bars: y per category; histogram: counts
  std::vector<double> lo, hi;       // bars: each bar's interval, drawn as whiskers
  std::string color;                // "#rrggbb" or "C0".."C9"; empty: the palette's next
  std::vector<std::string> colors;  // bars: one per category (BEV classes, agents)
  int smooth = 0;                   // lines: raw values faint, this moving average on top
  bool dashed = false;              // lines
};

struct ChartPanel {
  enum class Kind { Lines, Bars, Histogram };
  Kind kind = Kind::Lines;
  std::string title, xlabel, ylabel;  // units in the axis titles: "speed (m/s)"
  std::vector<ChartSeries> series;
  std::vector<std::string> categories;  // bars: one label per group
  std::vector<double> edges;            // histogram: bin edges (counts + 1)
  bool log_y = false;
};

struct Chart {
  std::string stem;  // STEM.png and STEM.svg
  int cols = 2;
  std::vector<ChartPanel> panels;
  nlohmann::json toJson() const;
};

// Why charts could not be drawn: matplotlib (or Python) missing, or the
// drawing failed. The message names the package to install.
class ChartError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Draws every chart in one Python process. Throws ChartError. The
// interpreter is $DREAMTOWN_PYTHON, else the one the build found.
void drawCharts(const std::vector<Chart>& charts);

// The same for a job whose figures are written already: a failure is
// logged as a warning that ends with `redraw` (how to draw them later),
// never thrown. True when drawn.
bool drawChartsOrWarn(const std::vector<Chart>& charts, const std::string& redraw);

}  // namespace dt
