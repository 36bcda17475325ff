#include "python/bridge/env_core.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "agents/observer.h"
#include "agents/reward.h"
#include "eval/leaderboard.h"
#include "planners/motion.h"
#include "world/town_catalog.h"
#include "world/weather.h"

namespace dt::py {

void Fields::put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
                 const void* data) {
  size_t n = dtypeSize(type);
  for (size_t d : shape) n *= d;
  Field f{name, type, shape, std::vector<uint8_t>(n)};
  if (n) std::memcpy(f.bytes.data(), data, n);
  items.push_back(std::move(f));
}

TownPtr townFor(const std::string& spec) {
  // Towns are immutable and slow to build: one per spec for the process.
  static std::mutex m;
  static std::map<std::string, TownPtr> towns;
  std::lock_guard<std::mutex> lock(m);
  auto it = towns.find(spec);
  if (it != towns.end()) return it->second;
  TownPtr t = makeTown(spec);
  towns[spec] = t;
  return t;
}

EnvCore::EnvCore(const EnvConfig& cfg) : cfg_(cfg) {
  weatherByName(cfg_.scene.weather);  // throws naming the valid weathers
  if (cfg_.rig) rig_ = loadRig(*cfg_.rig);
  if (!cfg_.expert.empty()) {
    const auto& names = motionPlanners();
    if (std::find(names.begin(), names.end(), cfg_.expert) == names.end())
      throw InputError("expert: unknown planner '" + cfg_.expert +
                       "'; valid: " + validMotionPlanners());
  }
  if (!(cfg_.scene.min_route_m > 0 && cfg_.scene.min_route_m <= cfg_.scene.max_route_m))
    throw InputError("route_length_m: give (min, max) metres with 0 < min <= max");
  if (cfg_.scene.vehicles < 0 || cfg_.scene.walkers < 0 || cfg_.scene.parked_per_km < 0)
    throw InputError("vehicles, walkers and parked_per_km must be >= 0");
  if (!(cfg_.scene.jaywalkers >= 0 && cfg_.scene.jaywalkers <= 1))
    throw InputError("jaywalkers: a share in [0, 1]");
  if (!(cfg_.max_seconds >= 0)) throw InputError("max_seconds: give seconds > 0, or None");
  town_ = townFor(cfg_.town);  // throws naming the valid towns and styles
}

EnvCore::~EnvCore() = default;

void EnvCore::reset(uint64_t route_seed, int repetition) {
  episode_.reset();
  observer_.reset();
  expert_.reset();
  route_seed_ = route_seed;
  repetition_ = repetition;
  ScenarioSpec spec = cfg_.scene;
  spec.route_seed = route_seed;
  spec.repetition = repetition;
  scenario_ = std::make_unique<Scenario>(town_, spec);
  const Route& route = scenario_->route();
  monitor_ = std::make_unique<RouteMonitor>(*town_, route);
  monitor_->markParked(scenario_->parkedIds());
  reward_ = std::make_unique<RewardMonitor>(*town_, route, *monitor_);
  speed_ = std::make_unique<SpeedMonitor>(*town_);
  if (!cfg_.expert.empty())
    expert_ = std::make_unique<Expert>(*town_, route, scenario_->expertOptions(cfg_.expert));
  observer_ = std::make_unique<Observer>(town_, route, rig_, cfg_.privileged);
  episode_ = std::make_unique<Episode>(
      scenario_->world(), Driver{scenario_->ego(), nullptr}, scenario_->others(),
      std::vector<EpisodeSink*>{monitor_.get(), reward_.get(), speed_.get()}, maxTicks(),
      scenario_->controllers());
  episode_->begin();
  constants_ = Fields();
  observer_->constants(constants_);
  infractions_seen_ = 0;
  info_ = StepInfo();
  observe();
}

uint64_t EnvCore::maxTicks() const {
  const double tick_s = scenario_->world().config().tick_s;
  uint64_t n = monitor_->tickLimit(tick_s);
  if (cfg_.max_seconds > 0)
    n = std::min(n, static_cast<uint64_t>(cfg_.max_seconds / tick_s));  // as eval cuts a suite
  return n;
}

const RouteLog& EnvCore::log() const { return monitor_->log(); }

bool EnvCore::done() const { return !episode_ || episode_->done(); }

void EnvCore::step(const VehicleControl& control) {
  if (!episode_) throw std::logic_error("Env.step: call reset() first");
  if (episode_->done())
    throw std::logic_error("Env.step: the episode is over (terminated or truncated); call reset()");
  episode_->step(control);
  info_ = StepInfo();
  info_.previous_flow = observer_->previousFlow(scenario_->world());
  info_.reward = reward_->last().total();
  const auto& all = monitor_->log().infractions;
  info_.infractions.assign(all.begin() + static_cast<long>(infractions_seen_), all.end());
  infractions_seen_ = all.size();
  if (episode_->done()) {
    // The route's end may add the reward's terminal penalty (unfinished: -1):
    // it belongs to this last tick, so that the rewards sum to eval's.
    const double before = reward_->total();
    episode_->end();
    info_.reward += reward_->total() - before;
    info_.terminated = monitor_->wantsStop() && monitor_->endReason() != "timeout";
    info_.truncated = !info_.terminated;
    info_.end_reason = monitor_->endReason().empty() ? "tick limit" : monitor_->endReason();
  }
  observe();
}

void EnvCore::driveExpert(uint64_t steps) {
  if (!expert_) throw std::logic_error("EnvCore::driveExpert: the Env has no expert");
  for (uint64_t k = 0; k < steps; ++k) {
    if (done()) reset(route_seed_ + 1, repetition_);
    step(expert_control_);
  }
}

void EnvCore::observe() {
  obs_ = Fields();
  observer_->observe(scenario_->world(), scenario_->ego(), obs_);
  // The expert chooses in the state the ego's agent would see in the loop:
  // after the walkers and the other drivers have made their choices.
  if (!episode_->done()) episode_->prepare();
  if (expert_) {
    const VehicleControl c = expert_->act(scenario_->world(), scenario_->ego());
    putAction("expert/action", c, obs_);
    putControl("expert/control", c, obs_);
    expert_control_ = {static_cast<float>(c.throttle), static_cast<float>(c.brake),
                       static_cast<float>(c.steer)};
  }
  scoreSoFar();
}

void EnvCore::scoreSoFar() {
  const RouteScore s = scoreRoute(monitor_->log());
  info_.route_completion = s.route_completion;
  info_.driving_score = s.driving_score;
  info_.infraction_penalty = s.infraction_penalty;
  info_.tick = episode_->result().ticks;
  info_.sim_time = episode_->result().sim_seconds;
}

const Field* EnvCore::videoFrame() const {
  for (const Field& f : obs_.items)
    if (f.name.rfind("cameras/", 0) == 0 && f.name.size() > 4 &&
        f.name.compare(f.name.size() - 4, 4, "/rgb") == 0)
      return &f;
  return nullptr;
}

}  // namespace dt::py
