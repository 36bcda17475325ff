// Small PNG charts for the jobs' reports (dataset stats, training curves,
// evaluation sweeps): panels of line plots or bar charts laid out in a grid,
// drawn with OpenCV and written atomically. Not a plotting library: enough to
// look at a distribution or a curve without leaving the tool.
#pragma once

#include <string>
#include <vector>

namespace dt {

struct PlotSeries {
  std::string name;            // shown in the legend when a panel has several
  std::vector<double> x, y;    // Lines: points; Bars: y per category (x unused)
  std::vector<double> lo, hi;  // Bars: an interval's ends per category, drawn as whiskers
};

struct PlotPanel {
  enum class Kind { Lines, Bars };
  Kind kind = Kind::Lines;
  std::string title, xlabel, ylabel;
  std::vector<PlotSeries> series;
  std::vector<std::string> categories;  // Bars: one label per bar (thinned if crowded)
  bool log_y = false;                   // Lines: log10 of y (values <= 0 skipped)
};

// Panels in a grid of `cols` columns, each 480x320 px. Throws
// std::invalid_argument on a panel with mismatched sizes, std::runtime_error
// when the file cannot be written.
void writePlots(const std::string& png_path, const std::vector<PlotPanel>& panels, int cols = 2);

}  // namespace dt
