#include "app/eval_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <filesystem>

#include "eval/leaderboard_export.h"
#include "learning/mile_policy.h"
#include "world/bev.h"
#include "world/io.h"
#include "world/plot.h"
#include "world/town_catalog.h"

namespace dt::app {

using nlohmann::json;

MileAgents::MileAgents()
    : drivers_(std::make_shared<std::map<std::string, std::unique_ptr<MileDriver>>>()) {}
MileAgents::~MileAgents() = default;

LearnedAgents MileAgents::kinds() {
  AgentKind k;
  k.usage = "mile:RUN/checkpoints/last.pt";
  k.matches = [](const std::string& spec) { return spec.rfind("mile:", 0) == 0; };
  k.check = [](const std::string& spec) { parseMileSpec(spec); };
  k.make = [drivers = drivers_](const std::string& spec, const TownPtr& town, const Route& route,
                                Scenario*) {
    auto& d = (*drivers)[spec];
    if (!d) d = std::make_unique<MileDriver>(parseMileSpec(spec));
    return d->agent(town, route);
  };
  LearnedAgents l;
  l.kinds.push_back(std::move(k));
  return l;
}

namespace {

// Driving score (and, with --bev-iou, the decoded BEV's IoU) against the
// imagination ratio, one line per checkpoint (and class), when the agents
// include one checkpoint at several ratios.
void writeImaginationPlot(const std::vector<AgentSummary>& sum, const std::string& path) {
  namespace fs = std::filesystem;
  std::map<std::string, PlotSeries> score, iou;
  for (const AgentSummary& s : sum) {
    if (s.agent.rfind("mile:", 0) != 0) continue;
    const MileSpec m = parseMileSpec(s.agent);
    if (m.mode != "recurrent") continue;
    // Legends name the run (RUN of RUN/checkpoints/last.pt), not the whole path.
    const std::string run = fs::path(m.checkpoint).parent_path().parent_path().filename().string();
    PlotSeries& l = score[m.checkpoint];
    l.name = run;
    l.x.push_back(m.imagine);
    l.y.push_back(s.driving_score.mean);
    if (s.bev.ticks == 0) continue;
    const std::vector<double> v = s.bev.iou();
    for (size_t k = 0; k < v.size(); ++k) {
      const std::string cls = bevClassName(bevScoredClasses()[k]);
      PlotSeries& b = iou[m.checkpoint + " " + cls];
      b.name = cls + ", " + run;
      b.x.push_back(m.imagine);
      b.y.push_back(v[k]);
    }
  }
  const auto panel = [](std::map<std::string, PlotSeries>& lines, const char* title,
                        const char* ylabel) {
    PlotPanel p{PlotPanel::Kind::Lines, title, "share of each 2 s imagined", ylabel, {}, {}, false};
    for (auto& [name, l] : lines) {
      if (l.x.size() < 2) continue;
      std::vector<std::pair<double, double>> xy;
      for (size_t i = 0; i < l.x.size(); ++i) xy.emplace_back(l.x[i], l.y[i]);
      std::sort(xy.begin(), xy.end());
      for (size_t i = 0; i < xy.size(); ++i) l.x[i] = xy[i].first, l.y[i] = xy[i].second;
      p.series.push_back(l);
    }
    return p;
  };
  std::vector<PlotPanel> panels;
  PlotPanel p = panel(score, "driving score against imagination", "driving score");
  if (p.series.empty()) return;
  panels.push_back(p);
  PlotPanel b = panel(iou, "decoded BEV IoU against imagination (closed loop)", "IoU");
  if (!b.series.empty()) panels.push_back(b);
  writePlots(path, panels, static_cast<int>(panels.size()));
}

}  // namespace

json runEval(const EvalRequest& r, const LearnedAgents& kinds, std::string* markdown) {
  namespace fs = std::filesystem;
  Suite suite = loadSuite(r.suite);
  if (!r.grid && suite.name != "grid" && (r.traffic != "regular" || r.parked_per_km >= 0))
    throw InputError("--traffic and --parked-per-km go with --grid or --suite grid");
  if (r.grid && suite.name != "grid") suite = gridSuite(suite, r.traffic, r.parked_per_km);
  if (suite.name == "grid" && (r.traffic != "regular" || r.parked_per_km >= 0))
    suite = gridSuite(suite, r.traffic, r.parked_per_km);
  if (r.repetitions < 1) throw InputError("--repetitions must be >= 1");
  if (r.video && r.out.empty())
    throw InputError("--video needs --out DIR (videos go to DIR/videos)");
  spdlog::info("evaluating {} agent(s) on suite {}: {} route(s) x {} repetition(s)",
               r.agents.size(), suite.name, suite.entries.size(), r.repetitions);
  EvalOutputs outputs;
  if (r.video) outputs.video_dir = (fs::path(r.out) / "videos").string();
  outputs.bev_iou = r.bev_iou;
  outputs.names = r.names;
  outputs.shard = r.shard;
  outputs.shards = r.shards;
  const auto eps = evaluate(suite, r.agents, r.repetitions, kinds, outputs);
  const auto sum = summariseAgents(eps, r.repetitions);
  std::string md;
  const json j = evalSummary(suite.name, eps, sum, r.repetitions, &md);
  if (markdown) *markdown = md;
  if (!r.out.empty()) {
    fs::create_directories(r.out);
    std::string lines;
    for (const auto& e : eps) lines += episodeJson(e).dump() + "\n";
    writeFileAtomic((fs::path(r.out) / "episodes.jsonl").string(), lines);
    writeFileAtomic((fs::path(r.out) / "summary.json").string(), j.dump(2) + "\n");
    writeFileAtomic((fs::path(r.out) / "summary.md").string(), md);
    writeImaginationPlot(sum, (fs::path(r.out) / "imagination.png").string());
    writeLeaderboardResults(r.out, eps, sum);
  }
  return j;
}

}  // namespace dt::app
