// Route planning on the lane graph: A* from a start to a goal over lane
// successors and lane changes, giving the lanes to drive, CARLA-style
// high-level commands along them and a waypoint list; and random routes of a
// requested length for evaluation suites.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "world/command.h"
#include "world/town.h"

namespace dt {

struct RouteStep {
  LaneId lane = kNone;
  Command command = Command::FollowLane;
  double s_begin = 0, s_end = 0;  // the part of the lane driven
  template <class A>
  void state(A& a) {
    a(lane, command, s_begin, s_end);
  }
};

struct Waypoint {
  Pose2 pose;
  LaneId lane = kNone;
  double s = 0;
  Command command = Command::FollowLane;
};

struct Route {
  std::vector<RouteStep> steps;
  double length = 0;  // metres along the lanes driven (a lane change counts its lane-change cost)
  std::vector<Waypoint> waypoints(const Town& town, double spacing = 2.0) const;
  // Where a vehicle driving it starts: on its first lane, facing along it.
  Pose2 start(const Town& town) const;
  template <class A>
  void state(A& a) {
    a(steps, length);
  }
};

struct NoRoute : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RoutePlanner {
 public:
  explicit RoutePlanner(const Town& town, double lane_change_cost = 15.0);
  // From (lane, s) to (lane, s). Throws NoRoute naming both ends when the goal
  // cannot be reached, std::out_of_range for a lane that does not exist.
  Route plan(LaneId start_lane, double start_s, LaneId goal_lane, double goal_s) const;
  // From a pose (its nearest lane in its heading) to a point (its nearest lane).
  Route plan(const Pose2& start, const Vec2& goal) const;
  // A route of at least `min_length` metres from a seeded random start to a goal
  // chosen among lanes about that far away (as the crow flies, then planned).
  Route random(double min_length, double max_length, uint64_t seed) const;
  // The same from a given start (traffic that drives on when its route ends).
  Route randomFrom(LaneId lane, double s, double min_length, double max_length,
                   uint64_t seed) const;
  // The shortest and longest of the routes between `pairs` seeded random
  // pairs of spawn points (those that connect): what lengths random() can
  // offer, for messages when it cannot. {0, 0} for a town without spawns.
  std::pair<double, double> lengthRange(int pairs = 400, uint64_t seed = 1) const;

 private:
  const Town& town_;
  double lane_change_cost_;
};

}  // namespace dt
