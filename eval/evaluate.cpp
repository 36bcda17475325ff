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
#include "world/towns/town_catalog.h"
#include "world/util/progress.h"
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
  EpisodeParts parts{ss, town, sc, episode, *agent, mon, rew, spec};
  try {
    episode.begin();
    if (outputs.on_begin) outputs.on_begin(parts);
    while (!episode.done()) {
      episode.step();
      if (outputs.on_tick) outputs.on_tick(parts);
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
  rec.end_reason = !rec.error.empty() ? "agent error" : mon.outcome();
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

}  // namespace dt
