#include "agents/driven_scenario.h"

#include <cstdint>

namespace dt {

DrivenScenario::DrivenScenario(const TownPtr& town, const ScenarioSpec& spec)
    : sc_(town, spec),
      expert_(*town, sc_.route(), sc_.expertOptions()),
      cursor_(sc_.route(), *town),
      episode_(sc_.world(), {sc_.ego(), &expert_}, sc_.others(), {}, UINT64_MAX,
               sc_.controllers()) {
  episode_.begin();
  updateCursor();
}

DrivenScenario::~DrivenScenario() { episode_.end(); }

void DrivenScenario::step() {
  episode_.step();
  updateCursor();
}

void DrivenScenario::updateCursor() {
  const ActorState e = sc_.world().actor(sc_.ego());
  cursor_.update(Vec2(e.position[0], e.position[1]));
}

}  // namespace dt
