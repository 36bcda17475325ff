// Google Benchmark over the world: an episode's full tick (its drivers,
// walkers and the World's tick) against the raw Bullet step of the same
// bodies, and town generation.
#include <benchmark/benchmark.h>

#include "agents/driven_scenario.h"
#include "world/towns/town_catalog.h"

namespace {

// An episode's scene with N traffic vehicles and N walkers.
dt::ScenarioSpec scene(int64_t n) {
  dt::ScenarioSpec s;
  s.route_seed = 1;
  s.vehicles = static_cast<int>(n);
  s.walkers = static_cast<int>(n);
  return s;
}

void BM_WorldTick(benchmark::State& st) {
  dt::DrivenScenario sc(dt::makeTown("Harbor"), scene(st.range(0)));
  for (auto _ : st) sc.step();
  st.counters["ticks_per_s"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldTick)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_BulletOnly(benchmark::State& st) {
  dt::DrivenScenario sc(dt::makeTown("Harbor"), scene(st.range(0)));
  for (auto _ : st) sc.world().stepBulletOnly();
  st.counters["ticks_per_s"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BulletOnly)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_GenerateTown(benchmark::State& st) {
  for (auto _ : st) benchmark::DoNotOptimize(dt::generateTown("grid", 11));
}
BENCHMARK(BM_GenerateTown)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
