// A Scenario whose ego the expert drives, stepped a tick at a time through the
// one Episode loop, with the ego's place along its route: the scene `render`,
// the benchmarks and the renderer's tests look at. Scored, the route monitor
// and the reward watch the ego too (and may end the episode). It forks:
// bench fork and the fork tests drive it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "agents/route_cursor.h"
#include "agents/scenario.h"

namespace dt {

class DrivenScenario {
 public:
  DrivenScenario(const TownPtr& town, const ScenarioSpec& spec, bool scored = false);
  ~DrivenScenario();
  DrivenScenario(const DrivenScenario&) = delete;
  DrivenScenario& operator=(const DrivenScenario&) = delete;

  void step();
  // The ego drives `control` this tick instead of its expert.
  void step(const VehicleControl& control);
  bool done() const { return episode_.done(); }
  World& world() { return sc_.world(); }
  const World& world() const { return sc_.world(); }
  int ego() const { return sc_.ego(); }
  const Scenario& scenario() const { return sc_; }
  const Expert& expert() const { return expert_; }
  // Scored only (else null).
  const RouteMonitor* monitor() const { return monitor_.get(); }
  const RewardMonitor* reward() const { return reward_.get(); }
  // The stretch of route the route map draws (agents/route_cursor.h).
  std::vector<Vec2> routeMap() const { return cursor_.mapPoints(); }
  // Ticks so far and the wall time of each phase (physics is World::tick).
  const EpisodeResult& result() const { return episode_.result(); }

  // Forks (docs/world.md): the whole scene as sealed bytes; loadState() puts
  // a scene of the same town and spec in that state (StateError otherwise);
  // fork() is a new, independent scene in this one's state.
  std::string saveState() const;
  void loadState(const std::string& sealed);
  std::unique_ptr<DrivenScenario> fork() const;

 private:
  void updateCursor();
  std::string payload() const;  // the state, unsealed
  TownPtr town_;
  ScenarioSpec spec_;
  bool scored_;
  Scenario sc_;
  Expert expert_;
  RouteCursor cursor_;
  std::unique_ptr<RouteMonitor> monitor_;
  std::unique_ptr<RewardMonitor> reward_;
  Episode episode_;
};

}  // namespace dt
