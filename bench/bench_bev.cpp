// BEV labels, instance labels and the route map per tick, for Harbor with 50
// vehicles and 50 walkers driving about (the workload of a MILE data logger).
// The World is simulated once up front so only the BEV work is timed.
#include <benchmark/benchmark.h>

#include <chrono>
#include <map>

#include "agents/driven_scenario.h"
#include "world/bev.h"
#include "world/towns/town_catalog.h"

using namespace dt;

namespace {

int inView(const Snapshot& s, const ActorState& ego) {
  int n = 0;
  for (const auto& a : s.actors) {
    const BevPoint p = egoToBev(worldToEgo(poseOf(ego), {a.position[0], a.position[1]}));
    n += a.id != ego.id && p.row >= 0 && p.row < kBevSize && p.col >= 0 && p.col < kBevSize;
  }
  return n;
}

struct Recording {
  TownPtr town = makeTown("Harbor");
  BevRenderer renderer{town};
  std::vector<Snapshot> snaps;
  std::map<int, std::vector<Vec2>> routes;  // per vehicle: where it really drove
  // Per tick, the ego: one fixed car ("follow"), or the car with the most
  // actors in its window ("busiest", the worst case for the dynamic layers).
  std::vector<size_t> follow, busiest;

  Recording() {
    ScenarioSpec spec;
    spec.route_seed = 1;
    spec.vehicles = 50;
    spec.walkers = 50;
    DrivenScenario scene(town, spec);
    World& w = scene.world();
    for (int i = 0; i < 30; ++i) scene.step();  // settle and get moving
    const std::vector<int> vehicles = w.actorIds(ActorKind::Vehicle);
    for (int i = 0; i < 301; ++i) {
      snaps.push_back(w.snapshot());
      for (int id : vehicles) {
        const ActorState a = w.actor(id);
        routes[id].emplace_back(a.position[0], a.position[1]);
      }
      scene.step();
    }
    for (const auto& s : snaps) {
      size_t best = 0;
      int most = -1;
      for (size_t k = 0; k < s.actors.size(); ++k) {
        if (s.actors[k].kind != ActorKind::Vehicle) continue;
        if (s.actors[k].id == scene.ego()) follow.push_back(k);
        const int n = inView(s, s.actors[k]);
        if (n > most) most = n, best = k;
      }
      busiest.push_back(best);
    }
  }
};

const Recording& recording() {
  static const Recording r;
  return r;
}

// What one tick costs: semantic label, instances (with flow) and route map.
void BM_BevFrame(benchmark::State& state) {
  const Recording& r = recording();
  const auto& egos = state.range(0) == 0 ? r.follow : r.busiest;
  const size_t n = r.snaps.size() - 1;
  size_t i = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (auto _ : state) {
    const ActorState& ego = r.snaps[i].actors[egos[i]];
    BevFrame f = r.renderer.frame(r.snaps[i], &r.snaps[i + 1], ego, r.routes.at(ego.id));
    benchmark::DoNotOptimize(f.label.bits.data());
    i = (i + 1) % n;
  }
  const std::chrono::duration<double, std::milli> ms = std::chrono::steady_clock::now() - t0;
  state.counters["ms_per_tick"] = ms.count() / static_cast<double>(state.iterations());
  double seen = 0;
  for (size_t k = 0; k < n; ++k) seen += inView(r.snaps[k], r.snaps[k].actors[egos[k]]);
  state.counters["actors_in_view"] = seen / static_cast<double>(n);
  state.SetLabel(state.range(0) == 0 ? "follow one car" : "busiest car each tick");
}
BENCHMARK(BM_BevFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The three parts alone, busiest ego.
void BM_BevLabel(benchmark::State& state) {
  const Recording& r = recording();
  size_t i = 0;
  for (auto _ : state) {
    BevLabel l = r.renderer.label(r.snaps[i], r.snaps[i].actors[r.busiest[i]]);
    benchmark::DoNotOptimize(l.bits.data());
    i = (i + 1) % (r.snaps.size() - 1);
  }
}
BENCHMARK(BM_BevLabel)->Unit(benchmark::kMicrosecond);

void BM_BevInstances(benchmark::State& state) {
  const Recording& r = recording();
  size_t i = 0;
  for (auto _ : state) {
    BevInstances in =
        r.renderer.instances(r.snaps[i], &r.snaps[i + 1], r.snaps[i].actors[r.busiest[i]]);
    benchmark::DoNotOptimize(in.id.data());
    i = (i + 1) % (r.snaps.size() - 1);
  }
}
BENCHMARK(BM_BevInstances)->Unit(benchmark::kMicrosecond);

void BM_RouteMap(benchmark::State& state) {
  const Recording& r = recording();
  size_t i = 0;
  for (auto _ : state) {
    const ActorState& ego = r.snaps[i].actors[r.busiest[i]];
    auto m = renderRouteMap(r.routes.at(ego.id), poseOf(ego));
    benchmark::DoNotOptimize(m.data());
    i = (i + 1) % (r.snaps.size() - 1);
  }
}
BENCHMARK(BM_RouteMap)->Unit(benchmark::kMicrosecond);

// Once per Town: the static road and lane-marking raster.
void BM_BevRendererConstruction(benchmark::State& state) {
  const Recording& r = recording();
  for (auto _ : state) {
    BevRenderer b(r.town);
    benchmark::DoNotOptimize(&b);
    state.counters["raster_mpix"] = b.staticRows() * static_cast<double>(b.staticCols()) / 1e6;
  }
}
BENCHMARK(BM_BevRendererConstruction)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
