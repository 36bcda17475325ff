#include "bench/soak.h"

#include <malloc.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>

#include "eval/evaluate.h"
#include "eval/suites.h"
#include "world/util/input_error.h"
#include "world/world.h"

namespace dt {

double residentMb() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / 1e6;
}

double heapInUseMb() {
  const struct mallinfo2 m = mallinfo2();
  return static_cast<double>(m.uordblks + m.hblkhd) / 1e6;
}

double SoakResult::growthMb() const {
  return rss_mb.size() < 2 ? 0 : rss_mb.back() - rss_mb.front();
}

double SoakResult::heapGrowthMb() const {
  return heap_mb.size() < 2 ? 0 : heap_mb.back() - heap_mb.front();
}

nlohmann::json SoakResult::json() const {
  const auto tenth = [](const std::vector<double>& v, bool last) {
    if (v.empty()) return 0.0;
    const size_t n = std::max<size_t>(1, v.size() / 10);
    const auto from = last ? v.end() - static_cast<long>(n) : v.begin();
    return std::accumulate(from, from + static_cast<long>(n), 0.0) / static_cast<double>(n);
  };
  return {{"episodes", rss_mb.size()},
          {"rss_mb", rss_mb},
          {"rss_first_mb", rss_mb.empty() ? 0 : rss_mb.front()},
          {"rss_last_mb", rss_mb.empty() ? 0 : rss_mb.back()},
          {"rss_growth_mb", growthMb()},
          {"rss_growth_per_episode_kb",
           rss_mb.size() < 2 ? 0 : 1000 * growthMb() / static_cast<double>(rss_mb.size() - 1)},
          {"heap_mb", heap_mb},
          {"heap_growth_mb", heapGrowthMb()},
          {"steps_per_s", steps_per_s},
          {"steps_per_s_first", tenth(steps_per_s, false)},
          {"steps_per_s_last", tenth(steps_per_s, true)},
          {"ticks", ticks},
          {"nan_ticks", nan_ticks},
          {"nan_episodes", nan_episodes},
          {"wall_s", wall_s}};
}

namespace {

// Counts the ticks after which any actor's pose or velocity is not finite.
class FiniteCheck : public EpisodeSink {
 public:
  explicit FiniteCheck(SoakResult& r) : r_(r) {}
  void tick(const World& w, int, const VehicleControl&) override {
    ++r_.ticks;
    for (ActorKind kind : {ActorKind::Vehicle, ActorKind::Walker})
      for (int id : w.actorIds(kind)) {
        const ActorState a = w.actor(id);
        const double v[] = {a.position[0], a.position[1], a.position[2], a.yaw,
                            a.velocity[0], a.velocity[1], a.velocity[2], a.speed};
        for (double x : v)
          if (!std::isfinite(x)) {
            ++r_.nan_ticks;
            return;
          }
      }
  }

 private:
  SoakResult& r_;
};

}  // namespace

SoakResult runSoak(const SoakOptions& o) {
  if (o.episodes < 1) throw InputError("--episodes must be >= 1");
  Suite suite = loadSuite(o.suite);
  const int n = static_cast<int>(suite.entries.size());
  // Enough repetitions of the suite for N episodes and as many of its
  // entries as that takes: N episodes, or up to a repetition count more.
  const int reps = (o.episodes + n - 1) / n;
  const int whole = o.episodes / reps + (o.episodes % reps ? 1 : 0);
  suite.entries.resize(static_cast<size_t>(std::min(n, whole)));
  if (o.max_seconds < 0) throw InputError("--max-seconds must be > 0");
  if (o.max_seconds > 0) suite.max_seconds = o.max_seconds;
  SoakResult r;
  FiniteCheck finite(r);
  EvalOutputs out;
  out.sinks.push_back(&finite);
  out.on_episode = [&](const EpisodeRecord& e) {
    r.rss_mb.push_back(residentMb());
    r.heap_mb.push_back(heapInUseMb());
    r.steps_per_s.push_back(e.wall_s > 0 ? static_cast<double>(e.ticks) / e.wall_s : 0);
    // One line an episode, so a soak stopped early still shows its memory.
    spdlog::info("soak: {} episode(s) driven, resident memory {:.1f} MB, heap in use {:.1f} MB",
                 r.rss_mb.size(), r.rss_mb.back(), r.heap_mb.back());
    const double figures[] = {e.score.driving_score,      e.score.route_completion,
                              e.score.infraction_penalty, e.reward,
                              e.normalized_reward,        e.log.distance_completed_m,
                              e.speed.mean_mps,           e.speed.max_mps};
    for (double f : figures)
      if (!std::isfinite(f)) {
        ++r.nan_episodes;
        break;
      }
  };
  const auto t0 = std::chrono::steady_clock::now();
  evaluate(suite, parseAgentSpecs(o.agent), reps, {}, out);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace dt
