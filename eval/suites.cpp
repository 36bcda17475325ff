#include "eval/suites.h"

#include <yaml-cpp/yaml.h>

#include <filesystem>

#include "world/towns/town_catalog.h"
#include "world/util/yaml_keys.h"
#include "world/weather.h"

namespace dt {

namespace {

// `routes` entries for each (town, weather) pair, seeds counting up from `seed`.
void addRoutes(Suite& s, const std::vector<std::string>& towns,
               const std::vector<std::string>& weathers, int routes, uint64_t& seed,
               const std::string& cell = "", double vehicles_per_km = -1,
               double walkers_per_km = -1) {
  for (const auto& t : towns)
    for (const auto& w : weathers)
      for (int r = 0; r < routes; ++r) {
        SuiteEntry e;
        e.town = t;
        e.weather = w;
        e.route_seed = seed++;
        e.cell = cell;
        e.vehicles_per_km = vehicles_per_km;
        e.walkers_per_km = walkers_per_km;
        s.entries.push_back(e);
      }
}

Suite grid(const std::string& name, const std::string& about, const std::vector<std::string>& towns,
           const std::vector<std::string>& weathers, int routes, uint64_t seed, double lo,
           double hi) {
  Suite s;
  s.name = name;
  s.description = about;
  s.scene.min_route_m = lo;
  s.scene.max_route_m = hi;
  addRoutes(s, towns, weathers, routes, seed);
  return s;
}

}  // namespace

const std::vector<TrafficLevel>& trafficLevels() {
  // Regular is about `test`'s traffic in its towns (40 vehicles and 60
  // walkers over 2.4-4.0 km of road); dense three times it, as NoCrash's
  // dense is several times its regular.
  static const std::vector<TrafficLevel> t{{"empty", 0, 0}, {"regular", 12, 18}, {"dense", 36, 54}};
  return t;
}

const std::vector<std::string>& gridCells() {
  static const std::vector<std::string> c{"tt", "tn", "nt", "nn"};
  return c;
}

Suite gridSuite(const Suite& base, const std::string& traffic, int parked_per_km) {
  const TrafficLevel* level = nullptr;
  for (const auto& t : trafficLevels())
    if (t.name == traffic) level = &t;
  if (!level) throw InputError("--traffic '" + traffic + "': valid: empty, regular, dense");
  Suite s;
  s.name = base.name == "grid" ? "grid" : base.name + "-grid";
  s.description = "training / held-out towns x training / test weathers, " + traffic + " traffic";
  s.scene = base.scene;
  s.max_seconds = base.max_seconds;
  if (parked_per_km >= 0) s.scene.parked_per_km = parked_per_km;
  uint64_t seed = 500;
  for (const std::string& cell : gridCells()) {
    const auto towns = townsOfSplit(cell[0] == 't' ? "train" : "test");
    const auto weathers = weathersOfSplit(cell[1] == 't' ? "train" : "test");
    const size_t pairs = towns.size() * weathers.size();
    const int routes = static_cast<int>((16 + pairs - 1) / pairs);
    addRoutes(s, towns, weathers, routes, seed, cell, level->vehicles_per_km,
              level->walkers_per_km);
    seed = (seed / 100 + 1) * 100;  // each cell's seeds from a round number
  }
  return s;
}

const std::vector<Suite>& builtinSuites() {
  static const std::vector<Suite> s = [] {
    std::vector<Suite> v{
        grid("smoke", "one short route in Harbor at ClearNoon", {"Harbor"}, {"ClearNoon"}, 1, 1,
             300, 600),
        grid("train",
             "training towns x training weathers, 2 routes each, 0.5-2 km; 40 vehicles, 60 "
             "walkers (10% jaywalk), 2 parked cars per km",
             townsOfSplit("train"), weathersOfSplit("train"), 2, 100, 500, 2000),
        grid("test",
             "held-out towns x test weathers, 2 routes each (16), 0.5-2 km; 40 vehicles, 60 "
             "walkers (10% jaywalk), 2 parked cars per km",
             townsOfSplit("test"), weathersOfSplit("test"), 2, 200, 500, 2000),
    };
    // Traffic, walkers, and standing cars in the route's lanes that the
    // expert's motion planner has to go round.
    for (int i : {1, 2}) {
      v[static_cast<size_t>(i)].scene.vehicles = 40;
      v[static_cast<size_t>(i)].scene.walkers = 60;
      v[static_cast<size_t>(i)].scene.parked_per_km = 2;
    }
    // CPU-sized versions for learned agents (which step at tens of Hz, not
    // thousands): one short route per pair, lighter traffic, a 120 s cap.
    for (const char* which : {"train", "test"}) {
      Suite q = grid(std::string(which) + "-short",
                     std::string(which == std::string("train") ? "training" : "held-out") +
                         " towns x " + which +
                         " weathers, 1 route each, 250-450 m, at most 120 s; 15 vehicles, 20 "
                         "walkers",
                     townsOfSplit(which), weathersOfSplit(which), 1,
                     which == std::string("train") ? 300 : 400, 250, 450);
      q.scene.vehicles = 15;
      q.scene.walkers = 20;
      q.max_seconds = 120;
      v.push_back(q);
    }
    // The generalisation grid at regular traffic: `test`'s routes (0.5-2 km),
    // no parked cars; `eval --grid --traffic ... --parked-per-km ...` varies it.
    Suite base;
    base.name = "grid";
    base.scene.min_route_m = 500;
    base.scene.max_route_m = 2000;
    // MILE's protocol: held-out towns x test weathers, 0.5-2 km, traffic and
    // walkers at Town05's density a km of lane, no scenarios, no parked cars,
    // no jaywalkers (CARLA's walkers cross at crossings), 3 repetitions (eval's
    // default).
    Suite m = grid("mile",
                   "MILE's protocol: held-out towns x test weathers, 2 routes each (16), 0.5-2 "
                   "km; Town05's traffic (6.4 vehicles and 6.4 walkers a km of lane), no parked "
                   "cars",
                   townsOfSplit("test"), weathersOfSplit("test"), 2, 600, 500, 2000);
    m.scene.jaywalkers = 0;
    for (auto& e : m.entries) {
      e.vehicles_per_km = e.walkers_per_km = kTown05PerLaneKm;
      e.per_lane_km = true;
    }
    v.push_back(m);
    Suite g = gridSuite(base, "regular");
    g.description =
        "tt / tn / nt / nn: training or held-out towns x training or test weathers, 16 routes "
        "each, 0.5-2 km, regular traffic (12 vehicles, 18 walkers a km of road), no parked cars";
    v.push_back(g);
    return v;
  }();
  return s;
}

Suite loadSuite(const std::string& spec) {
  for (const auto& s : builtinSuites())
    if (s.name == spec) return s;
  if (!std::filesystem::exists(spec))
    throw InputError(
        "unknown suite '" + spec +
        "'; valid: smoke, train, test, train-short, test-short, mile, grid, or a suite YAML "
        "file");
  if (std::filesystem::is_directory(spec))
    throw InputError("suite " + spec +
                     ": is a folder; give a suite YAML file or one of smoke, "
                     "train, test, train-short, test-short, mile, grid");
  const std::string where = "suite file " + spec;
  try {
    YAML::Node n = YAML::LoadFile(spec);
    checkYamlKeys(n,
                  {"name", "towns", "weathers", "routes_per_pair", "route_length_m", "seed",
                   "vehicles", "walkers", "jaywalkers", "parked_per_km", "max_seconds",
                   "vehicles_per_lane_km", "walkers_per_lane_km"},
                  where);
    auto list = [&](const char* key) {
      if (!n[key] || !n[key].IsSequence() || n[key].size() == 0)
        throw InputError(where + ": '" + key + "' must be a non-empty list");
      return yamlValue<std::vector<std::string>>(n, key, "a list of names", where);
    };
    auto towns = list("towns");
    const auto weathers = list("weathers");
    for (auto& t : towns) {  // the names checked, no town built
      if (!findTownSpec(t, where + ": town"))
        throw InputError(where + ": unknown town '" + t + "'; valid: " + validTownNames());
      // An OpenDRIVE file named relative to the suite file's folder.
      const std::filesystem::path p(t);
      if (isOpenDrivePath(t) && p.is_relative())
        t = (std::filesystem::path(spec).parent_path() / p).lexically_normal().string();
    }
    for (const auto& w : weathers) weatherByName(w);
    const int routes =
        n["routes_per_pair"] ? yamlValue<int>(n, "routes_per_pair", "an integer", where) : 1;
    if (routes < 1 || routes > 1000)
      throw InputError(where + ": routes_per_pair must be in [1, 1000]");
    double lo = 500, hi = 2000;
    if (n["route_length_m"]) {
      const auto r = yamlValue<std::vector<double>>(n, "route_length_m", "[min, max]", where);
      if (r.size() != 2 || !(r[0] > 0) || !(r[1] > r[0]))
        throw InputError(where + ": route_length_m must be [min, max] with 0 < min < max");
      lo = r[0];
      hi = r[1];
    }
    Suite s =
        grid(n["name"] ? yamlValue<std::string>(n, "name", "a name", where)
                       : std::filesystem::path(spec).stem().string(),
             "suite from " + spec, towns, weathers, routes,
             n["seed"] ? yamlValue<uint64_t>(n, "seed", "an integer >= 0", where) : 1, lo, hi);
    auto count = [&](const char* key, int hi) {
      if (!n[key]) return 0;
      const int v = yamlValue<int>(n, key, "an integer", where);
      if (v < 0 || v > hi)
        throw InputError(where + ": " + key + " must be in [0, " + std::to_string(hi) + "]");
      return v;
    };
    s.scene.vehicles = count("vehicles", 300);
    s.scene.walkers = count("walkers", 500);
    if (n["jaywalkers"]) {
      s.scene.jaywalkers = yamlValue<double>(n, "jaywalkers", "a fraction in [0, 1]", where);
      if (!(s.scene.jaywalkers >= 0 && s.scene.jaywalkers <= 1))
        throw InputError(where + ": jaywalkers must be a fraction in [0, 1]");
    }
    if (n["max_seconds"]) {
      s.max_seconds = yamlValue<double>(n, "max_seconds", "a number of seconds", where);
      if (!(s.max_seconds > 0 && s.max_seconds <= 36000))
        throw InputError(where + ": max_seconds must be in (0, 36000]");
    }
    for (const char* key : {"vehicles_per_lane_km", "walkers_per_lane_km"}) {
      if (!n[key]) continue;
      const double d = yamlValue<double>(n, key, "a number", where);
      if (!(d >= 0 && d <= 100)) throw InputError(where + ": " + key + " must be in [0, 100]");
      for (auto& e : s.entries) {
        (key[0] == 'v' ? e.vehicles_per_km : e.walkers_per_km) = d;
        e.per_lane_km = true;
      }
    }
    if (n["parked_per_km"]) {
      s.scene.parked_per_km = yamlValue<int>(n, "parked_per_km", "an integer", where);
      if (s.scene.parked_per_km < 0 || s.scene.parked_per_km > 50)
        throw InputError(where + ": parked_per_km must be in [0, 50]");
    }
    return s;
  } catch (const YAML::Exception& e) {
    throw InputError(where + ": " + e.what());
  }
}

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

}  // namespace dt
