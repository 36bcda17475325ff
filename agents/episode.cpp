#include "agents/episode.h"

#include <chrono>
#include <stdexcept>

namespace dt {

namespace {
using clk = std::chrono::steady_clock;
double secs(clk::time_point a, clk::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

Episode::Episode(World& world, Driver ego, std::vector<Driver> others,
                 std::vector<EpisodeSink*> sinks, uint64_t max_ticks,
                 std::vector<WorldController*> controllers)
    : world_(world),
      ego_(ego),
      others_(std::move(others)),
      sinks_(std::move(sinks)),
      controllers_(std::move(controllers)),
      max_ticks_(max_ticks) {}

void Episode::begin() {
  if (begun_) throw std::logic_error("Episode::begin: the episode has begun already");
  begun_ = true;
  for (EpisodeSink* s : sinks_) s->begin(world_, ego_.vehicle);
}

VehicleControl Episode::step() {
  if (!ego_.agent) throw std::logic_error("Episode::step: no ego agent; give the control");
  return advance(nullptr);
}

VehicleControl Episode::step(const VehicleControl& ego_control) { return advance(&ego_control); }

void Episode::prepare() {
  if (!begun_ || ended_) throw std::logic_error("Episode::prepare: the episode is not running");
  if (done()) throw std::logic_error("Episode::prepare: the episode is over");
  if (prepared_) return;
  const auto t0 = clk::now();
  for (WorldController* c : controllers_) c->control(world_);
  for (const Driver& d : others_) world_.applyControl(d.vehicle, d.agent->act(world_, d.vehicle));
  result_.agents_s += secs(t0, clk::now());
  prepared_ = true;
}

VehicleControl Episode::advance(const VehicleControl* ego_control) {
  if (!begun_ || ended_) throw std::logic_error("Episode::step: the episode is not running");
  if (done()) throw std::logic_error("Episode::step: the episode is over");
  prepare();
  prepared_ = false;
  const auto t0 = clk::now();
  const VehicleControl c = world_.applyControl(
      ego_.vehicle, ego_control ? *ego_control : ego_.agent->act(world_, ego_.vehicle));
  const auto t1 = clk::now();
  world_.tick();
  const auto t2 = clk::now();
  ++result_.ticks;
  for (EpisodeSink* s : sinks_) {
    s->tick(world_, ego_.vehicle, c);
    stopped_ = stopped_ || s->wantsStop();
  }
  result_.agents_s += secs(t0, t1);
  result_.physics_s += secs(t1, t2);
  result_.sinks_s += secs(t2, clk::now());
  result_.stopped_by_sink = stopped_;
  result_.sim_seconds = static_cast<double>(result_.ticks) * world_.config().tick_s;
  return c;
}

void Episode::end() {
  if (!begun_ || ended_) throw std::logic_error("Episode::end: the episode is not running");
  ended_ = true;
  for (EpisodeSink* s : sinks_) s->end(world_, ego_.vehicle);
}

EpisodeResult runEpisode(World& world, Driver ego, const std::vector<Driver>& others,
                         const std::vector<EpisodeSink*>& sinks, uint64_t max_ticks,
                         const std::vector<WorldController*>& controllers) {
  Episode e(world, ego, others, sinks, max_ticks, controllers);
  e.begin();
  while (!e.done()) e.step();
  e.end();
  return e.result();
}

}  // namespace dt
