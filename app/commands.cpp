#include "app/commands.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "agents/collect/collect.h"
#include "agents/dataset/dataset.h"
#include "app/bridge/eval_run.h"
#include "app/bridge/registry.h"
#include "app/mpi.h"
#include "app/python_run.h"
#include "bench/sim_bench.h"
#include "bench/soak.h"
#include "eval/compare.h"
#include "eval/evaluate.h"
#include "eval/imagine_baselines.h"
#include "eval/leaderboard.h"
#include "learning/agent/mile_policy.h"
#include "learning/bench_learning.h"
#include "learning/bev_eval.h"
#include "learning/config/mile_config.h"
#include "learning/trainer.h"
#include "planners/motion.h"
#include "world/bev.h"
#include "world/opendrive/opendrive.h"
#include "world/rig.h"
#include "world/towns/town_catalog.h"
#include "world/towns/town_map.h"
#include "world/util/chart.h"
#include "world/util/io.h"
#include "world/vehicle.h"
#include "world/weather.h"

namespace dt::app {

using nlohmann::json;

void writeJson(const std::string& path, const json& j) { writeFileAtomic(path, j.dump(2) + "\n"); }

namespace {

// "I/N" with 0 <= I < N; throws InputError naming the value.
void parseShard(const std::string& text, int& shard, int& shards) {
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no /");
    size_t used = 0;
    shard = std::stoi(text.substr(0, slash), &used);
    if (used != slash) throw std::invalid_argument("junk");
    shards = std::stoi(text.substr(slash + 1), &used);
    if (used != text.size() - slash - 1) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    throw InputError("--shard '" + text + "': give I/N, e.g. 0/4");
  }
  if (shards < 1 || shard < 0 || shard >= shards)
    throw InputError("--shard '" + text + "': give I/N with 0 <= I < N");
}

json townJson(const Town& t) {
  const auto s = t.stats();
  const std::string split = townSplit(t.name());
  const Vec2 size = t.maxCorner() - t.minCorner();
  return {{"name", t.name()},
          {"seed", t.seed()},
          {"style", t.style()},
          {"split", split.empty() ? json(nullptr) : json(split)},
          {"road_length_m", std::round(s.road_length_m * 10) / 10},
          {"lane_length_m", std::round(s.lane_length_m * 10) / 10},
          {"lanes", s.lanes},
          {"junctions", s.junctions},
          {"signalized_junctions", s.signalized_junctions},
          {"roundabouts", s.roundabouts},
          {"crosswalks", s.crosswalks},
          {"buildings", s.buildings},
          {"strongly_connected", s.strongly_connected},
          {"spawn_points", s.spawn_points},
          {"vehicle_spawn_points", t.vehicleSpawns().size()},
          {"walker_spawn_points", t.walkerSpawns().size()},
          {"traffic_lights", t.lights().size()},
          {"stop_signs", t.stopSigns().size()},
          {"props", t.props().size()},
          {"extent_m", {std::round(size.x()), std::round(size.y())}}};
}

json benchJson(const SimBenchResult& r) {
  return {{"town", r.town},
          {"ticks", r.ticks},
          {"ticks_per_s", r.ticks_per_s},
          {"realtime_factor", r.realtime_factor},
          {"bullet_baseline_ticks_per_s", r.bullet_baseline_ticks_per_s},
          {"ratio", r.ratio},
          {"episode_ticks_per_s", r.episode_ticks_per_s},
          {"vehicles", r.vehicles},
          {"walkers", r.walkers},
          {"tick_s", r.tick_s},
          {"substeps", r.substeps},
          {"weather", r.weather},
          {"mean_vehicle_speed", r.mean_speed},
          {"contact_events", r.contact_events}};
}

}  // namespace

int listItems(const std::string& what, const std::string& json_path) {
  const json items = registryItems(what);
  for (const auto& it : items) {
    std::string split = it["split"].is_null() ? "" : it["split"].get<std::string>();
    std::printf("%-16s %-6s %s\n", it["name"].get<std::string>().c_str(), split.c_str(),
                it["description"].get<std::string>().c_str());
  }
  if (!json_path.empty()) writeJson(json_path, {{"items", items}});
  return 0;
}

int townCommand(const std::string& name, const std::string& seed, const std::string& map_path,
                const std::string& json_path, const MapOptions& map, const std::string& xodr_path) {
  std::optional<uint64_t> s;
  if (!xodr_path.empty()) prepareOutputFile(xodr_path, "--xodr");
  if (!seed.empty()) s = parseSeed(seed);
  auto t0 = std::chrono::steady_clock::now();
  TownPtr town = makeTown(name, s);
  const double gen_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  json j = townJson(*town);
  spdlog::info("generated {} in {:.0f} ms", town->name(), gen_ms);
  std::cout << j.dump(2) << "\n";
  if (!map_path.empty()) {
    writeTownMap(*town, map_path, map);
    spdlog::info("map written to {}", map_path);
  }
  if (!xodr_path.empty()) {
    odr::exportOpenDrive(*town, xodr_path);
    spdlog::info("OpenDRIVE written to {}", xodr_path);
  }
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

int benchSoak(const BenchSoakArgs& a) {
  const SoakOptions& o = a.o;
  const SoakResult r = runSoak(o);
  const json j = r.json();
  std::printf("soak: %zu episodes of %s by %s in %.0f s\n", r.rss_mb.size(), o.suite.c_str(),
              o.agent.c_str(), r.wall_s);
  std::printf("  resident memory  %8.1f MB after the first, %.1f MB after the last\n",
              j["rss_first_mb"].get<double>(), j["rss_last_mb"].get<double>());
  std::printf("  growth           %8.2f MB (%.1f kB an episode)\n", r.growthMb(),
              j["rss_growth_per_episode_kb"].get<double>());
  std::printf("  heap in use      %8.1f MB after the first, %.1f MB after the last (%+.2f MB)\n",
              r.heap_mb.empty() ? 0 : r.heap_mb.front(), r.heap_mb.empty() ? 0 : r.heap_mb.back(),
              r.heapGrowthMb());
  std::printf("  step rate        %8.1f ticks/s in the first tenth, %.1f in the last\n",
              j["steps_per_s_first"].get<double>(), j["steps_per_s_last"].get<double>());
  std::printf("  non-finite       %8llu of %llu ticks, %d episodes' figures\n",
              static_cast<unsigned long long>(r.nan_ticks),
              static_cast<unsigned long long>(r.ticks), r.nan_episodes);
  if (!a.json.empty()) writeJson(a.json, j);
  return 0;
}

int benchSim(const BenchSimArgs& a) {
  SimBenchOptions o = a.o;
  o.weather = weatherByName(o.weather).name;  // InputError lists the weathers
  const auto r = runSimBench(o);
  std::printf("bench sim: %s in %s, %d vehicles + %d walkers, %d ticks of %.2f s (%d substeps)\n",
              r.town.c_str(), r.weather.c_str(), r.vehicles, r.walkers, r.ticks, r.tick_s,
              r.substeps);
  std::printf("  world tick          %8.1f ticks/s  (%.1fx real time)\n", r.ticks_per_s,
              r.realtime_factor);
  std::printf("  raw Bullet baseline %8.1f ticks/s\n", r.bullet_baseline_ticks_per_s);
  std::printf("  ratio               %8.3f\n", r.ratio);
  std::printf("  whole episode steps %8.1f ticks/s  (the drivers, walkers and the world tick)\n",
              r.episode_ticks_per_s);
  std::printf("  mean vehicle speed  %8.2f m/s, %d contact events\n", r.mean_speed,
              r.contact_events);
  if (!a.json.empty()) writeJson(a.json, benchJson(r));
  return 0;
}

int benchFork(const BenchForkArgs& a) {
  const ForkBenchResult r = runForkBench(a.o);
  std::printf("bench fork: suite %s, %s in %s, %d traffic vehicles + %d walkers\n", r.suite.c_str(),
              r.town.c_str(), r.weather.c_str(), r.vehicles, r.walkers);
  std::printf("  %8s %10s %10s %12s %10s\n", "tick", "fork ms", "tick ms", "fork/tick", "state kB");
  json fork = json::object(), tick = json::object(), kb = json::object(), ratio = json::object();
  for (const auto& [at, ms] : r.fork_ms) {
    const double t = r.tick_ms.at(at);
    std::printf("  %8d %10.2f %10.2f %12.1f %10.1f\n", at, ms, t, ms / t, r.state_kb.at(at));
    const std::string k = std::to_string(at);
    fork[k] = ms;
    tick[k] = t;
    kb[k] = r.state_kb.at(at);
    ratio[k] = ms / t;
  }
  const double last_tick = r.tick_ms.rbegin()->second;
  std::printf("  save %.2f ms, restore in place %.2f ms (%.1f ticks), scene rebuilt %.2f ms\n",
              r.save_ms, r.restore_ms, r.restore_ms / last_tick, r.rebuild_ms);
  std::printf("  a fork holds %.2f MB; bit exact over %d ticks: %s\n", r.fork_mb, r.exact_ticks,
              r.bit_exact ? "yes" : "NO");
  if (!a.json.empty())
    writeJson(a.json, {{"suite", r.suite},
                       {"town", r.town},
                       {"weather", r.weather},
                       {"vehicles", r.vehicles},
                       {"walkers", r.walkers},
                       {"fork_ms", fork},
                       {"tick_ms", last_tick},
                       {"tick_ms_at", tick},
                       {"fork_per_tick", ratio},
                       {"state_kb", kb},
                       {"save_ms", r.save_ms},
                       {"restore_ms", r.restore_ms},
                       {"rebuild_ms", r.rebuild_ms},
                       {"fork_mb", r.fork_mb},
                       {"bit_exact", r.bit_exact},
                       {"exact_ticks", r.exact_ticks}});
  return r.bit_exact ? 0 : 1;
}

int imagineCommand(const ImagineArgs& a) {
  MileAgents mile;
  LearnedAgents kinds = mile.kinds();
  kinds.kinds.push_back(imagineBaselines());
  ImagineRequest r = a.r;
  r.agents = parseAgentSpecs(a.agents, kinds);
  r.branches.clear();
  std::stringstream list(a.branches);
  for (std::string b; std::getline(list, b, ',');)
    if (!b.empty()) r.branches.push_back(b);
  const json j = runImagine(r, kinds);
  std::printf("imagine: suite %s, a fork every %.1f s, %d model steps a branch\n",
              j["suite"].get<std::string>().c_str(), r.every_s, r.horizon);
  for (const json& ag : j["agents"]) {
    const json& s = ag["action_sensitivity"];
    std::printf("  %s: %d forks, action sensitivity %.3f [%.3f, %.3f]\n",
                ag["agent"].get<std::string>().c_str(), ag["forks"].get<int>(),
                s["mean"].get<double>(), s["ci95"][0].get<double>(), s["ci95"][1].get<double>());
    std::printf("    %-8s %8s %8s %8s %8s %8s  (IoU, VPQ at the last step)\n", "branch", "road",
                "vehicle", "walker", "lights", "VPQ");
    for (const auto& [b, v] : ag["branches"].items()) {
      const auto last = [&](const char* c) {
        const json& steps = v["iou"][c];
        return steps.empty() ? 0.0 : steps.back()["mean"].get<double>();
      };
      const json& vpq = v["vpq_vehicle"];
      const std::string q = vpq.empty() || vpq.back()["mean"].is_null()
                                ? "-"
                                : fmt::format("{:.3f}", vpq.back()["mean"].get<double>());
      std::printf("    %-8s %8.3f %8.3f %8.3f %8.3f %8s\n", b.c_str(), last("road"),
                  last("vehicle"), last("pedestrian"), last("lights"), q.c_str());
    }
  }
  if (!a.json.empty()) writeJson(a.json, j);
  return 0;
}

int evalCommand(const EvalArgs& a) {
  int shard = 0, shards = 1;
  parseShard(a.shard, shard, shards);
  MileAgents mile;
  LearnedAgents kinds = mile.kinds();
  if (a.agents.find("python:") != std::string::npos) kinds.kinds.push_back(embeddedPythonAgents());
  EvalRequest r = a.r;
  r.agents = parseAgentSpecs(a.agents, kinds);
  // Under mpirun each rank takes its share of this shard (as collect) and
  // rank 0 merges every rank's episodes into the one run's files.
  MpiSession mpi;
  bool gathered = false;  // this rank reached the gather (where a failed rank is told)
  if (mpi.size() > 1) {
    shard = shard * mpi.size() + mpi.rank();
    shards *= mpi.size();
    spdlog::set_pattern("[%H:%M:%S.%e] [rank " + std::to_string(mpi.rank()) + "] [%^%l%$] %v");
    r.journal = "episodes.partial.rank" + std::to_string(mpi.rank()) + ".jsonl";
    r.gather = [&mpi, &gathered](std::vector<EpisodeRecord> eps) {
      gathered = true;
      if (mpi.maxOverRanks(0)) throw std::runtime_error("another MPI rank failed (see its log)");
      std::vector<EpisodeRecord> all;
      for (const std::string& text : mpi.gather(episodesJsonl(eps))) {
        std::vector<EpisodeRecord> rank = episodesFromJsonl(text, "an MPI rank's episodes");
        all.insert(all.end(), rank.begin(), rank.end());
      }
      return all.empty() ? all : mergeEpisodes(std::move(all), nullptr);
    };
  }
  r.shard = shard;
  r.shards = shards;
  std::string md;
  json j;
  try {
    j = runEval(r, kinds, &md);
  } catch (...) {
    kinds = {};
    finishPython();
    if (mpi.size() > 1 && !gathered) mpi.maxOverRanks(1);  // the others stop too
    throw;
  }
  kinds = {};  // the Python agents' kinds go before their interpreter
  finishPython();
  if (j.is_null()) return 0;  // an MPI rank other than 0: rank 0 reports
  std::cout << md;
  if (!a.json.empty()) writeJson(a.json, j);
  return 0;
}

namespace {

// A --log file's text; throws InputError naming the command and the file.
std::string readLog(const std::string& path, const char* command) {
  try {
    return readFile(path);
  } catch (const InputError& e) {
    const std::string why = e.what();  // "cannot read PATH: reason" or "PATH: is a folder..."
    const size_t at = why.find(path);
    throw InputError(std::string(command) + ": cannot read --log " + path +
                     (at == std::string::npos ? ": " + why : why.substr(at + path.size())));
  }
}

}  // namespace

int compareCommand(const CompareArgs& a) {
  if (a.logs.size() != 2) throw InputError("compare: give --log A --log B");
  std::vector<std::vector<EpisodeFigures>> logs;
  for (const std::string& path : a.logs)
    logs.push_back(parseEpisodes(readLog(path, "compare"), path));
  const Comparison c = compareEpisodes(logs[0], logs[1], a.agent_a, a.agent_b);
  std::cout << comparisonMarkdown(c);
  if (!a.json.empty()) writeJson(a.json, comparisonJson(c));
  return 0;
}

int scoreCommand(const ScoreArgs& a) {
  if (a.logs.empty()) throw InputError("score: give --log FILE (one or more)");
  std::vector<RouteLog> routes;
  std::vector<EpisodeRecord> episodes;
  for (const std::string& path : a.logs) {
    const std::string text = readLog(path, "score");
    const std::vector<RouteLog> r = parseRouteLog(text, path);
    routes.insert(routes.end(), r.begin(), r.end());
    if (a.summary.empty()) continue;
    const std::vector<EpisodeRecord> e = episodesFromJsonl(text, path);
    episodes.insert(episodes.end(), e.begin(), e.end());
  }
  if (!a.summary.empty()) {
    // Shards back in the unsharded order: eval's own summary, to the byte.
    int repetitions = 1;
    const std::vector<EpisodeRecord> merged = mergeEpisodes(std::move(episodes), &repetitions);
    writeJson(a.summary, evalSummary(merged.front().suite, merged,
                                     summariseAgents(merged, repetitions), repetitions, nullptr));
  }
  const std::string json_path = a.json;
  const LeaderboardSummary s = summarise(routes);
  const auto ms = meanStdJson;
  json per = json::array();
  for (const auto& r : s.routes)
    per.push_back({{"driving_score", r.driving_score},
                   {"route_completion", r.route_completion},
                   {"infraction_penalty", r.infraction_penalty}});
  json j = {{"driving_score", ms(s.driving_score)},
            {"route_completion", ms(s.route_completion)},
            {"infraction_penalty", ms(s.infraction_penalty)},
            {"routes", per},
            {"km_driven", s.km_driven},
            {"infractions_per_km", s.infractions_per_km}};
  std::printf(
      "%zu routes, %.2f km: driving score %.2f +- %.2f, route completion %.2f +- %.2f, "
      "infraction penalty %.3f +- %.3f\n",
      s.routes.size(), s.km_driven, s.driving_score.mean, s.driving_score.std,
      s.route_completion.mean, s.route_completion.std, s.infraction_penalty.mean,
      s.infraction_penalty.std);
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

int collectCommand(const CollectArgs& a) {
  CollectOptions o = a.o;
  o.towns = resolveTowns(a.towns);
  o.weathers = resolveWeathers(a.weathers);
  if (o.scene.parked_every_m > 0 && o.scene.parked_per_km >= 0)
    throw InputError("--parked-every and --parked-per-km: give one of them, not both");
  MileAgents drivers;
  if (!o.learner.empty()) {
    const LearnedAgents learned = drivers.kinds();
    const AgentKind& mile = learned.kinds.front();
    if (!mile.matches(o.learner))
      throw InputError("--learner '" + o.learner + "': give " + mile.usage);
    mile.check(o.learner);
    o.make_learner = [learned, spec = o.learner](const TownPtr& town, const Route& route) {
      return learned.kinds.front().make(spec, town, route, nullptr);
    };
  }
  parseShard(a.shard, o.shard, o.shards);
  // Under mpirun each rank takes its share of this shard: episodes k with
  // k % (N K) == I K + rank. Rank 0 writes the manifest once all are done.
  MpiSession mpi;
  if (mpi.size() > 1) {
    o.shard = o.shard * mpi.size() + mpi.rank();
    o.shards *= mpi.size();
    o.write_manifest = false;
    spdlog::set_pattern("[%H:%M:%S.%e] [rank " + std::to_string(mpi.rank()) + "] [%^%l%$] %v");
  }
  spdlog::info("collecting {} episode(s) (shard {}/{}) into {}", o.episodes, o.shard, o.shards,
               o.out);
  CollectResult r;
  std::exception_ptr failed;
  bool bad_input = false;  // refused before anything was written: leave the manifest alone
  try {
    r = collect(o);
  } catch (const InputError&) {
    failed = std::current_exception();
    bad_input = true;
  } catch (...) {
    failed = std::current_exception();
  }
  if (mpi.size() > 1) {
    const int any_failed = mpi.maxOverRanks(failed ? 1 : 0);  // every rank is done here
    if (mpi.rank() == 0 && !bad_input) writeCollectManifest(o);
    if (!failed && any_failed) throw std::runtime_error("another MPI rank failed (see its log)");
  }
  if (failed) std::rethrow_exception(failed);
  const double busy = r.physics_s + r.agents_s + r.render_s + r.labels_s + r.write_s;
  auto share = [&](double x) { return busy > 0 ? x / busy : 0.0; };
  json j = {
      {"episodes", r.episodes},
      {"files", r.files},
      {"skipped", r.skipped},
      {"discarded", r.discarded},
      {"frames", r.frames},
      {"usable_frames", r.usable_frames},
      {"ticks_per_s", r.wall_s > 0 ? r.frames / r.wall_s : 0.0},
      {"bytes_per_frame", r.frames ? static_cast<double>(r.bytes) / r.frames : 0.0},
      {"physics", share(r.physics_s)},
      {"agents", share(r.agents_s)},
      {"render", share(r.render_s)},
      {"labels", share(r.labels_s)},
      {"write", share(r.write_s)},
      {"wall_s", r.wall_s},
      {"steer_noise_share", r.ego_ticks ? static_cast<double>(r.noised_ticks) / r.ego_ticks : 0.0},
      {"learner_share", r.ego_ticks ? static_cast<double>(r.learner_ticks) / r.ego_ticks : 0.0},
      {"learner_takeovers", r.takeovers},
      {"branch_files", r.branch_files},
      {"branch_frames", r.branch_frames}};
  if (o.steer_noise > 0)
    std::printf("steering noise on %.1f%% of the ego's ticks\n",
                100.0 * j["steer_noise_share"].get<double>());
  if (!o.learner.empty())
    std::printf("the learner drove %.1f%% of the ego's ticks (%llu takeovers)\n",
                100.0 * j["learner_share"].get<double>(),
                static_cast<unsigned long long>(r.takeovers));
  if (o.branches > 0)
    std::printf("%d branch file(s), %llu frames\n", r.branch_files,
                static_cast<unsigned long long>(r.branch_frames));
  std::printf(
      "collected %d episode(s) (%d already there), %llu frames (%llu usable, %d of %d file(s) "
      "discarded), %.1f frames/s, %.0f bytes/frame\n"
      "time: physics %.0f%%, agents %.0f%%, render %.0f%%, labels %.0f%%, write %.0f%%\n",
      r.episodes, r.skipped, static_cast<unsigned long long>(r.frames),
      static_cast<unsigned long long>(r.usable_frames), r.discarded, r.files,
      j["ticks_per_s"].get<double>(), j["bytes_per_frame"].get<double>(), 100 * share(r.physics_s),
      100 * share(r.agents_s), 100 * share(r.render_s), 100 * share(r.labels_s),
      100 * share(r.write_s));
  if (!a.json.empty()) writeJson(a.json, j);
  return 0;
}

int datasetVerify(const std::string& dir, const std::string& json_path) {
  const VerifyResult v = verifyDataset(dir);
  json bad = json::array();
  for (const auto& [file, why] : v.bad) {
    bad.push_back({{"file", file}, {"reason", why}});
    std::printf("BAD %s: %s\n", file.c_str(), why.c_str());
  }
  std::printf("%s: %d episode(s), %llu usable frames, %zu bad\n", dir.c_str(), v.episodes,
              static_cast<unsigned long long>(v.frames), v.bad.size());
  if (!json_path.empty())
    writeJson(json_path,
              {{"ok", v.ok()}, {"episodes", v.episodes}, {"frames", v.frames}, {"bad", bad}});
  return v.ok() ? 0 : 1;
}

int datasetStatsCommand(const std::string& dir, const std::string& json_path,
                        const std::string& plots_dir) {
  namespace fs = std::filesystem;
  if (!plots_dir.empty()) prepareOutputDir(plots_dir, "--plots");
  json j = datasetStats(dir);
  if (!plots_dir.empty()) {  // the figures first, then their chart
    const std::string data = (fs::path(plots_dir) / "stats.json").string();
    writeJson(data, j);
    const std::string stem = (fs::path(plots_dir) / "stats").string();
    if (drawChartsOrWarn({datasetStatsChart(j, stem)},
                         "draw them later with `dreamtown plot " + data + "`"))
      j["plots"] = stem + ".png";  // and its .svg beside it
  }
  std::printf("%s: %d episode(s) (%zu discarded), %llu usable frames of %llu\n", dir.c_str(),
              j["episodes"].get<int>(), j["discarded"].size(),
              static_cast<unsigned long long>(j["frames"].get<uint64_t>()),
              static_cast<unsigned long long>(j["ticks"].get<uint64_t>()));
  for (const char* k : {"frames_per_town", "frames_per_weather", "bev_class_frequency", "commands"})
    std::printf("  %s: %s\n", k, j[k].dump().c_str());
  std::printf("  mean speed %.2f m/s, mean steering %.3f, mean acceleration %.3f\n",
              j["speed"]["mean"].get<double>(), j["steering"]["mean"].get<double>(),
              j["acceleration"]["mean"].get<double>());
  std::printf(
      "  at rest (<= 0.5 m/s): %.1f %% of frames, the expert accelerates from %llu of %llu\n",
      100 * j["at_rest"]["share"].get<double>(),
      static_cast<unsigned long long>(j["at_rest"]["accelerating"].get<uint64_t>()),
      static_cast<unsigned long long>(j["at_rest"]["frames"].get<uint64_t>()));
  if (j.contains("plots")) {
    const std::string png = j["plots"].get<std::string>();
    std::printf("  plots: %s, %s.svg\n", png.c_str(), png.substr(0, png.size() - 4).c_str());
  }
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

// The charts of one path given to `plot`, into `out` (empty: beside it).
std::vector<Chart> chartsOf(const std::string& path, const std::string& out) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  if (!fs::exists(p)) throw InputError("plot: '" + path + "' does not exist");
  const std::string dir = !out.empty() ? out
                          : fs::is_directory(p)
                              ? path
                              : (p.parent_path().empty() ? "." : p.parent_path().string());
  const char* kinds =
      "valid: a training run (holds metrics.jsonl), an eval --out folder (holds summary.json), "
      "a summary JSON (eval --json, score --summary) or a dataset stats JSON (dataset stats "
      "--json)";
  std::string file = path;
  if (fs::is_directory(p)) {
    if (fs::exists(p / "metrics.jsonl")) {
      Chart c = curvesChart(path);
      if (c.panels.empty()) throw InputError("plot: " + path + "/metrics.jsonl has no lines yet");
      c.stem = (fs::path(dir) / "curves").string();
      return {c};
    }
    if (!fs::exists(p / "summary.json"))
      throw InputError("plot: '" + path + "' is neither of the folders charts come from; " + kinds);
    file = (p / "summary.json").string();
  }
  json j;
  try {
    j = json::parse(readFile(file));
  } catch (const json::exception& e) {
    throw InputError("plot: " + file + " is not JSON (" + e.what() + ")");
  }
  try {
    if (j.is_object() && j.contains("agents")) return evalCharts(j, dir);
    if (j.is_object() && j.contains("bev_class_frequency"))
      return {datasetStatsChart(j, (fs::path(dir) / "stats").string())};
  } catch (const json::exception& e) {
    throw InputError("plot: " + file + " lacks what its chart needs (" + e.what() + ")");
  }
  throw InputError("plot: " + file + " is not a file charts come from; " + kinds);
}

int plotCommand(const std::vector<std::string>& paths, const std::string& out) {
  std::vector<Chart> charts;
  for (const std::string& p : paths)
    for (Chart& c : chartsOf(p, out)) charts.push_back(std::move(c));
  if (!out.empty()) prepareOutputDir(out, "--out");
  try {
    drawCharts(charts);
  } catch (const ChartError& e) {
    std::fprintf(stderr, "dreamtown: charts not drawn: %s\n", e.what());
    return 1;
  }
  for (const Chart& c : charts) std::printf("%s.png\n%s.svg\n", c.stem.c_str(), c.stem.c_str());
  return 0;
}

}  // namespace dt::app
