// curvesChart (learning/trainer.h): a run's metrics.jsonl as its training
// curves. Torch-free.
#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "learning/trainer.h"
#include "world/util/chart.h"
#include "world/util/input_error.h"
#include "world/util/io.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The lines of a JSONL log (metrics.jsonl, held_out.jsonl), a last line cut
// off by a kill mid-write left out; none when the file is missing.
std::vector<json> jsonLines(const std::string& path) {
  std::vector<json> out;
  if (!fs::exists(path)) return out;
  std::istringstream in(readFile(path));
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    try {
      out.push_back(json::parse(line));
    } catch (const json::exception&) {
      if (in.peek() == EOF) break;
      throw InputError(path + ":" + std::to_string(n) + ": not a JSON line");
    }
  }
  return out;
}

// The total loss and each term against step, one series each.
void addLosses(const std::vector<json>& lines, ChartSeries& total,
               std::map<std::string, ChartSeries>& terms, const std::string& suffix) {
  for (const json& j : lines) {
    const double step = j.at("step").get<double>();
    total.x.push_back(step);
    total.y.push_back(j.at("loss").get<double>());
    for (const auto& [k, v] : j.at("terms").items()) {
      ChartSeries& s = terms[k];
      s.name = k + suffix;
      s.x.push_back(step);
      s.y.push_back(v.get<double>());
    }
  }
}

}  // namespace

Chart curvesChart(const std::string& run) {
  const std::string path = (fs::path(run) / "metrics.jsonl").string();
  if (!fs::exists(path)) throw InputError(path + " does not exist");
  const std::vector<json> lines = jsonLines(path);
  const std::vector<json> held = jsonLines((fs::path(run) / "held_out.jsonl").string());
  std::map<std::string, ChartSeries> terms, held_terms;
  ChartSeries lr, total, held_total;
  lr.name = "learning rate";
  total.name = "training";
  held_total.name = "held out";
  Chart c{(fs::path(run) / "curves").string(), 3, {}};
  try {
    addLosses(lines, total, terms, "");
    addLosses(held, held_total, held_terms, " (held out)");
    for (const json& j : lines) {
      lr.x.push_back(j.at("step").get<double>());
      lr.y.push_back(j.at("lr").get<double>());
    }
  } catch (const json::exception& e) {
    throw InputError(run + ": a line of its logs lacks a figure (" + e.what() + ")");
  }
  if (total.x.empty()) return c;
  // Raw values faint under a moving average of about a twentieth of the run;
  // the held-out figures (a few, at checkpoints) dashed in the same colours.
  const int window = std::clamp(static_cast<int>(total.x.size() / 20), 1, 100);
  total.smooth = window;
  total.color = "C0";
  held_total.color = "#000000";
  held_total.dashed = true;
  ChartPanel p1{
      ChartPanel::Kind::Lines, "total loss (weighted)", "step", "loss", {total}, {}, {}, true};
  if (!held_total.x.empty()) p1.series.push_back(held_total);
  ChartPanel p2{
      ChartPanel::Kind::Lines, "loss terms (unweighted)", "step", "loss term", {}, {}, {}, true};
  int k = 0;
  for (auto& [name, s] : terms) {
    s.smooth = window;
    s.color = "C" + std::to_string(k++ % 10);
    p2.series.push_back(s);
    const auto h = held_terms.find(name);
    if (h == held_terms.end()) continue;
    h->second.color = s.color;
    h->second.dashed = true;
    p2.series.push_back(h->second);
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
