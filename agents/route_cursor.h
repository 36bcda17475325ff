// The ego's place along its route: waypoints 1 m apart, the nearest one within
// the next 40 found each tick. It gives the high-level command and the stretch
// of route the 64 x 64 route map draws (20 m behind to 80 m ahead). The
// dataset's Recorder and the learned MilePolicy share it, so a learned agent
// sees its route exactly as its training data did.
#pragma once

#include <vector>

#include "planners/route.h"
#include "world/util/state_io.h"

namespace dt {

class RouteCursor {
 public:
  RouteCursor(const Route& route, const Town& town);
  void update(const Vec2& position);
  Command command() const;
  std::vector<Vec2> mapPoints() const;
  bool empty() const { return waypoints_.empty(); }
  template <class A>
  void state(A& a) {
    a(i_);
    if (i_ > waypoints_.size()) throw StateError("the state is of a cursor on another route");
  }

 private:
  std::vector<Waypoint> waypoints_;
  size_t i_ = 0;
};

}  // namespace dt
