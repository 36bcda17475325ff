#include "app/bridge/env_core.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "agents/collect/observer.h"
#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "eval/leaderboard.h"
#include "planners/motion.h"
#include "world/towns/town_catalog.h"
#include "world/weather.h"

namespace dt::py {

void Fields::put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
                 const void* data) {
  size_t n = dtypeSize(type);
  for (size_t d : shape) n *= d;
  const auto* p = static_cast<const uint8_t*>(data);
  items.push_back({name, type, shape, std::vector<uint8_t>(p, p + n)});  // one copy, no zeroing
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
  if (cfg_.agents < 1 || cfg_.agents > 64) throw InputError("agents: give 1 to 64 cars");
  cfg_.scene.extra_egos = cfg_.agents - 1;
  town_ = townFor(cfg_.town);  // throws naming the valid towns and styles
}

// One car driven from outside: its route's monitor, reward and speed, what
// it observes, its expert, and what it was told last.
struct EnvCore::Car {
  int vehicle = -1;
  std::unique_ptr<RouteMonitor> monitor;
  std::unique_ptr<RewardMonitor> reward;
  std::unique_ptr<SpeedMonitor> speed;
  std::unique_ptr<Observer> observer;
  std::unique_ptr<Expert> expert;
  Fields obs;
  StepInfo info;
  size_t infractions_seen = 0;
  uint64_t tick_limit = 0;
  bool done = false;              // reported ended
  VehicleControl expert_control;  // the last observation's expert/control, as f32
};

// Every car's monitors as the Episode's sinks, each ticked with its own
// vehicle and the control it drove with; a finished car's no longer. The
// episode's end is the cars' (EnvCore decides), not any one monitor's.
class EnvCore::CarSinks : public EpisodeSink {
 public:
  explicit CarSinks(std::vector<std::unique_ptr<Car>>& cars) : cars_(&cars) {}
  // The cars' vector moved to another EnvCore (loadState swaps a set-up in).
  void rebind(std::vector<std::unique_ptr<Car>>& cars) { cars_ = &cars; }
  void begin(const World& w, int) override {
    for (auto& c : *cars_) {
      c->monitor->begin(w, c->vehicle);
      c->reward->begin(w, c->vehicle);
      c->speed->begin(w, c->vehicle);
    }
  }
  void tick(const World& w, int ego, const VehicleControl& applied) override {
    for (auto& c : *cars_) {
      if (c->done) continue;
      const VehicleControl u = c->vehicle == ego ? applied : w.actor(c->vehicle).control;
      c->monitor->tick(w, c->vehicle, u);
      c->reward->tick(w, c->vehicle, u);
      c->speed->tick(w, c->vehicle, u);
    }
  }
  std::string sinkName() const override { return "the cars' monitors"; }
  // Each car's, in order; the rest of a car is EnvCore's (saveState).
  void saveState(StateWriter& w) const override {
    for (const auto& c : *cars_) {
      c->monitor->saveState(w);
      c->reward->saveState(w);
      c->speed->saveState(w);
    }
  }
  void loadState(StateReader& r) override {
    for (auto& c : *cars_) {
      c->monitor->loadState(r);
      c->reward->loadState(r);
      c->speed->loadState(r);
    }
  }

 private:
  std::vector<std::unique_ptr<Car>>* cars_;
};

EnvCore::~EnvCore() = default;

EnvCore::Car& EnvCore::car(int k) { return *cars_.at(static_cast<size_t>(k)); }
const EnvCore::Car& EnvCore::car(int k) const { return *cars_.at(static_cast<size_t>(k)); }
const std::vector<Field>& EnvCore::observation(int k) const { return car(k).obs.items; }
const StepInfo& EnvCore::info(int k) const { return car(k).info; }
bool EnvCore::carDone(int k) const { return car(k).done; }
const RouteLog& EnvCore::log(int k) const { return car(k).monitor->log(); }

void EnvCore::reset(uint64_t route_seed, int repetition) {
  setUp(route_seed, repetition);
  observe();
}

void EnvCore::setUp(uint64_t route_seed, int repetition) {
  episode_.reset();
  sinks_.reset();
  cars_.clear();
  route_seed_ = route_seed;
  repetition_ = repetition;
  ScenarioSpec spec = cfg_.scene;
  spec.route_seed = route_seed;
  spec.repetition = repetition;
  scenario_ = std::make_unique<Scenario>(town_, spec);
  const double tick_s = scenario_->world().config().tick_s;
  max_ticks_ = 0;
  for (size_t k = 0; k < scenario_->egos().size(); ++k) {
    const Route& route = scenario_->egoRoutes()[k];
    auto c = std::make_unique<Car>();
    c->vehicle = scenario_->egos()[k];
    c->monitor = std::make_unique<RouteMonitor>(*town_, route);
    c->monitor->markParked(scenario_->parkedIds());
    c->reward = std::make_unique<RewardMonitor>(*town_, route, *c->monitor);
    c->speed = std::make_unique<SpeedMonitor>(*town_);
    if (!cfg_.expert.empty())
      c->expert = std::make_unique<Expert>(*town_, route, scenario_->expertOptions(cfg_.expert));
    c->observer = std::make_unique<Observer>(town_, route, rig_, cfg_.privileged);
    c->tick_limit = c->monitor->tickLimit(tick_s);
    if (cfg_.max_seconds > 0)  // cut as eval cuts a suite
      c->tick_limit = std::min(c->tick_limit, static_cast<uint64_t>(cfg_.max_seconds / tick_s));
    max_ticks_ = std::max(max_ticks_, c->tick_limit);
    cars_.push_back(std::move(c));
  }
  sinks_ = std::make_unique<CarSinks>(cars_);
  episode_ = std::make_unique<Episode>(scenario_->world(), Driver{scenario_->ego(), nullptr},
                                       scenario_->others(), std::vector<EpisodeSink*>{sinks_.get()},
                                       max_ticks_, scenario_->controllers());
  episode_->begin();
  constants_ = Fields();
  cars_.front()->observer->constants(constants_);
}

bool EnvCore::done() const {
  if (!episode_ || episode_->done()) return true;
  for (const auto& c : cars_)
    if (!c->done) return false;
  return true;
}

void EnvCore::step(const std::vector<VehicleControl>& controls) {
  if (!episode_) throw std::logic_error("Env.step: call reset() first");
  if (done())
    throw std::logic_error("Env.step: the episode is over (terminated or truncated); call reset()");
  if (controls.size() != cars_.size())
    throw std::logic_error("Env.step: one control per car expected");
  World& w = scenario_->world();
  // The ego's control goes through the Episode; the other cars' onto the
  // World now, after prepare(), as the Episode puts the ego's. A finished car stands.
  for (size_t k = 1; k < cars_.size(); ++k)
    w.applyControl(cars_[k]->vehicle, cars_[k]->done ? VehicleControl{0, 1, 0} : controls[k]);
  episode_->step(cars_[0]->done ? VehicleControl{0, 1, 0} : controls[0]);
  const uint64_t tick = episode_->result().ticks;
  for (auto& c : cars_) {
    if (c->done) {
      c->info = StepInfo();
      continue;
    }
    StepInfo& i = c->info;
    i = StepInfo();
    i.previous_flow = c->observer->previousFlow(w);
    i.reward = c->reward->last().total();
    const auto& all = c->monitor->log().infractions;
    i.infractions.assign(all.begin() + static_cast<long>(c->infractions_seen), all.end());
    c->infractions_seen = all.size();
    if (c->monitor->wantsStop() || tick >= c->tick_limit) {
      // The route's end may add the reward's terminal penalty (unfinished:
      // -1): it belongs to this last tick, so that the rewards sum to eval's.
      const double before = c->reward->total();
      c->reward->end(w, c->vehicle);
      i.reward += c->reward->total() - before;
      i.terminated = c->monitor->wantsStop() && c->monitor->endReason() != "timeout";
      i.truncated = !i.terminated;
      i.end_reason = c->monitor->outcome();
      c->done = true;
    }
  }
  if (done()) episode_->end();
  observe();
}

void EnvCore::driveExpert(uint64_t steps) {
  if (cars_.empty() || !cars_[0]->expert)
    throw std::logic_error("EnvCore::driveExpert: the Env has no expert");
  for (uint64_t k = 0; k < steps; ++k) {
    if (done()) reset(route_seed_ + 1, repetition_);
    step(cars_[0]->expert_control);
  }
}

std::vector<FieldSpec> EnvCore::observationFields() const {
  std::vector<FieldSpec> f =
      observedFields(rig_ ? &*rig_ : nullptr, cfg_.privileged, town_->lights().size());
  if (!cfg_.expert.empty()) {
    f.push_back({"expert/action", Dtype::F32, {2}});
    f.push_back({"expert/control", Dtype::F32, {3}});
  }
  return f;
}

void EnvCore::observe() {
  World& w = scenario_->world();
  for (auto& c : cars_) {
    c->obs = Fields();
    c->observer->observe(w, c->vehicle, c->obs);
  }
  // The experts choose in the state the ego's agent would see in the loop:
  // after the walkers and the other drivers have made their choices.
  if (!done()) episode_->prepare();
  const uint64_t tick = episode_->result().ticks;
  for (auto& c : cars_) {
    if (c->expert) {
      const VehicleControl e = c->expert->act(w, c->vehicle);
      putAction("expert/action", e, c->obs);
      putControl("expert/control", e, c->obs);
      c->expert_control = {static_cast<float>(e.throttle), static_cast<float>(e.brake),
                           static_cast<float>(e.steer)};
    }
    const RouteScore s = scoreRoute(c->monitor->log());
    c->info.route_completion = s.route_completion;
    c->info.driving_score = s.driving_score;
    c->info.infraction_penalty = s.infraction_penalty;
    c->info.tick = tick;
    c->info.sim_time = episode_->result().sim_seconds;
  }
}

namespace {

constexpr const char* kEnvKind = "env";

// What an Env's state is of, field by field: a state fits an EnvCore whose
// every one is the same.
std::vector<std::pair<std::string, std::string>> identity(const EnvConfig& c) {
  const ScenarioSpec& s = c.scene;
  const auto num = [](double v) {
    std::ostringstream o;
    o.precision(17);
    o << v;
    return o.str();
  };
  return {{"town", c.town},
          {"weather", s.weather},
          {"rig", c.rig ? *c.rig : "None"},
          {"privileged", c.privileged ? "True" : "False"},
          {"expert", c.expert.empty() ? "None" : c.expert},
          {"agents", std::to_string(c.agents)},
          {"route_length_m", num(s.min_route_m) + ", " + num(s.max_route_m)},
          {"vehicles", std::to_string(s.vehicles)},
          {"walkers", std::to_string(s.walkers)},
          {"jaywalkers", num(s.jaywalkers)},
          {"parked_per_km", std::to_string(s.parked_per_km)},
          {"max_seconds", num(c.max_seconds)}};
}

}  // namespace

std::string EnvCore::saveState() const {
  StateWriter w;
  w(identity(cfg_), running());
  if (running()) {
    w(route_seed_, repetition_, max_ticks_);
    episode_->saveState(w);
    for (const auto& c : cars_) {
      w(c->obs.items, c->info, c->infractions_seen, c->tick_limit, c->done, c->expert_control,
        c->expert != nullptr);
      if (c->expert) c->expert->saveState(w);
      const_cast<Observer&>(*c->observer).state(w);
    }
  }
  return sealState(kEnvKind, w.take());
}

void EnvCore::loadState(const std::string& sealed) {
  const std::string what = "the Env's state";
  const std::string payload = openState(kEnvKind, sealed, what);
  StateReader r(payload, what);
  std::vector<std::pair<std::string, std::string>> theirs;
  bool running = false;
  r(theirs, running);
  const auto mine = identity(cfg_);
  for (size_t i = 0; i < mine.size(); ++i) {
    if (i >= theirs.size() || theirs[i].first != mine[i].first) r.fail("its options");
    if (theirs[i].second != mine[i].second)
      throw StateError(what + " is of an Env with " + mine[i].first + "=" + theirs[i].second +
                       "; this one has " + mine[i].first + "=" + mine[i].second);
  }
  if (theirs.size() != mine.size()) r.fail("its options");
  if (!running) {
    r.finish();
    episode_.reset();
    sinks_.reset();
    cars_.clear();
    scenario_.reset();
    return;
  }
  uint64_t route_seed = 0, max_ticks = 0;
  int repetition = 0;
  r(route_seed, repetition, max_ticks);
  // Into a new set-up of that episode, swapped in once every byte has fitted.
  EnvCore twin(cfg_);
  twin.setUp(route_seed, repetition);
  if (twin.max_ticks_ != max_ticks) r.fail("the tick limit");
  twin.episode_->loadState(r);
  for (auto& c : twin.cars_) {
    bool has_expert = false;
    r(c->obs.items, c->info, c->infractions_seen, c->tick_limit, c->done, c->expert_control,
      has_expert);
    if (has_expert != (c->expert != nullptr)) r.fail("the expert");
    for (const Field& f : c->obs.items) {  // numpy will read shape x dtype bytes of each
      r.check(static_cast<int>(f.type) >= 0 && f.type <= Dtype::F64, "the type of " + f.name);
      size_t n = dtypeSize(f.type);
      for (size_t d : f.shape) n = d == 0 || n <= f.bytes.size() / d ? n * d : f.bytes.size() + 1;
      r.check(n == f.bytes.size(), "the size of " + f.name);
    }
    if (c->expert) c->expert->loadState(r);
    c->observer->state(r);
  }
  r.finish();
  std::swap(scenario_, twin.scenario_);
  std::swap(cars_, twin.cars_);
  std::swap(sinks_, twin.sinks_);
  std::swap(episode_, twin.episode_);
  std::swap(constants_, twin.constants_);
  sinks_->rebind(cars_);
  if (twin.sinks_) twin.sinks_->rebind(twin.cars_);
  max_ticks_ = max_ticks;
  route_seed_ = route_seed;
  repetition_ = repetition;
}

std::unique_ptr<EnvCore> EnvCore::fork() const {
  auto twin = std::make_unique<EnvCore>(cfg_);
  twin->loadState(saveState());
  return twin;
}

double EnvCore::tickSeconds() const {
  return scenario_ ? scenario_->world().config().tick_s : WorldConfig{}.tick_s;
}

const Field* EnvCore::videoFrame() const {
  if (cars_.empty()) return nullptr;
  for (const Field& f : cars_.front()->obs.items)
    if (f.name.rfind("cameras/", 0) == 0 && f.name.size() > 4 &&
        f.name.compare(f.name.size() - 4, 4, "/rgb") == 0)
      return &f;
  return nullptr;
}

}  // namespace dt::py
