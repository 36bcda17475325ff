#include "agents/scenario.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "world/util/input_error.h"
#include "world/weather.h"

namespace dt {

namespace {

Route drawRoute(const Town& town, const ScenarioSpec& spec, uint64_t seed) {
  const RoutePlanner planner(town);
  try {
    return planner.random(spec.min_route_m, spec.max_route_m, seed);
  } catch (const NoRoute&) {
    if (!spec.shrink_route) throw;
    const auto [lo, hi] = planner.lengthRange();
    if (hi <= 0) throw;
    return planner.random(std::max(lo, 0.5 * hi), hi, seed);
  }
}

}  // namespace

Scenario::Scenario(TownPtr town, const ScenarioSpec& spec)
    : route_(drawRoute(*town, spec, spec.route_seed)) {
  const uint64_t rep = static_cast<uint64_t>(spec.repetition);
  WorldConfig cfg;
  cfg.substeps = spec.substeps;
  cfg.weather = jitterWeather(weatherByName(spec.weather), spec.route_seed * 31 + rep);
  world_ = std::make_unique<World>(town, cfg, spec.route_seed * 1000 + rep);
  World& w = *world_;
  const Pose2 start = route_.start(*town);
  ego_ = w.spawnVehicle(spec.ego_blueprint, start);
  egos_ = {ego_};
  ego_routes_ = {route_};
  std::vector<Vec2> starts{start.p};
  for (int k = 1; k <= spec.extra_egos; ++k) {
    // Each extra car's route from its own seed; a start nearer than 20 m to
    // another car's takes the next seed.
    bool placed = false;
    for (uint64_t attempt = 0; attempt < 200 && !placed; ++attempt) {
      const uint64_t seed =
          spec.route_seed * 1000003ull + static_cast<uint64_t>(k) * 7919ull + attempt * 104729ull;
      Route r = drawRoute(*town, spec, seed);
      const Pose2 p = r.start(*town);
      bool clear = true;
      for (const Vec2& q : starts) clear = clear && (p.p - q).norm() >= 20.0;
      if (!clear) continue;
      starts.push_back(p.p);
      egos_.push_back(w.spawnVehicle(spec.ego_blueprint, p));
      ego_routes_.push_back(std::move(r));
      placed = true;
    }
    if (!placed)
      throw InputError("scenario: no start 20 m clear of the other " + std::to_string(k) +
                       " cars for car " + std::to_string(k) + " in town " + town->name());
  }
  // Parked cars in the route's road lanes, away from junctions and the start.
  std::mt19937_64 rng(spec.route_seed * 7919 + 17);
  const auto park = [&](const Lane& l, double at) {
    parked_.push_back(w.spawnVehicle(vehicleBlueprints()[rng() % vehicleBlueprints().size()].name,
                                     l.centre.poseAt(at)));
  };
  if (spec.parked_every_m > 0) {
    const double every = spec.parked_every_m;
    std::uniform_real_distribution<double> jitter(0.75, 1.25), half(0.0, 0.5);
    double route_s = 0, next = 40.0 + every * half(rng);  // route metres of the next car
    for (const RouteStep& st : route_.steps) {
      const Lane& l = town->lane(st.lane);
      const double lo = std::max(st.s_begin, 15.0), hi = std::min(st.s_end, l.length() - 25.0);
      if (!l.isConnector() && hi > lo) {
        // Route metres of this lane's stretch where a car may stand.
        const double from = route_s + lo - st.s_begin, to = route_s + hi - st.s_begin;
        if (next < from) next = from + every * half(rng);
        for (; next < to; next += every * jitter(rng)) park(l, st.s_begin + next - route_s);
      }
      route_s += st.s_end - st.s_begin;
    }
  } else {
    const int want = static_cast<int>(std::round(spec.parked_per_km * route_.length / 1000.0));
    for (size_t k = 0; k < route_.steps.size() && static_cast<int>(parked_.size()) < want; ++k) {
      const RouteStep& st = route_.steps[k];
      const Lane& l = town->lane(st.lane);
      if (l.isConnector() || (k == 0 && st.s_end - st.s_begin < 60)) continue;
      const double lo = std::max(st.s_begin + (k == 0 ? 40.0 : 15.0), 15.0),
                   hi = std::min(st.s_end, l.length() - 25.0);
      if (hi - lo < 5 || rng() % 3 == 0) continue;
      park(l, lo + std::uniform_real_distribution<double>(0, hi - lo)(rng));
    }
  }
  for (int id : parked_) others_.push_back({id, &hold_});
  TrafficOptions to;
  to.vehicles = spec.vehicles;
  to.walkers = spec.walkers;
  to.jaywalkers = spec.jaywalkers;
  to.planner = spec.traffic_planner;
  to.seed = spec.route_seed * 1000 + rep;
  traffic_ = std::make_unique<Traffic>(w, to, start);
  for (const Driver& d : traffic_->drivers()) others_.push_back(d);
}

}  // namespace dt
