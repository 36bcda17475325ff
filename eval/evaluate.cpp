#include "eval/evaluate.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <sstream>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "agents/scenario.h"
#include "eval/video.h"
#include "world/bev.h"
#include "world/progress.h"
#include "world/town_catalog.h"
#include "world/weather.h"

namespace dt {

const AgentKind* LearnedAgents::find(const std::string& spec) const {
  for (const AgentKind& k : kinds)
    if (k.matches(spec)) return &k;
  return nullptr;
}

std::vector<std::string> poolMembers(const std::string& spec) {
  if (spec.find('|') == std::string::npos) return {spec};
  const size_t colon = spec.find(':');
  const std::string kind = colon == std::string::npos ? "" : spec.substr(0, colon + 1);
  std::vector<std::string> out;
  std::stringstream ss(spec);
  std::string m;
  while (std::getline(ss, m, '|')) {
    if (m.empty()) throw InputError("--agent '" + spec + "': an empty member between '|'");
    out.push_back(m.rfind(kind, 0) == 0 ? m : kind + m);
  }
  if (out.size() < 2 || spec.back() == '|')
    throw InputError("--agent '" + spec + "': a pool needs two or more members a|b");
  for (size_t i = 0; i < out.size(); ++i)
    for (size_t k = 0; k < i; ++k)
      if (out[i] == out[k]) throw InputError("--agent '" + spec + "': " + out[i] + " twice");
  return out;
}

namespace {

void checkAgentSpec(const std::string& spec, const LearnedAgents& learned) {
  if (spec.rfind("expert:", 0) == 0) {
    const std::string planner = spec.substr(7);
    const auto& names = motionPlanners();
    if (std::find(names.begin(), names.end(), planner) == names.end())
      throw InputError("--agent " + spec + ": unknown planner '" + planner +
                       "'; valid: " + validMotionPlanners());
  } else if (const AgentKind* k = learned.find(spec)) {
    k->check(spec);
  } else {
    std::string others;
    for (const AgentKind& k : learned.kinds) others += ", or " + k.usage;
    throw InputError("--agent '" + spec +
                     "': valid agents are expert:<planner> with planner one of " +
                     validMotionPlanners() + others + " (a|b pools several)");
  }
}

}  // namespace

std::vector<std::string> parseAgentSpecs(const std::string& specs, const LearnedAgents& learned) {
  std::vector<std::string> out;
  std::stringstream ss(specs);
  std::string spec;
  while (std::getline(ss, spec, ',')) {
    for (const std::string& m : poolMembers(spec)) checkAgentSpec(m, learned);
    out.push_back(spec);
  }
  if (out.empty()) throw InputError("--agent: give at least one agent, e.g. expert:rrtconnect");
  return out;
}

namespace {

// A suite entry's scene for one repetition: its weather and route seed, and
// a traffic level scaled to the town (so many per km of its roads, or of its
// lanes). Every agent meets the identical episode: same route, same seeds.
ScenarioSpec entryScene(const Suite& suite, const SuiteEntry& e, const Town& town, int rep) {
  ScenarioSpec ss = suite.scene;
  ss.weather = e.weather;
  ss.route_seed = e.route_seed;
  const TownStats st = town.stats();
  const double km = (e.per_lane_km ? st.lane_length_m : st.road_length_m) / 1000;
  if (e.vehicles_per_km >= 0) ss.vehicles = static_cast<int>(std::lround(e.vehicles_per_km * km));
  if (e.walkers_per_km >= 0) ss.walkers = static_cast<int>(std::lround(e.walkers_per_km * km));
  ss.repetition = rep;
  return ss;
}

// One episode of the run: the agent `spec` (a driver's spec) on a suite
// entry's repetition; `video_name` its MP4's name under outputs.video_dir.
struct EpisodeJob {
  const Suite& suite;
  const SuiteEntry& entry;
  TownPtr town;
  int rep;
  const std::string& spec;
  std::string video_name;
};

// Drives it through the Episode loop with the monitors as sinks;
// `on_tick(ticks so far, the episode's tick limit)` after every tick. The record's agent, member
// and index are the caller's.
EpisodeRecord driveEpisode(const EpisodeJob& job, const LearnedAgents& learned,
                           const EvalOutputs& outputs,
                           const std::function<void(uint64_t, uint64_t)>& on_tick) {
  const SuiteEntry& e = job.entry;
  const TownPtr& town = job.town;
  const std::string& spec = job.spec;
  const ScenarioSpec ss = entryScene(job.suite, e, *town, job.rep);
  Scenario sc(town, ss);
  World& w = sc.world();
  const Route& route = sc.route();
  std::unique_ptr<Agent> agent;
  Expert* expert = nullptr;
  if (spec.rfind("expert:", 0) == 0) {
    auto x = std::make_unique<Expert>(*town, route, sc.expertOptions(spec.substr(7)));
    expert = x.get();
    agent = std::move(x);
  } else {
    agent = learned.find(spec)->make(spec, town, route, &sc);
  }
  RouteMonitor mon(*town, route);
  mon.markParked(sc.parkedIds());
  RewardMonitor rew(*town, route, mon);
  uint64_t max_ticks = mon.tickLimit(w.config().tick_s);
  if (job.suite.max_seconds > 0)
    max_ticks =
        std::min(max_ticks, static_cast<uint64_t>(job.suite.max_seconds / w.config().tick_s));
  SpeedMonitor speed(*town);
  std::vector<EpisodeSink*> sinks{&mon, &rew, &speed};
  std::unique_ptr<VideoSink> video;
  std::string video_path;
  if (!outputs.video_dir.empty()) {
    video_path = (std::filesystem::path(outputs.video_dir) / job.video_name).string();
    video = std::make_unique<VideoSink>(video_path, town, route, *agent);
    sinks.push_back(video.get());
  }
  std::unique_ptr<BevIouSink> bev;
  if (outputs.bev_iou && !expert) {
    bev = std::make_unique<BevIouSink>(town, *agent);
    sinks.push_back(bev.get());
  }
  if (EpisodeSink* o = agent->observer()) sinks.push_back(o);
  sinks.insert(sinks.end(), outputs.sinks.begin(), outputs.sinks.end());
  const auto t0 = std::chrono::steady_clock::now();
  Episode episode(w, {sc.ego(), agent.get()}, sc.others(), sinks, max_ticks, sc.controllers());
  EpisodeRecord rec;
  try {
    episode.begin();
    while (!episode.done()) {
      episode.step();
      on_tick(episode.result().ticks, max_ticks);
    }
  } catch (const AgentError& err) {
    // A user's agent failed: this episode ends here, the others go on.
    rec.error = err.what();
  }
  episode.end();
  rec.suite = job.suite.name;
  rec.town = e.town;
  rec.weather = e.weather;
  rec.repetition = job.rep;
  rec.route_seed = e.route_seed;
  rec.log = mon.log();
  rec.score = scoreRoute(rec.log);
  rec.speed = speed.stats();
  rec.reward = rew.total();
  rec.normalized_reward = rew.normalized();
  rec.ticks = episode.result().ticks;
  rec.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rec.end_reason = !rec.error.empty()        ? "agent error"
                   : mon.endReason().empty() ? "tick limit"
                                             : mon.endReason();
  rec.parked = sc.parkedCars();
  rec.vehicles = sc.trafficVehicles();
  rec.walkers = ss.walkers;
  rec.cell = e.cell;
  if (expert) rec.plan_times = expert->planTimes();
  rec.video = video_path;
  if (bev) rec.bev = bev->result();
  return rec;
}

}  // namespace

uint64_t episodeShard(uint64_t k, uint64_t drivers, uint64_t shards) {
  return (k / drivers + k % drivers) % shards;
}

std::vector<EpisodeRecord> evaluate(const Suite& suite, const std::vector<std::string>& agents,
                                    int repetitions, const LearnedAgents& learned,
                                    const EvalOutputs& outputs) {
  if (outputs.shards < 1 || outputs.shard < 0 || outputs.shard >= outputs.shards)
    throw InputError("--shard " + std::to_string(outputs.shard) + "/" +
                     std::to_string(outputs.shards) + ": give I/N with 0 <= I < N");
  // A pooled agent's members each drive every episode: the drivers, in order.
  struct Driver {
    std::string agent, spec, member;
  };
  std::vector<Driver> drivers;
  for (const std::string& a : agents) {
    const auto members = poolMembers(a);
    for (const std::string& m : members) drivers.push_back({a, m, members.size() > 1 ? m : ""});
  }
  const uint64_t all = suite.entries.size() * static_cast<uint64_t>(repetitions) * drivers.size();
  const auto shards = static_cast<uint64_t>(outputs.shards);
  const auto mine_of = [&](uint64_t k) {
    return episodeShard(k, drivers.size(), shards) == static_cast<uint64_t>(outputs.shard);
  };
  // Every route drawn first: a suite that cannot be routed fails before any
  // episode is driven, not after hours of them.
  std::map<std::string, TownPtr> towns;
  for (size_t i = 0; i < suite.entries.size(); ++i) {
    const SuiteEntry& e = suite.entries[i];
    if (!towns.count(e.town)) towns[e.town] = makeTown(e.town);
    const ScenarioSpec ss = entryScene(suite, e, *towns[e.town], 0);
    const RoutePlanner planner(*towns[e.town]);
    try {
      planner.random(ss.min_route_m, ss.max_route_m, ss.route_seed);
    } catch (const NoRoute&) {
      const auto [lo, hi] = planner.lengthRange();
      throw InputError(fmt::format(
          "suite {}: entry {} ({} at {}, route seed {}) asks for a route of {:.0f}-{:.0f} m, and "
          "{} has none; routes between its spawn points run {:.0f}-{:.0f} m (route_length_m)",
          suite.name, i, e.town, e.weather, e.route_seed, ss.min_route_m, ss.max_route_m, e.town,
          lo, hi));
    }
  }
  // A resumed run: the episodes of this shard already finished, by index.
  std::map<uint64_t, const EpisodeRecord*> finished;
  for (const EpisodeRecord& f : outputs.finished) {
    if (!mine_of(f.index)) continue;
    if (f.index >= all)
      throw InputError(
          fmt::format("episode {} ({} in {}) is not in this evaluation of {} episodes: the results "
                      "resumed from are of another evaluation",
                      f.index, f.agent, f.town, all));
    finished[f.index] = &f;
  }
  // Progress: the episodes this process drives, and an ETA from the mean so far.
  uint64_t mine = 0;
  for (uint64_t k = 0; k < all; ++k) mine += mine_of(k);
  mine -= finished.size();
  if (!finished.empty())
    spdlog::info("resuming: {} episode(s) of this run already finished, {} to drive",
                 finished.size(), mine);
  ProgressBar bar(static_cast<double>(mine), "episode", "ticks/s");
  uint64_t ticks_done = 0, index = 0, driven = 0;
  std::map<std::string, int> routes_seen;
  std::vector<EpisodeRecord> out;
  for (const SuiteEntry& e : suite.entries) {
    const int route_index = routes_seen[e.town + "_" + e.weather]++;
    for (int rep = 0; rep < repetitions; ++rep)
      for (size_t ai = 0; ai < drivers.size(); ++ai) {
        const uint64_t k = index++;
        if (!mine_of(k)) continue;
        const Driver& d = drivers[ai];
        const std::string name = outputs.names.count(d.agent) ? outputs.names.at(d.agent) : d.agent;
        if (const auto f = finished.find(k); f != finished.end()) {
          const EpisodeRecord& r = *f->second;
          const int walkers = entryScene(suite, e, *towns[e.town], rep).walkers;
          if (r.suite != suite.name || r.agent != name || r.member != d.member ||
              r.town != e.town || r.weather != e.weather || r.repetition != rep ||
              r.route_seed != e.route_seed || r.cell != e.cell || r.walkers != walkers)
            throw InputError(fmt::format(
                "episode {} of the results resumed from is {} in {} at {} (repetition {}, route "
                "seed {}, {} walkers); this run's is {} in {} at {} (repetition {}, route seed "
                "{}, {} walkers): they are of another evaluation",
                k, r.agent, r.town, r.weather, r.repetition, r.route_seed, r.walkers, name, e.town,
                e.weather, rep, e.route_seed, walkers));
          out.push_back(r);
          continue;
        }
        const EpisodeJob job{suite,
                             e,
                             towns[e.town],
                             rep,
                             d.spec,
                             std::to_string(ai) + "_" + e.town + "_" + e.weather + "_r" +
                                 std::to_string(rep) + "_" + std::to_string(route_index) + ".mp4"};
        const double done = static_cast<double>(driven);
        EpisodeRecord rec = driveEpisode(job, learned, outputs, [&](uint64_t t, uint64_t limit) {
          bar.update(done + std::min(0.99, static_cast<double>(t) / static_cast<double>(limit)),
                     static_cast<double>(ticks_done + t));
        });
        if (!rec.error.empty()) {
          bar.clear();
          spdlog::error("{}", rec.error);
        }
        rec.index = k;
        rec.agent = name;
        rec.member = d.member;
        ticks_done += rec.ticks;
        ++driven;
        bar.update(static_cast<double>(driven), static_cast<double>(ticks_done));
        bar.clear();
        spdlog::info(
            "[{}/{}, ETA {}] {} in {} at {} (route {}, repetition {}): driving score "
            "{:.1f}, route {:.1f} %, {}, {} ticks in {:.1f} s",
            driven, mine, bar.eta(), d.spec, e.town, e.weather, route_index, rep,
            rec.score.driving_score, rec.score.route_completion, rec.end_reason, rec.ticks,
            rec.wall_s);
        if (outputs.on_episode) outputs.on_episode(rec);
        out.push_back(std::move(rec));
      }
  }
  return out;
}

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
      try {
        out = need(key).get<std::decay_t<decltype(out)>>();
      } catch (const nlohmann::json::exception& err) {
        throw InputError(where + ": '" + key + "' has the wrong type (" + err.what() + ")");
      }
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
      e.bev.ticks = b.at("ticks").get<uint64_t>();
      e.bev.imagined_ticks = b.at("imagined_ticks").get<uint64_t>();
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
