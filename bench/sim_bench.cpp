#include "bench/sim_bench.h"

#include <algorithm>
#include <chrono>
#include <random>

#include "world/town_catalog.h"

namespace dt {

Population populate(World& w, int vehicles, int walkers, uint64_t seed) {
  const Town& t = w.town();
  std::mt19937_64 rng(seed);
  Population pop;
  auto spread = [&](const std::vector<SpawnPoint>& all, int n, double min_gap) {
    std::vector<size_t> order(all.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<size_t> chosen;
    for (size_t i : order) {
      if (static_cast<int>(chosen.size()) >= n) break;
      bool ok = true;
      for (size_t c : chosen) ok = ok && (all[c].pose.p - all[i].pose.p).norm() >= min_gap;
      if (ok) chosen.push_back(i);
    }
    if (static_cast<int>(chosen.size()) < n)
      throw InputError("town " + t.name() + " has room for only " + std::to_string(chosen.size()) +
                       " of the requested " + std::to_string(n) + " actors");
    return chosen;
  };
  const auto& bps = vehicleBlueprints();
  for (size_t i : spread(t.vehicleSpawns(), vehicles, 12.0)) {
    const auto& sp = t.vehicleSpawns()[i];
    pop.vehicles.push_back(w.spawnVehicle(bps[rng() % bps.size()].name, sp.pose));
    pop.lane.push_back(sp.lane);
    pop.lane_s.push_back(sp.s);
  }
  for (size_t i : spread(t.walkerSpawns(), walkers, 2.0)) {
    const auto& sp = t.walkerSpawns()[i];
    pop.walkers.push_back(w.spawnWalker(sp.pose));
    pop.walker_sidewalk.push_back(sp.sidewalk);
    pop.walker_dir.push_back(rng() % 2 ? 1.0 : -1.0);
    pop.walker_s.push_back(sp.s);
  }
  return pop;
}

void driveSimple(World& w, Population& pop, uint64_t seed, double target_speed) {
  const Town& t = w.town();
  // The successor a vehicle takes from a lane: fixed per (seed, lane, vehicle).
  auto next = [&](const Lane& l, size_t i) {
    return l.successors[(seed * 31 + static_cast<uint64_t>(l.id) * 7 + i) % l.successors.size()];
  };
  std::vector<ActorState> cars;
  for (int id : pop.vehicles) cars.push_back(w.actor(id));
  for (size_t i = 0; i < pop.vehicles.size(); ++i) {
    const ActorState& a = cars[i];
    const Vec2 p(a.position[0], a.position[1]);
    const Lane* lane = &t.lane(pop.lane[i]);
    auto f = lane->centre.project(p, pop.lane_s[i], 8.0);
    if (f.s > lane->length() - 1.0 && !lane->successors.empty()) {
      pop.lane[i] = next(*lane, i);
      lane = &t.lane(pop.lane[i]);
      f = lane->centre.project(p, 0.0, 8.0);
    }
    pop.lane_s[i] = f.s;
    const double lookahead = std::max(5.0, 0.8 * a.speed + 3.0);
    Vec2 target;
    if (f.s + lookahead <= lane->length() || lane->successors.empty()) {
      target = lane->centre.pointAt(f.s + lookahead);
    } else {
      target = t.lane(next(*lane, i)).centre.pointAt(f.s + lookahead - lane->length());
    }
    // Hold back behind anything close ahead (a crude gap keeper, not traffic behaviour).
    double v_want = target_speed;
    const Vec2 fwd = unitFromHeading(a.yaw);
    for (size_t k = 0; k < cars.size(); ++k) {
      if (k == i) continue;
      const Vec2 d(cars[k].position[0] - p.x(), cars[k].position[1] - p.y());
      const double ahead = d.dot(fwd), side = std::abs(cross2(fwd, d));
      if (ahead > 0 && ahead < 12 && side < 2.5)
        v_want = std::min(v_want, std::max(0.0, (ahead - 7) * 0.8));
    }
    const auto& bp = vehicleBlueprints()[static_cast<size_t>(a.blueprint)];
    const Vec2 d = target - p;
    const double alpha = wrapAngle(std::atan2(d.y(), d.x()) - a.yaw);
    const double wheel = std::atan2(2.0 * bp.wheelbase * std::sin(alpha), d.norm());
    const double err = v_want - a.speed;
    w.applyControl(pop.vehicles[i],
                   {std::clamp(0.4 * err, 0.0, 1.0), std::clamp(-0.3 * err, 0.0, 1.0),
                    std::clamp(-wheel / bp.max_steer, -1.0, 1.0)});
  }
  for (size_t i = 0; i < pop.walkers.size(); ++i) {
    const ActorState a = w.actor(pop.walkers[i]);
    const Polyline& path = t.sidewalks()[static_cast<size_t>(pop.walker_sidewalk[i])].path;
    const Vec2 p(a.position[0], a.position[1]);
    const auto pr = path.project(p, pop.walker_s[i], 4.0);
    pop.walker_s[i] = pr.s;
    if ((pr.s > path.length() - 1.0 && pop.walker_dir[i] > 0) ||
        (pr.s < 1.0 && pop.walker_dir[i] < 0))
      pop.walker_dir[i] = -pop.walker_dir[i];
    const double ahead = std::clamp(pr.s + pop.walker_dir[i] * 1.5, 0.0, path.length());
    const Vec2 goal = path.pointAt(ahead);
    const Vec2 dir = goal - p;
    w.setWalkerVelocity(pop.walkers[i],
                        dir.norm() > 1e-3 ? Vec2(dir.normalized() * 1.3) : Vec2(0, 0));
  }
}

SimBenchResult runSimBench(const SimBenchOptions& opt) {
  using clock = std::chrono::steady_clock;
  auto town = makeTown(opt.town);
  World live(town, opt.world, opt.seed), raw(town, opt.world, opt.seed);
  Population pl = populate(live, opt.vehicles, opt.walkers, opt.seed);
  Population pr = populate(raw, opt.vehicles, opt.walkers, opt.seed);
  // Settle and get moving in both, identically, before timing.
  for (int i = 0; i < 30; ++i) {
    driveSimple(live, pl, opt.seed);
    live.tick();
    driveSimple(raw, pr, opt.seed);
    raw.tick();
  }
  // Interleave blocks so machine noise hits both sides alike.
  double live_s = 0, raw_s = 0;
  int contacts = 0;
  const int block = 50;
  for (int done = 0; done < opt.ticks; done += block) {
    const int n = std::min(block, opt.ticks - done);
    auto t0 = clock::now();
    for (int i = 0; i < n; ++i) {
      driveSimple(live, pl, opt.seed);
      live.tick();
      contacts += static_cast<int>(live.contacts().size());
    }
    auto t1 = clock::now();
    live_s += std::chrono::duration<double>(t1 - t0).count();
    // The baseline's bodies drive the same way (the driver runs untimed), so
    // they meet the same contacts; only Bullet's stepping is timed.
    for (int i = 0; i < n; ++i) {
      driveSimple(raw, pr, opt.seed);
      auto r0 = clock::now();
      raw.stepBulletOnly();
      raw_s += std::chrono::duration<double>(clock::now() - r0).count();
    }
  }
  SimBenchResult r;
  r.town = town->name();
  r.weather = opt.world.weather.name;
  r.vehicles = opt.vehicles;
  r.walkers = opt.walkers;
  r.ticks = opt.ticks;
  r.tick_s = opt.world.tick_s;
  r.substeps = opt.world.substeps;
  r.ticks_per_s = opt.ticks / live_s;
  r.realtime_factor = r.ticks_per_s * opt.world.tick_s;
  r.bullet_baseline_ticks_per_s = opt.ticks / raw_s;
  r.ratio = r.ticks_per_s / r.bullet_baseline_ticks_per_s;
  r.contact_events = contacts;
  double sum = 0;
  for (int id : pl.vehicles) sum += live.actor(id).speed;
  r.mean_speed = pl.vehicles.empty() ? 0 : sum / pl.vehicles.size();
  return r;
}

}  // namespace dt
