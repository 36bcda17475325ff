#include "agents/driven_scenario.h"

#include <cstdint>

namespace dt {

namespace {
constexpr const char* kKind = "driven scenario";

std::vector<EpisodeSink*> sinksOf(RouteMonitor* m, RewardMonitor* r) {
  if (!m) return {};
  return {m, r};
}
}  // namespace

DrivenScenario::DrivenScenario(const TownPtr& town, const ScenarioSpec& spec, bool scored)
    : town_(town),
      spec_(spec),
      scored_(scored),
      sc_(town, spec),
      expert_(*town, sc_.route(), sc_.expertOptions()),
      cursor_(sc_.route(), *town),
      monitor_(scored ? std::make_unique<RouteMonitor>(*town, sc_.route()) : nullptr),
      reward_(scored ? std::make_unique<RewardMonitor>(*town, sc_.route(), *monitor_) : nullptr),
      episode_(sc_.world(), {sc_.ego(), &expert_}, sc_.others(),
               sinksOf(monitor_.get(), reward_.get()),
               scored ? monitor_->tickLimit(sc_.world().config().tick_s) : UINT64_MAX,
               sc_.controllers()) {
  if (monitor_) monitor_->markParked(sc_.parkedIds());
  episode_.begin();
  updateCursor();
}

DrivenScenario::~DrivenScenario() {
  if (!episode_.ended()) episode_.end();
}

void DrivenScenario::step() {
  episode_.step();
  updateCursor();
}

void DrivenScenario::step(const VehicleControl& control) {
  episode_.step(control);
  updateCursor();
}

void DrivenScenario::updateCursor() {
  const ActorState e = sc_.world().actor(sc_.ego());
  cursor_.update(Vec2(e.position[0], e.position[1]));
}

std::string DrivenScenario::payload() const {
  StateWriter w;
  episode_.saveState(w);
  const_cast<RouteCursor&>(cursor_).state(w);
  return w.take();
}

std::string DrivenScenario::saveState() const { return sealState(kKind, payload()); }

void DrivenScenario::loadState(const std::string& sealed) {
  const std::string wanted = openState(kKind, sealed, "the scene's state");
  const auto load = [this](const std::string& bytes) {
    StateReader r(bytes, "the scene's state");
    episode_.loadState(r);
    cursor_.state(r);
    r.finish();
  };
  // A state can be found not to fit halfway (a walker's after the World's):
  // then the scene goes back to where it was.
  const std::string before = payload();
  try {
    load(wanted);
  } catch (...) {
    load(before);
    throw;
  }
}

std::unique_ptr<DrivenScenario> DrivenScenario::fork() const {
  auto twin = std::make_unique<DrivenScenario>(town_, spec_, scored_);
  twin->loadState(saveState());
  return twin;
}

}  // namespace dt
