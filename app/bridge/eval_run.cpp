#include "app/bridge/eval_run.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "eval/leaderboard_export.h"
#include "learning/agent/mile_policy.h"
#include "world/bev.h"
#include "world/util/chart.h"
#include "world/util/input_error.h"
#include "world/util/io.h"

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

// Legends name a checkpoint by its run (RUN of RUN/checkpoints/last.pt), not its path.
std::string runName(const std::string& checkpoint) {
  return std::filesystem::path(checkpoint).parent_path().parent_path().filename().string();
}

// A legend's name for an agent: mile:RUN for a checkpoint, members of a
// pool joined by '|'.
std::string shortName(const std::string& agent) {
  std::string out;
  for (const std::string& m : poolMembers(agent)) {
    std::string name = m;
    if (m.rfind("mile:", 0) == 0) {
      name = "mile:" + runName(parseMileSpec(m).checkpoint);
      const size_t q = m.find('?');
      if (q != std::string::npos) name += m.substr(q);
    }
    out += (out.empty() ? "" : "|") + name;
  }
  return out;
}

// A grid cell's label on the charts: its code and what it holds.
std::string cellLabel(const std::string& cell) {
  const auto part = [](char c) { return c == 't' ? "training" : "new"; };
  return cell + ": " + part(cell[0]) + " town,\n" + part(cell[1]) + " weather";
}

// Driving score (and, with --bev-iou, the decoded BEV's IoU) against the
// imagination ratio, one line per checkpoint (and class), when the agents
// include one checkpoint at two or more ratios.
std::optional<Chart> imaginationChart(const json& summary, const std::string& stem) {
  std::map<std::string, ChartSeries> score, iou;
  for (const json& a : summary.at("agents")) {
    const std::string agent = a.at("agent").get<std::string>();
    if (agent.rfind("mile:", 0) != 0 || a.contains("members")) continue;
    const MileSpec m = parseMileSpec(agent);
    if (m.mode != "recurrent") continue;
    const std::string run = runName(m.checkpoint);
    ChartSeries& l = score[m.checkpoint];
    l.name = run;
    l.x.push_back(m.imagine);
    l.y.push_back(a.at("driving_score").at("mean").get<double>());
    if (!a.contains("bev_iou")) continue;
    for (int cls : bevScoredClasses()) {
      const std::string name = bevClassName(cls);
      ChartSeries& b = iou[m.checkpoint + " " + name];
      b.name = name + ", " + run;
      b.color = bevClassColor(cls);
      b.x.push_back(m.imagine);
      b.y.push_back(a.at("bev_iou").at(name).get<double>());
    }
  }
  const auto panel = [](std::map<std::string, ChartSeries>& lines, const char* title,
                        const char* ylabel) {
    ChartPanel p{
        ChartPanel::Kind::Lines, title, "share of each 2 s imagined", ylabel, {}, {}, {}, false};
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
  Chart c{stem, 2, {}};
  ChartPanel p = panel(score, "driving score against imagination", "driving score (%)");
  if (p.series.empty()) return std::nullopt;
  c.panels.push_back(p);
  ChartPanel b = panel(iou, "decoded BEV IoU against imagination (closed loop)", "IoU");
  if (!b.series.empty()) c.panels.push_back(b);
  return c;
}

// scores: each agent's driving score and route completion with their ci95
// whiskers, per grid cell (or for the suite); infractions: each agent's
// infractions per km by type, and its metres outside the route's lanes.
std::vector<Chart> scoreCharts(const json& summary, const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<std::string> labels;
  std::vector<const json*> groups;  // per category: its agent summaries
  if (summary.contains("cells")) {
    for (const std::string& c : gridCells())
      if (summary["cells"].contains(c)) {
        labels.push_back(cellLabel(c));
        groups.push_back(&summary["cells"][c]);
      }
  } else {
    labels.push_back(summary.at("suite").get<std::string>());
    groups.push_back(&summary.at("agents"));
  }
  const auto panel = [&](const char* key, const char* title, const char* ylabel) {
    ChartPanel p{ChartPanel::Kind::Bars,
                 title,
                 summary.contains("cells") ? "grid cell" : "suite",
                 ylabel,
                 {},
                 labels,
                 {},
                 false};
    for (const json& a : summary.at("agents")) {
      ChartSeries s;
      s.name = shortName(a.at("agent").get<std::string>());
      for (const json* g : groups) {
        const json* mine = nullptr;
        for (const json& x : *g)
          if (x.at("agent") == a.at("agent")) mine = &x;
        const double nan = std::nan("");
        s.y.push_back(mine ? (*mine)[key].at("mean").get<double>() : nan);
        s.lo.push_back(mine ? (*mine)[key].at("ci95")[0].get<double>() : nan);
        s.hi.push_back(mine ? (*mine)[key].at("ci95")[1].get<double>() : nan);
      }
      p.series.push_back(s);
    }
    return p;
  };
  Chart scores{
      (fs::path(dir) / "scores").string(),
      2,
      {panel("driving_score", "driving score, 95 % interval", "driving score (%)"),
       panel("route_completion", "route completion, 95 % interval", "route completion (%)")}};
  ChartPanel inf{ChartPanel::Kind::Bars,
                 "infractions per km driven",
                 "infraction",
                 "infractions per km",
                 {},
                 {},
                 {},
                 false};
  const char* kinds[] = {"pedestrian", "vehicle", "static", "red_light", "stop_sign"};
  for (const char* k : kinds) inf.categories.push_back(k);
  ChartPanel off{ChartPanel::Kind::Bars,
                 "driving outside the route's lanes",
                 "agent",
                 "outside the route's lanes (m per km)",
                 {},
                 {},
                 {},
                 false};
  ChartSeries o;  // one bar per agent, in the agent's colour of the other panels
  for (const json& a : summary.at("agents")) {
    o.colors.push_back("C" + std::to_string(o.colors.size() % 10));
    ChartSeries s;
    s.name = shortName(a.at("agent").get<std::string>());
    for (const char* k : kinds) s.y.push_back(a.at("infractions_per_km").at(k).get<double>());
    inf.series.push_back(s);
    off.categories.push_back(s.name);
    o.y.push_back(a.at("infractions_per_km").at("off_road").get<double>());
  }
  off.series.push_back(o);
  Chart infractions{(fs::path(dir) / "infractions").string(), 2, {inf, off}};
  return {scores, infractions};
}

// The journals of finished episodes in `dir` (every process's, under mpirun).
std::vector<std::filesystem::path> journals(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> out;
  for (const auto& f : fs::directory_iterator(dir)) {
    const std::string name = f.path().filename().string();
    if (f.is_regular_file() && name.rfind("episodes.partial", 0) == 0 &&
        f.path().extension() == ".jsonl")
      out.push_back(f.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// What an earlier run with this --out finished: its episodes.jsonl when it
// completed, else the journals an interrupted one left (a last line cut off
// by a kill is dropped).
std::vector<EpisodeRecord> finishedEpisodes(const std::string& dir) {
  namespace fs = std::filesystem;
  std::vector<EpisodeRecord> out;
  std::vector<fs::path> files = journals(dir);
  if (fs::exists(fs::path(dir) / "episodes.jsonl"))
    files.push_back(fs::path(dir) / "episodes.jsonl");
  for (const fs::path& f : files) {
    std::string text = readFile(f.string());
    if (!text.empty() && text.back() != '\n') {
      spdlog::warn(
          "{}: its last line is incomplete (an interrupted write); that episode is run again",
          f.string());
      text.erase(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
    }
    for (EpisodeRecord& e : episodesFromJsonl(text, f.string())) out.push_back(std::move(e));
  }
  return out;
}

}  // namespace

std::vector<Chart> evalCharts(const json& summary, const std::string& dir) {
  std::vector<Chart> out = scoreCharts(summary, dir);
  if (auto c = imaginationChart(summary, (std::filesystem::path(dir) / "imagination").string()))
    out.push_back(*c);
  return out;
}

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
  if (!r.out.empty()) prepareOutputDir(r.out, "--out");
  spdlog::info("evaluating {} agent(s) on suite {}: {} route(s) x {} repetition(s)",
               r.agents.size(), suite.name, suite.entries.size(), r.repetitions);
  EvalOutputs outputs;
  if (r.video) outputs.video_dir = (fs::path(r.out) / "videos").string();
  outputs.bev_iou = r.bev_iou;
  outputs.names = r.names;
  outputs.shard = r.shard;
  outputs.shards = r.shards;
  if (!r.out.empty()) {
    outputs.finished = finishedEpisodes(r.out);
    const std::string journal = (fs::path(r.out) / r.journal).string();
    outputs.on_episode = [journal](const EpisodeRecord& e) {
      appendLine(journal, episodeJson(e).dump());
    };
  }
  auto eps = evaluate(suite, r.agents, r.repetitions, kinds, outputs);
  if (r.gather) {
    eps = r.gather(std::move(eps));
    if (eps.empty()) return nullptr;  // another rank writes the results
  }
  const auto sum = summariseAgents(eps, r.repetitions);
  std::string md;
  const json j = evalSummary(suite.name, eps, sum, r.repetitions, &md);
  if (markdown) *markdown = md;
  if (!r.out.empty()) {  // made before any work (prepareOutputDir)
    writeFileAtomic((fs::path(r.out) / "episodes.jsonl").string(), episodesJsonl(eps));
    writeFileAtomic((fs::path(r.out) / "summary.json").string(), j.dump(2) + "\n");
    writeFileAtomic((fs::path(r.out) / "summary.md").string(), md);
    writeLeaderboardResults(r.out, eps, sum);
    // The run is complete: its journals are in episodes.jsonl now.
    for (const fs::path& p : journals(r.out)) fs::remove(p);
    drawChartsOrWarn(evalCharts(j, r.out), "draw them later with `dreamtown plot " + r.out + "`");
  }
  return j;
}

}  // namespace dt::app
