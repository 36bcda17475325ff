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

void Episode::saveState(StateWriter& w, bool ego_agent, bool sinks) const {
  w(begun_, ended_, stopped_, prepared_, result_.ticks, result_.sim_seconds,
    result_.stopped_by_sink, max_ticks_, ego_.vehicle, static_cast<uint64_t>(others_.size()),
    static_cast<uint64_t>(controllers_.size()), static_cast<uint64_t>(sinks ? sinks_.size() : 0));
  world_.saveState(w);
  for (const WorldController* c : controllers_) c->saveState(w);
  for (const Driver& d : others_) {
    w(d.vehicle);
    d.agent->saveState(w);
  }
  w(ego_agent && ego_.agent != nullptr);
  if (ego_agent && ego_.agent) ego_.agent->saveState(w);
  w(sinks);
  if (sinks)
    for (const EpisodeSink* s : sinks_) s->saveState(w);
}

void Episode::loadState(StateReader& r) {
  uint64_t max_ticks = 0, others = 0, controllers = 0, sinks = 0;
  int ego = -1;
  EpisodeResult res;
  bool begun = false, ended = false, stopped = false, prepared = false;
  r(begun, ended, stopped, prepared, res.ticks, res.sim_seconds, res.stopped_by_sink, max_ticks,
    ego, others, controllers, sinks);
  const auto differs = [&](const std::string& what, uint64_t theirs, uint64_t mine) {
    if (theirs != mine)
      throw StateError("the state is of an episode with " + what + " " + std::to_string(theirs) +
                       "; this one has " + std::to_string(mine));
  };
  differs("ego vehicle", static_cast<uint64_t>(ego), static_cast<uint64_t>(ego_.vehicle));
  differs("other drivers:", others, others_.size());
  differs("world controllers:", controllers, controllers_.size());
  differs("a tick limit of", max_ticks, max_ticks_);
  world_.loadState(r);
  for (WorldController* c : controllers_) c->loadState(r);
  for (const Driver& d : others_) {
    int id = -1;
    r(id);
    differs("a driver of vehicle", static_cast<uint64_t>(id), static_cast<uint64_t>(d.vehicle));
    d.agent->loadState(r);
  }
  bool has_ego = false;
  r(has_ego);
  if (has_ego != (ego_.agent != nullptr))
    throw StateError(std::string("the state is of an episode whose ego is driven ") +
                     (has_ego ? "by an agent" : "from outside") + "; this one's is not");
  if (ego_.agent) ego_.agent->loadState(r);
  bool has_sinks = false;
  r(has_sinks);
  if (has_sinks) {
    differs("sinks:", sinks, sinks_.size());
    for (EpisodeSink* s : sinks_) s->loadState(r);
  }
  begun_ = begun;
  ended_ = ended;
  stopped_ = stopped;
  prepared_ = prepared;
  result_.ticks = res.ticks;
  result_.sim_seconds = res.sim_seconds;
  result_.stopped_by_sink = res.stopped_by_sink;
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
