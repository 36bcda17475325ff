// curvesChart (learning/trainer.h): a run's metrics.jsonl as its training
// curves. Torch-free.
#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "learning/trainer.h"
#include "world/chart.h"
#include "world/io.h"
#include "world/town_catalog.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;

Chart curvesChart(const std::string& run) {
  const std::string path = (fs::path(run) / "metrics.jsonl").string();
  std::map<std::string, ChartSeries> terms;
  ChartSeries lr, total;
  lr.name = "learning rate";
  total.name = "loss";
  std::istringstream in(readFile(path));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    json j;
    try {
      j = json::parse(line);
    } catch (const json::exception&) {
      if (in.peek() == EOF) break;  // a line cut off by a kill mid-write
      throw InputError(path + ":" + std::to_string(n) + ": not a JSON line");
    }
    const double step = j.at("step").get<double>();
    total.x.push_back(step);
    total.y.push_back(j.at("loss").get<double>());
    lr.x.push_back(step);
    lr.y.push_back(j.at("lr").get<double>());
    for (const auto& [k, v] : j.at("terms").items()) {
      ChartSeries& s = terms[k];
      s.name = k;
      s.x.push_back(step);
      s.y.push_back(v.get<double>());
    }
  }
  Chart c{(fs::path(run) / "curves").string(), 3, {}};
  if (total.x.empty()) return c;
  // Raw values faint under a moving average of about a twentieth of the run.
  const int window = std::clamp(static_cast<int>(total.x.size() / 20), 1, 100);
  total.smooth = window;
  ChartPanel p1{
      ChartPanel::Kind::Lines, "total loss (weighted)", "step", "loss", {total}, {}, {}, true};
  ChartPanel p2{
      ChartPanel::Kind::Lines, "loss terms (unweighted)", "step", "loss term", {}, {}, {}, true};
  for (auto& [k, s] : terms) {
    s.smooth = window;
    p2.series.push_back(s);
  }
  ChartPanel p3{ChartPanel::Kind::Lines,
                "learning rate (one-cycle schedule)",
                "step",
                "learning rate",
                {lr},
                {},
                {},
                false};
  c.panels = {p1, p2, p3};
  return c;
}

}  // namespace dt
