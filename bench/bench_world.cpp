// Google Benchmark over the world: a full tick with drivers against the raw
// Bullet step of the same bodies, and town generation.
#include <benchmark/benchmark.h>

#include "bench/sim_bench.h"
#include "world/town_catalog.h"

namespace {

void BM_WorldTick(benchmark::State& st) {
  auto town = dt::makeTown("Harbor");
  dt::World w(town, {}, 1);
  auto pop = dt::populate(w, static_cast<int>(st.range(0)), static_cast<int>(st.range(0)), 1);
  for (auto _ : st) {
    dt::driveSimple(w, pop, 1);
    w.tick();
  }
  st.counters["ticks_per_s"] =
      benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_WorldTick)->Arg(10)->Arg(50)->Unit(benchmark::kMillisecond);

void BM_BulletOnly(benchmark::State& st) {
  auto town = dt::makeTown("Harbor");
  dt::World w(town, {}, 1);
  auto pop = dt::populate(w, static_cast<int>(st.range(0)), static_cast<int>(st.range(0)), 1);
  for (auto _ : st) w.stepBulletOnly();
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
