#include "agents/episode.h"

#include <chrono>

namespace dt {

EpisodeResult runEpisode(World& world, Driver ego, const std::vector<Driver>& others,
                         const std::vector<EpisodeSink*>& sinks, uint64_t max_ticks,
                         const std::vector<WorldController*>& controllers) {
  EpisodeResult r;
  for (EpisodeSink* s : sinks) s->begin(world, ego.vehicle);
  using clk = std::chrono::steady_clock;
  auto secs = [](clk::time_point a, clk::time_point b) {
    return std::chrono::duration<double>(b - a).count();
  };
  for (uint64_t t = 0; t < max_ticks; ++t) {
    const auto t0 = clk::now();
    for (WorldController* c : controllers) c->control(world);
    for (const Driver& d : others) world.applyControl(d.vehicle, d.agent->act(world, d.vehicle));
    const VehicleControl c = ego.agent->act(world, ego.vehicle).clamped();
    world.applyControl(ego.vehicle, c);
    const auto t1 = clk::now();
    world.tick();
    const auto t2 = clk::now();
    ++r.ticks;
    bool stop = false;
    for (EpisodeSink* s : sinks) {
      s->tick(world, ego.vehicle, c);
      stop = stop || s->wantsStop();
    }
    r.agents_s += secs(t0, t1);
    r.physics_s += secs(t1, t2);
    r.sinks_s += secs(t2, clk::now());
    if (stop) {
      r.stopped_by_sink = true;
      break;
    }
  }
  for (EpisodeSink* s : sinks) s->end(world, ego.vehicle);
  r.sim_seconds = static_cast<double>(r.ticks) * world.config().tick_s;
  return r;
}

}  // namespace dt
