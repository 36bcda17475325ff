// What an episode records about its route: the infractions, as the route
// monitor (agents/monitors.h) logs them, the dataset's cleaning rule
// (agents/dataset/dataset.h) reads them and the leaderboard (eval/leaderboard.h)
// scores them. Plain data, so that every layer that needs it can include it.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace dt {

struct Infraction {
  Infraction() = default;
  Infraction(std::string type_, double t_, std::string with_ = "")
      : type(std::move(type_)), t(t_), with(std::move(with_)) {}
  std::string type;
  double t = 0;  // seconds into the route
  // Collisions: what was hit (vehicle, parked car, walker, building, or a prop's kind).
  std::string with;
  template <class A>
  void state(A& a) {
    a(type, t, with);
  }
};

struct RouteLog {
  double route_length_m = 0;
  double distance_completed_m = 0;  // along the route
  double outside_lanes_m = 0;       // of the distance completed
  bool completed = false;
  std::vector<Infraction> infractions;
  template <class A>
  void state(A& a) {
    a(route_length_m, distance_completed_m, outside_lanes_m, completed, infractions);
  }
};

}  // namespace dt
