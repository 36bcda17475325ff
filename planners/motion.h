// Motion planning with OMPL in SE(2): Reeds-Shepp curves (Dubins aborted under
// RRT* in dubinsRSR: Debian builds OMPL with its asserts) between a start and a goal pose, any
// validity predicate (the caller decides what is free: drivable corridor,
// other actors' predicted footprints), planners chosen by name and a bounded
// amount of work. Sampling (and the planner's own generator, where OMPL lets a
// subclass reach it) is seeded per request, and a plan stops once it has spent
// a number of state validity checks, so rrtconnect, rrtstar and sst repeat
// their path for a request whatever the machine's load; a wall-clock budget
// stays as a safety cap. bitstar and prmstar (whose generators are private,
// and prmstar grows its roadmap in a second thread), and any request with
// max_checks = 0, need not repeat.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "world/geometry.h"

namespace dt {

struct MotionRequest {
  Pose2 start, goal;
  Vec2 lo{0, 0}, hi{0, 0};                  // workspace bounds (m)
  std::function<bool(const Pose2&)> valid;  // true where the vehicle may be
  double turning_radius = 5.0;              // m
  long max_checks = 0;                      // validity checks before giving up; 0: the clock alone
  double time_budget_s = 0.05;  // s: wall-clock cap (the only budget when max_checks = 0)
  double goal_tolerance = 0.5;  // in Reeds-Shepp distance
  uint64_t seed = 1;
};

struct MotionPlan {
  bool solved = false;      // an exact path to the goal was found
  std::vector<Pose2> path;  // every ~0.5 m
  double length = 0;
  double plan_time_s = 0;
  long checks = 0;  // state validity checks made
  std::string planner;
};

// Planner names: rrtconnect, rrtstar, bitstar, prmstar (geometric, Reeds-Shepp), and sst
// (control space: a kinematic bicycle driven forwards).
const std::vector<std::string>& motionPlanners();
std::string validMotionPlanners();
// Throws InputError for an unknown planner name.
MotionPlan planMotion(const std::string& planner, const MotionRequest& req);

}  // namespace dt
