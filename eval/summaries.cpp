// The figures of an evaluation: per-agent summaries with their intervals,
// episodes.jsonl (one episode a line) and back, merging shards, the summary
// JSON and Markdown tables (declared in eval/evaluate.h beside the runner).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "eval/evaluate.h"
#include "eval/stats.h"
#include "world/bev.h"
#include "world/util/input_error.h"
#include "world/util/json_value.h"

namespace dt {

namespace {

// One agent's figures over `eps` (which may hold other agents' episodes).
AgentSummary summariseOne(const std::string& agent, const std::vector<EpisodeRecord>& eps,
                          int repetitions) {
  AgentSummary s;
  s.agent = agent;
  std::vector<double> ds(repetitions, 0), rc(repetitions, 0), ip(repetitions, 0),
      rw(repetitions, 0), nr(repetitions, 0);
  std::vector<int> n(repetitions, 0);
  uint64_t ticks = 0;
  double wall = 0, outside_m = 0, speed_sum = 0;
  std::map<std::string, int> counts;
  for (const auto& e : eps) {
    if (e.agent != agent) continue;
    ++s.episodes;
    ds[e.repetition] += e.score.driving_score;
    rc[e.repetition] += e.score.route_completion;
    ip[e.repetition] += e.score.infraction_penalty;
    rw[e.repetition] += e.reward;
    nr[e.repetition] += e.normalized_reward;
    n[e.repetition]++;
    s.km_driven += e.log.distance_completed_m / 1000;
    outside_m += e.log.outside_lanes_m;
    ticks += e.ticks;
    wall += e.wall_s;
    speed_sum += e.speed.mean_mps * static_cast<double>(e.ticks);
    s.max_speed_mps = std::max(s.max_speed_mps, e.speed.max_mps);
    s.over_limit_s += e.speed.over_limit_s;
    for (const auto& i : e.log.infractions) counts[i.type]++;
    s.bev.add(e.bev);
  }
  for (int r = 0; r < repetitions; ++r) {
    const double k = std::max(1, n[r]);
    ds[r] /= k;
    rc[r] /= k;
    ip[r] /= k;
    rw[r] /= k;
    nr[r] /= k;
  }
  s.driving_score = meanStd(ds);
  s.route_completion = meanStd(rc);
  s.infraction_penalty = meanStd(ip);
  s.reward = meanStd(rw);
  s.normalized_reward = meanStd(nr);
  // Intervals over the agent's episodes: routes, and repetitions within them.
  const auto interval = [&](MeanStd& m, double (*of)(const EpisodeRecord&)) {
    std::map<std::string, std::vector<double>> routes;
    for (const auto& e : eps)
      if (e.agent == agent)
        routes[e.town + "\n" + e.weather + "\n" + std::to_string(e.route_seed)].push_back(of(e));
    std::vector<std::vector<double>> groups;
    for (auto& [key, v] : routes) groups.push_back(std::move(v));
    m.n = static_cast<size_t>(s.episodes);
    m.ci95 = bootstrapMean(groups);
  };
  interval(s.driving_score, [](const EpisodeRecord& e) { return e.score.driving_score; });
  interval(s.route_completion, [](const EpisodeRecord& e) { return e.score.route_completion; });
  interval(s.infraction_penalty, [](const EpisodeRecord& e) { return e.score.infraction_penalty; });
  interval(s.reward, [](const EpisodeRecord& e) { return e.reward; });
  interval(s.normalized_reward, [](const EpisodeRecord& e) { return e.normalized_reward; });
  const double km = std::max(s.km_driven, 1e-9);
  s.infractions_per_km = {{"pedestrian", counts["collision_pedestrian"] / km},
                          {"vehicle", counts["collision_vehicle"] / km},
                          {"static", counts["collision_static"] / km},
                          {"red_light", counts["red_light"] / km},
                          {"stop_sign", counts["stop_sign"] / km},
                          {"off_road", outside_m / km}};  // metres outside the route's lanes per km
  s.step_hz = wall > 0 ? static_cast<double>(ticks) / wall : 0;
  s.mean_speed_mps = ticks ? speed_sum / static_cast<double>(ticks) : 0;
  return s;
}

}  // namespace

std::vector<AgentSummary> summariseAgents(const std::vector<EpisodeRecord>& eps, int repetitions) {
  std::vector<std::string> order;
  for (const auto& e : eps)
    if (std::find(order.begin(), order.end(), e.agent) == order.end()) order.push_back(e.agent);
  std::vector<AgentSummary> out;
  for (const auto& agent : order) {
    AgentSummary s = summariseOne(agent, eps, repetitions);
    // A pooled agent: each member alone, and the spread of their means.
    std::vector<std::string> members;
    std::vector<EpisodeRecord> as_members;
    for (const auto& e : eps) {
      if (e.agent != agent || e.member.empty()) continue;
      if (std::find(members.begin(), members.end(), e.member) == members.end())
        members.push_back(e.member);
      as_members.push_back(e);
      as_members.back().agent = e.member;
    }
    for (const auto& m : members) s.members.push_back(summariseOne(m, as_members, repetitions));
    if (members.size() > 1) {
      const auto spread = [&](MeanStd AgentSummary::*f) {
        std::vector<double> means;
        for (const auto& m : s.members) means.push_back((m.*f).mean);
        (s.*f).std = meanStd(means).std;
      };
      for (auto f : {&AgentSummary::driving_score, &AgentSummary::route_completion,
                     &AgentSummary::infraction_penalty, &AgentSummary::reward,
                     &AgentSummary::normalized_reward})
        spread(f);
    }
    out.push_back(s);
  }
  return out;
}

nlohmann::json bevIouJson(const BevIou& b) {
  nlohmann::json j = nlohmann::json::object(), im = nlohmann::json::object();
  const std::vector<double> all = b.iou(), imagined = b.iou(true);
  for (size_t k = 0; k < bevScoredClasses().size(); ++k) {
    j[bevClassName(bevScoredClasses()[k])] = all[k];
    im[bevClassName(bevScoredClasses()[k])] = imagined[k];
  }
  j["ticks"] = b.ticks;
  j["imagined"] = im;
  j["imagined_ticks"] = b.imagined_ticks;
  return j;
}

nlohmann::json episodeJson(const EpisodeRecord& e) {
  nlohmann::json inf = nlohmann::json::array();
  for (const auto& i : e.log.infractions) {
    nlohmann::json j{{"type", i.type}, {"t", i.t}};
    if (!i.with.empty()) j["with"] = i.with;
    inf.push_back(j);
  }
  nlohmann::json j = {{"suite", e.suite},
                      {"index", e.index},
                      {"agent", e.agent},
                      {"town", e.town},
                      {"weather", e.weather},
                      {"repetition", e.repetition},
                      {"route_seed", e.route_seed},
                      {"route_length_m", e.log.route_length_m},
                      {"distance_completed_m", e.log.distance_completed_m},
                      {"outside_lanes_m", e.log.outside_lanes_m},
                      {"status", e.log.completed ? "completed" : "failed"},
                      {"end_reason", e.end_reason},
                      {"infractions", inf},
                      {"driving_score", e.score.driving_score},
                      {"route_completion", e.score.route_completion},
                      {"infraction_penalty", e.score.infraction_penalty},
                      {"reward", e.reward},
                      {"normalized_reward", e.normalized_reward},
                      {"ticks", e.ticks},
                      {"wall_s", e.wall_s},
                      {"mean_speed_mps", e.speed.mean_mps},
                      {"max_speed_mps", e.speed.max_mps},
                      {"over_limit_s", e.speed.over_limit_s},
                      {"parked_cars", e.parked},
                      {"traffic_vehicles", e.vehicles},
                      {"walkers", e.walkers},
                      {"plans", e.plan_times.size()},
                      {"video", e.video},
                      {"plan_ms", [&] {
                         std::vector<double> ms;
                         for (double t : e.plan_times) ms.push_back(1000 * t);
                         return ms;
                       }()}};
  if (e.bev.ticks > 0) {
    j["bev_iou"] = bevIouJson(e.bev);
    // The sums behind it, so that merged shards add up as one run does.
    j["bev_counts"] = {{"inter", e.bev.inter},
                       {"uni", e.bev.uni},
                       {"inter_imagined", e.bev.inter_imagined},
                       {"uni_imagined", e.bev.uni_imagined},
                       {"ticks", e.bev.ticks},
                       {"imagined_ticks", e.bev.imagined_ticks}};
  }
  if (!e.error.empty()) j["error"] = e.error;
  if (!e.cell.empty()) j["cell"] = e.cell;
  if (!e.member.empty()) j["member"] = e.member;
  return j;
}

EpisodeRecord episodeFromJson(const std::string& line, const std::string& where) {
  EpisodeRecord e;
  const std::vector<RouteLog> logs = parseRouteLog(line, where);
  if (logs.size() != 1) throw InputError(where + ": one episode a line");
  e.log = logs.front();
  e.score = scoreRoute(e.log);
  const nlohmann::json j = nlohmann::json::parse(line);
  try {
    const auto need = [&](const char* key) -> const nlohmann::json& {
      if (!j.contains(key))
        throw InputError(where + ": no '" + key +
                         "': an episodes.jsonl of an eval older than sharding cannot be merged");
      return j.at(key);
    };
    // A field's value, or an error naming the field.
    const auto get = [&](const char* key, auto& out) {
      out = jsonValue<std::decay_t<decltype(out)>>(need(key), where + ": '" + key + "'");
    };
    get("suite", e.suite);
    get("index", e.index);
    get("agent", e.agent);
    get("town", e.town);
    get("weather", e.weather);
    get("repetition", e.repetition);
    get("route_seed", e.route_seed);
    get("reward", e.reward);
    get("normalized_reward", e.normalized_reward);
    get("ticks", e.ticks);
    get("wall_s", e.wall_s);
    get("end_reason", e.end_reason);
    get("mean_speed_mps", e.speed.mean_mps);
    get("max_speed_mps", e.speed.max_mps);
    get("over_limit_s", e.speed.over_limit_s);
    get("parked_cars", e.parked);
    get("traffic_vehicles", e.vehicles);
    get("walkers", e.walkers);
    get("video", e.video);
    for (const auto& ms : need("plan_ms")) e.plan_times.push_back(ms.get<double>() / 1000);
    if (j.contains("error")) e.error = j["error"].get<std::string>();
    if (j.contains("cell")) e.cell = j["cell"].get<std::string>();
    if (j.contains("member")) e.member = j["member"].get<std::string>();
    if (j.contains("bev_counts")) {
      const auto& b = j["bev_counts"];
      e.bev.inter = b.at("inter").get<std::vector<double>>();
      e.bev.uni = b.at("uni").get<std::vector<double>>();
      e.bev.inter_imagined = b.at("inter_imagined").get<std::vector<double>>();
      e.bev.uni_imagined = b.at("uni_imagined").get<std::vector<double>>();
      e.bev.ticks = jsonValue<uint64_t>(b.at("ticks"), where + ": 'bev_counts.ticks'");
      e.bev.imagined_ticks =
          jsonValue<uint64_t>(b.at("imagined_ticks"), where + ": 'bev_counts.imagined_ticks'");
    }
  } catch (const nlohmann::json::exception& err) {
    throw InputError(where + ": a field has the wrong type (" + err.what() + ")");
  }
  return e;
}

std::string episodesJsonl(const std::vector<EpisodeRecord>& eps) {
  std::string lines;
  for (const auto& e : eps) lines += episodeJson(e).dump() + "\n";
  return lines;
}

std::vector<EpisodeRecord> episodesFromJsonl(const std::string& text, const std::string& where) {
  std::vector<EpisodeRecord> out;
  std::istringstream lines(text);
  std::string line;
  for (int n = 1; std::getline(lines, line); ++n)
    if (line.find_first_not_of(" \t\r") != std::string::npos)
      out.push_back(episodeFromJson(line, where + ":" + std::to_string(n)));
  return out;
}

std::vector<EpisodeRecord> mergeEpisodes(std::vector<EpisodeRecord> eps, int* repetitions) {
  if (eps.empty()) throw InputError("score: no episodes to merge");
  std::sort(eps.begin(), eps.end(),
            [](const EpisodeRecord& a, const EpisodeRecord& b) { return a.index < b.index; });
  int reps = 0;
  for (size_t i = 0; i < eps.size(); ++i) {
    if (eps[i].suite != eps.front().suite)
      throw InputError("score: the logs mix suites '" + eps.front().suite + "' and '" +
                       eps[i].suite + "'");
    if (i > 0 && eps[i].index == eps[i - 1].index)
      throw InputError("score: episode " + std::to_string(eps[i].index) + " (" + eps[i].agent +
                       " in " + eps[i].town + " at " + eps[i].weather +
                       ") is in two logs: give each shard once");
    reps = std::max(reps, eps[i].repetition + 1);
  }
  if (repetitions) *repetitions = reps;
  return eps;
}

namespace {

// An agent's name in a Markdown table: a pool's '|' escaped.
std::string markdownCell(const std::string& agent) {
  std::string out;
  for (char c : agent) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

}  // namespace

nlohmann::json summaryJson(const std::string& suite, const std::vector<AgentSummary>& s) {
  const auto ms = meanStdJson;
  nlohmann::json agents = nlohmann::json::array();
  for (const auto& a : s) {
    agents.push_back({{"agent", a.agent},
                      {"episodes", a.episodes},
                      {"driving_score", ms(a.driving_score)},
                      {"route_completion", ms(a.route_completion)},
                      {"infraction_penalty", ms(a.infraction_penalty)},
                      {"reward", ms(a.reward)},
                      {"normalized_reward", ms(a.normalized_reward)},
                      {"infractions_per_km", a.infractions_per_km},
                      {"km_driven", a.km_driven},
                      {"mean_speed_mps", a.mean_speed_mps},
                      {"max_speed_mps", a.max_speed_mps},
                      {"over_limit_s", a.over_limit_s},
                      {"step_hz", a.step_hz}});
    if (a.bev.ticks > 0) agents.back()["bev_iou"] = bevIouJson(a.bev);
    // A pooled agent's checkpoints, each alone; its std is their spread.
    if (!a.members.empty()) agents.back()["members"] = summaryJson(suite, a.members)["agents"];
  }
  return {{"suite", suite}, {"agents", agents}};
}

nlohmann::json evalSummary(const std::string& suite, const std::vector<EpisodeRecord>& eps,
                           const std::vector<AgentSummary>& all, int repetitions,
                           std::string* markdown) {
  nlohmann::json j = summaryJson(suite, all);
  std::string md = summaryMarkdown(suite, all);
  std::map<std::string, std::vector<AgentSummary>> cells;
  for (const std::string& cell : gridCells()) {
    std::vector<EpisodeRecord> in;
    for (const auto& e : eps)
      if (e.cell == cell) in.push_back(e);
    if (!in.empty()) cells[cell] = summariseAgents(in, repetitions);
  }
  if (!cells.empty()) {
    j["cells"] = nlohmann::json::object();
    for (const auto& [cell, sum] : cells) j["cells"][cell] = summaryJson(suite, sum)["agents"];
    j["gaps"] = nlohmann::json::object();
    std::ostringstream o;
    o << "\nThe grid: driving score [95 % interval] per cell (t: training, n: new; town then "
         "weather)\n\n| agent | tt | tn | nt | nn |\n|---|---|---|---|---|\n";
    for (const AgentSummary& a : all) {
      const auto ds = [&](const std::string& cell) -> const AgentSummary* {
        if (!cells.count(cell)) return nullptr;
        for (const AgentSummary& s : cells.at(cell))
          if (s.agent == a.agent) return &s;
        return nullptr;
      };
      o << "| " << markdownCell(a.agent);
      char buf[96];
      for (const std::string& cell : gridCells()) {
        const AgentSummary* s = ds(cell);
        if (s)
          std::snprintf(buf, sizeof buf, " | %.1f [%.1f, %.1f]", s->driving_score.mean,
                        s->driving_score.ci95.lo, s->driving_score.ci95.hi);
        else
          std::snprintf(buf, sizeof buf, " | -");
        o << buf;
      }
      o << " |\n";
      const AgentSummary* tt = ds("tt");
      nlohmann::json g = nlohmann::json::object();
      const std::pair<const char*, const char*> gaps[] = {
          {"new_weather", "tn"}, {"new_town", "nt"}, {"new_town_and_weather", "nn"}};
      for (const auto& [name, cell] : gaps)
        if (tt && ds(cell)) g[name] = tt->driving_score.mean - ds(cell)->driving_score.mean;
      j["gaps"][a.agent] = g;
    }
    md += o.str();
  }
  if (markdown) *markdown = md;
  return j;
}

std::string summaryMarkdown(const std::string& suite, const std::vector<AgentSummary>& s) {
  std::ostringstream o;
  o << "Suite `" << suite << "` (mean [95 % bootstrap interval over routes and repetitions])\n\n"
    << "| agent | episodes | driving score | route completion | infraction penalty | reward | "
       "norm. reward | km | step Hz |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  char buf[512];
  std::vector<std::pair<std::string, const AgentSummary*>> rows;
  for (const auto& a : s) {
    if (a.members.empty()) {
      rows.emplace_back(markdownCell(a.agent), &a);
      continue;
    }
    char b[160];
    std::snprintf(b, sizeof b, " (%zu pooled; driving score std across them %.1f)",
                  a.members.size(), a.driving_score.std);
    rows.emplace_back(markdownCell(a.agent) + b, &a);
    for (const auto& m : a.members) rows.emplace_back("&nbsp;&nbsp;" + markdownCell(m.agent), &m);
  }
  for (const auto& [label, ap] : rows) {
    const AgentSummary& a = *ap;
    const auto f = [](const MeanStd& m, const char* fmt) {
      char b[96];
      std::snprintf(b, sizeof b, fmt, m.mean, m.ci95.lo, m.ci95.hi);
      return std::string(b);
    };
    std::snprintf(buf, sizeof buf, "| %s | %d | %s | %s | %s | %s | %s | %.1f | %.0f |\n",
                  label.c_str(), a.episodes, f(a.driving_score, "%.1f [%.1f, %.1f]").c_str(),
                  f(a.route_completion, "%.1f [%.1f, %.1f]").c_str(),
                  f(a.infraction_penalty, "%.3f [%.3f, %.3f]").c_str(),
                  f(a.reward, "%.0f [%.0f, %.0f]").c_str(),
                  f(a.normalized_reward, "%.2f [%.2f, %.2f]").c_str(), a.km_driven, a.step_hz);
    o << buf;
  }
  if (std::any_of(s.begin(), s.end(), [](const AgentSummary& a) { return a.bev.ticks > 0; })) {
    o << "\nDecoded BEV against the ground truth, closed loop (IoU; imagined steps alone in "
         "brackets)\n\n| agent | road | lane marking | vehicle | pedestrian |\n"
         "|---|---|---|---|---|\n";
    for (const auto& a : s) {
      if (a.bev.ticks == 0) continue;
      const std::vector<double> all = a.bev.iou(), im = a.bev.iou(true);
      o << "| " << markdownCell(a.agent);
      for (size_t k = 0; k < all.size(); ++k) {
        std::snprintf(buf, sizeof buf, " | %.3f", all[k]);
        o << buf;
        if (a.bev.imagined_ticks > 0) {
          std::snprintf(buf, sizeof buf, " (%.3f)", im[k]);
          o << buf;
        }
      }
      o << " |\n";
    }
  }
  return o.str();
}

}  // namespace dt
