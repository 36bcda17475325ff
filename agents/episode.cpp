#include "agents/episode.h"

namespace dt {

EpisodeResult runEpisode(World& world, Driver ego, const std::vector<Driver>& others,
                         const std::vector<EpisodeSink*>& sinks, uint64_t max_ticks,
                         const std::vector<WorldController*>& controllers) {
  EpisodeResult r;
  for (EpisodeSink* s : sinks) s->begin(world, ego.vehicle);
  for (uint64_t t = 0; t < max_ticks; ++t) {
    for (WorldController* c : controllers) c->control(world);
    for (const Driver& d : others) world.applyControl(d.vehicle, d.agent->act(world, d.vehicle));
    const VehicleControl c = ego.agent->act(world, ego.vehicle).clamped();
    world.applyControl(ego.vehicle, c);
    world.tick();
    ++r.ticks;
    bool stop = false;
    for (EpisodeSink* s : sinks) {
      s->tick(world, ego.vehicle, c);
      stop = stop || s->wantsStop();
    }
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
