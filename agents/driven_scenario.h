// A Scenario whose ego the expert drives, stepped a tick at a time through the
// one Episode loop, with the ego's place along its route: the scene `render`,
// the benchmarks and the renderer's tests look at.
#pragma once

#include <vector>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/route_cursor.h"
#include "agents/scenario.h"

namespace dt {

class DrivenScenario {
 public:
  DrivenScenario(const TownPtr& town, const ScenarioSpec& spec);
  ~DrivenScenario();
  DrivenScenario(const DrivenScenario&) = delete;
  DrivenScenario& operator=(const DrivenScenario&) = delete;

  void step();
  World& world() { return sc_.world(); }
  const World& world() const { return sc_.world(); }
  int ego() const { return sc_.ego(); }
  const Scenario& scenario() const { return sc_; }
  // The stretch of route the route map draws (agents/route_cursor.h).
  std::vector<Vec2> routeMap() const { return cursor_.mapPoints(); }
  // Ticks so far and the wall time of each phase (physics is World::tick).
  const EpisodeResult& result() const { return episode_.result(); }

 private:
  void updateCursor();
  Scenario sc_;
  Expert expert_;
  RouteCursor cursor_;
  Episode episode_;
};

}  // namespace dt
