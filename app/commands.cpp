#include "app/commands.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bench/sim_bench.h"
#include "world/io.h"
#include "world/town_catalog.h"
#include "world/town_map.h"
#include "world/vehicle.h"
#include "world/weather.h"

namespace dt::app {

using nlohmann::json;

void writeJson(const std::string& path, const json& j) { writeFileAtomic(path, j.dump(2) + "\n"); }

namespace {

// Registries that later parts of the chain fill. Listing them is honest: empty, with where they
// come from.
struct Pending {
  const char* what;
  const char* arrives;
};
const Pending kPending[] = {{"rigs", "camera rigs arrive with the sensors (issue #3)"},
                            {"planners", "planners arrive with the experts (issue #4)"},
                            {"agents", "agents arrive with the experts (issue #4)"},
                            {"suites", "evaluation suites arrive with the metrics (issue #4)"},
                            {"presets", "model presets arrive with MILE training (issue #6)"}};

json townJson(const Town& t) {
  const auto s = t.stats();
  const std::string split = townSplit(t.name());
  const Vec2 size = t.maxCorner() - t.minCorner();
  return {{"name", t.name()},
          {"seed", t.seed()},
          {"style", t.style()},
          {"split", split.empty() ? json(nullptr) : json(split)},
          {"road_length_m", std::round(s.road_length_m * 10) / 10},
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
  json items = json::array();
  if (what == "towns") {
    for (const auto& t : namedTowns())
      items.push_back({{"name", t.name},
                       {"split", t.split},
                       {"description", t.description + " (style " + t.style + ")"}});
  } else if (what == "weathers") {
    for (const auto& w : weatherPresets())
      items.push_back({{"name", w.name}, {"split", w.split}, {"description", w.description}});
  } else if (what == "styles") {
    for (const auto& s : townStyles())
      items.push_back({{"name", s.name}, {"split", nullptr}, {"description", s.description}});
  } else if (what == "blueprints") {
    for (const auto& b : vehicleBlueprints()) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "%s: %.2f x %.2f x %.2f m, %.0f kg", b.description.c_str(),
                    b.length, b.width, b.height, b.mass);
      items.push_back({{"name", b.name}, {"split", nullptr}, {"description", buf}});
    }
  } else {
    bool pending = false;
    for (const auto& p : kPending)
      if (what == p.what) {
        std::cerr << "dreamtown: no " << p.what << " yet: " << p.arrives << "\n";
        pending = true;
      }
    if (!pending)
      throw InputError(
          "list: unknown registry '" + what +
          "'; valid: towns, weathers, styles, blueprints, rigs, planners, agents, suites, presets");
  }
  for (const auto& it : items) {
    std::string split = it["split"].is_null() ? "" : it["split"].get<std::string>();
    std::printf("%-16s %-6s %s\n", it["name"].get<std::string>().c_str(), split.c_str(),
                it["description"].get<std::string>().c_str());
  }
  if (!json_path.empty()) writeJson(json_path, {{"items", items}});
  return 0;
}

int townCommand(const std::string& name, const std::string& seed, const std::string& map_path,
                const std::string& json_path, const MapOptions& map) {
  std::optional<uint64_t> s;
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
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

int benchSim(const BenchSimArgs& a) {
  SimBenchOptions o;
  o.town = a.town;
  o.vehicles = a.vehicles;
  o.walkers = a.walkers;
  o.ticks = a.ticks;
  o.world.substeps = a.substeps;
  o.world.weather = weatherByName(a.weather);
  const auto r = runSimBench(o);
  std::printf("bench sim: %s in %s, %d vehicles + %d walkers, %d ticks of %.2f s (%d substeps)\n",
              r.town.c_str(), r.weather.c_str(), r.vehicles, r.walkers, r.ticks, r.tick_s,
              r.substeps);
  std::printf("  world tick          %8.1f ticks/s  (%.1fx real time)\n", r.ticks_per_s,
              r.realtime_factor);
  std::printf("  raw Bullet baseline %8.1f ticks/s\n", r.bullet_baseline_ticks_per_s);
  std::printf("  ratio               %8.3f\n", r.ratio);
  std::printf("  mean vehicle speed  %8.2f m/s, %d contact events\n", r.mean_speed,
              r.contact_events);
  if (!a.json.empty()) writeJson(a.json, benchJson(r));
  return 0;
}

int demo(const std::string& out_dir, double minutes, const std::string& json_path) {
  namespace fs = std::filesystem;
  fs::create_directories(out_dir);
  (void)minutes;  // every part that exists today finishes in well under a minute
  std::cout
      << "dreamtown demo: what exists today is the town generator and the physics world.\n"
         "Still to come, and not faked here: camera sensors and BEV labels (#3), OMPL experts and\n"
         "leaderboard evaluation (#4), dataset collection (#5), MILE training (#6), and the "
         "closed-loop\n"
         "benchmark of the learned driver against the experts (#7).\n\n";
  json towns = json::array();
  for (const char* name : {"Harbor", "Metro"}) {
    TownPtr t = makeTown(name);
    const std::string map = (fs::path(out_dir) / (std::string(name) + ".png")).string();
    writeTownMap(*t, map);
    json j = townJson(*t);
    j["map"] = map;
    towns.push_back(j);
    std::printf(
        "town %-8s (%s): %5.1f km road, %3d lanes, %2d junctions (%d signalised), %d buildings -> "
        "%s\n",
        name, j["split"].get<std::string>().c_str(), j["road_length_m"].get<double>() / 1000,
        j["lanes"].get<int>(), j["junctions"].get<int>(), j["signalized_junctions"].get<int>(),
        j["buildings"].get<int>(), map.c_str());
  }
  SimBenchOptions o;
  o.ticks = 300;
  const auto r = runSimBench(o);
  std::printf(
      "\nworld: %d vehicles + %d walkers in %s: %.0f ticks/s = %.0fx real time (raw Bullet %.0f "
      "ticks/s, ratio %.2f)\n",
      r.vehicles, r.walkers, r.town.c_str(), r.ticks_per_s, r.realtime_factor,
      r.bullet_baseline_ticks_per_s, r.ratio);
  json summary = {
      {"status",
       "partial: towns and world only; sensors, experts, datasets, training, eval to come"},
      {"towns", towns},
      {"bench_sim", benchJson(r)}};
  writeJson((fs::path(out_dir) / "summary.json").string(), summary);
  if (!json_path.empty()) writeJson(json_path, summary);
  return 0;
}

}  // namespace dt::app
