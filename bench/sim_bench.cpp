#include "bench/sim_bench.h"

#include <algorithm>
#include <chrono>

#include "agents/driven_scenario.h"
#include "world/towns/town_catalog.h"

namespace dt {

SimBenchResult runSimBench(const SimBenchOptions& opt) {
  using clock = std::chrono::steady_clock;
  auto town = makeTown(opt.town);
  ScenarioSpec spec;
  spec.weather = opt.weather;
  spec.route_seed = opt.seed;
  spec.vehicles = opt.vehicles;
  spec.walkers = opt.walkers;
  spec.substeps = opt.substeps;
  // Two identical scenes stepped through the Episode loop, `raw` with a World
  // whose tick is Bullet's step alone; only the World's ticks are compared.
  DrivenScenario live(town, spec), raw(town, spec);
  raw.world().setBulletOnly(true);
  const std::vector<int> vehicles = live.world().actorIds(ActorKind::Vehicle);
  // Settle and get moving in both before timing.
  for (int i = 0; i < 30; ++i) {
    live.step();
    raw.step();
  }
  // Interleave blocks so machine noise hits both sides alike.
  const EpisodeResult live0 = live.result(), raw0 = raw.result();
  double episode_s = 0;
  int contacts = 0;
  const int block = 50;
  for (int done = 0; done < opt.ticks; done += block) {
    const int n = std::min(block, opt.ticks - done);
    for (int i = 0; i < n; ++i) {
      const auto t0 = clock::now();
      live.step();
      episode_s += std::chrono::duration<double>(clock::now() - t0).count();
      contacts += static_cast<int>(live.world().contacts().size());
    }
    for (int i = 0; i < n; ++i) raw.step();
  }
  const double live_s = live.result().physics_s - live0.physics_s;
  const double raw_s = raw.result().physics_s - raw0.physics_s;
  SimBenchResult r;
  r.town = town->name();
  r.weather = opt.weather;
  r.vehicles = static_cast<int>(vehicles.size());
  r.walkers = static_cast<int>(live.world().actorIds(ActorKind::Walker).size());
  r.ticks = opt.ticks;
  r.tick_s = live.world().config().tick_s;
  r.substeps = live.world().config().substeps;
  r.ticks_per_s = opt.ticks / live_s;
  r.realtime_factor = r.ticks_per_s * r.tick_s;
  r.bullet_baseline_ticks_per_s = opt.ticks / raw_s;
  r.ratio = r.ticks_per_s / r.bullet_baseline_ticks_per_s;
  r.episode_ticks_per_s = opt.ticks / episode_s;
  r.contact_events = contacts;
  double sum = 0;
  for (int id : vehicles) sum += live.world().actor(id).speed;
  r.mean_speed = vehicles.empty() ? 0 : sum / vehicles.size();
  return r;
}

}  // namespace dt
