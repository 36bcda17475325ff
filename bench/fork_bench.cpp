#include "bench/fork_bench.h"

#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <memory>

#include "agents/driven_scenario.h"
#include "eval/suites.h"
#include "world/towns/town_catalog.h"
#include "world/util/input_error.h"

namespace dt {

namespace {

using clk = std::chrono::steady_clock;
double msSince(clk::time_point t0) {
  return std::chrono::duration<double, std::milli>(clk::now() - t0).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

size_t heapBytes() { return mallinfo2().uordblks; }

}  // namespace

ForkBenchResult runForkBench(const ForkBenchOptions& opt) {
  if (opt.at.empty() || !std::is_sorted(opt.at.begin(), opt.at.end()) || opt.at.front() < 1)
    throw InputError("bench fork: the ticks to fork at must rise from >= 1");
  const Suite suite = loadSuite(opt.suite);
  if (suite.entries.empty()) throw InputError("bench fork: suite " + opt.suite + " has no entries");
  const SuiteEntry& e = suite.entries.front();
  const TownPtr town = makeTown(e.town);
  const ScenarioSpec spec = entryScene(suite, e, *town, 0);
  // Scored: the route monitor and the reward are part of what is forked.
  DrivenScenario scene(town, spec, true);
  ForkBenchResult r;
  r.suite = suite.name;
  r.town = e.town;
  r.weather = e.weather;
  r.vehicles = scene.scenario().trafficVehicles();
  r.walkers = spec.walkers;
  int ticks = 0;
  for (int at : opt.at) {
    const int from = ticks;
    const auto t0 = clk::now();
    while (ticks < at) {
      if (scene.done())
        throw InputError("bench fork: the episode of suite " + opt.suite + " ended at tick " +
                         std::to_string(ticks) + ", before tick " + std::to_string(at));
      scene.step();
      ++ticks;
    }
    r.tick_ms[at] = msSince(t0) / std::max(1, ticks - from);
    std::vector<double> times;
    for (int k = 0; k < opt.repeats; ++k) {
      const auto t1 = clk::now();
      auto twin = scene.fork();
      times.push_back(msSince(t1));
    }
    r.fork_ms[at] = median(times);
    r.state_kb[at] = static_cast<double>(scene.saveState().size()) / 1024.0;
  }
  std::vector<double> saves, restores, rebuilds;
  std::string saved;
  for (int k = 0; k < opt.repeats; ++k) {
    const auto t0 = clk::now();
    saved = scene.saveState();
    saves.push_back(msSince(t0));
  }
  {
    for (int k = 0; k < opt.repeats; ++k) {
      const auto t0 = clk::now();
      DrivenScenario blank(town, spec, true);
      rebuilds.push_back(msSince(t0));
    }
    DrivenScenario other(town, spec, true);
    for (int k = 0; k < opt.repeats; ++k) {
      const auto t0 = clk::now();
      other.loadState(saved);
      restores.push_back(msSince(t0));
    }
  }
  r.save_ms = median(saves);
  r.restore_ms = median(restores);
  r.rebuild_ms = median(rebuilds);
  {
    const size_t before = heapBytes();
    std::vector<std::unique_ptr<DrivenScenario>> kept;
    for (int k = 0; k < opt.repeats; ++k) kept.push_back(scene.fork());
    const size_t after = heapBytes();
    r.fork_mb = after > before ? static_cast<double>(after - before) / opt.repeats / (1 << 20) : 0;
  }
  auto twin = scene.fork();
  r.bit_exact = true;
  for (int t = 0; t < opt.exact_ticks && !scene.done(); ++t, ++r.exact_ticks) {
    scene.step();
    twin->step();
    r.bit_exact = r.bit_exact && scene.world().stateHash() == twin->world().stateHash();
  }
  r.bit_exact = r.bit_exact && scene.saveState() == twin->saveState();
  return r;
}

}  // namespace dt
