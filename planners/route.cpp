#include "planners/route.h"

#include <algorithm>
#include <limits>
#include <queue>
#include <random>

namespace dt {

RoutePlanner::RoutePlanner(const Town& town, double lane_change_cost)
    : town_(town), lane_change_cost_(lane_change_cost) {}

namespace {

Command laneCommand(const Lane& l) {
  if (!l.isConnector()) return Command::FollowLane;
  switch (l.turn) {
    case Turn::Left:
      return Command::Left;
    case Turn::Right:
      return Command::Right;
    default:
      return Command::Straight;
  }
}

}  // namespace

Route RoutePlanner::plan(LaneId start_lane, double start_s, LaneId goal_lane, double goal_s) const {
  const size_t n = town_.lanes().size();
  for (LaneId l : {start_lane, goal_lane})
    if (l < 0 || static_cast<size_t>(l) >= n)
      throw std::out_of_range("route: no lane " + std::to_string(l));
  const Vec2 goal_p = town_.lane(goal_lane).centre.pointAt(goal_s);
  // A state is a lane and where it was entered: at its start (0), or at the
  // start position's s, reached from the start lane by lane changes (1).
  auto entryOf = [&](size_t state) { return state % 2 ? start_s : 0.0; };
  struct Label {
    double g = std::numeric_limits<double>::infinity();
    long parent = -1;
    Command how = Command::FollowLane;
  };
  std::vector<Label> label(2 * n);
  // Admissible: the straight line from the entry point to the goal (minus a
  // metre of slack for the polyline's sampling) never exceeds the driven distance.
  auto h = [&](size_t state) {
    const Vec2 p = town_.lane(static_cast<LaneId>(state / 2)).centre.pointAt(entryOf(state));
    return std::max(0.0, (p - goal_p).norm() - 1.0);
  };
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const size_t start = 2 * static_cast<size_t>(start_lane) + 1;
  label[start] = {0.0, -1, laneCommand(town_.lane(start_lane))};
  open.push({h(start), start});
  std::vector<char> closed(2 * n, 0);
  double best = std::numeric_limits<double>::infinity();
  long best_state = -1;
  while (!open.empty()) {
    // Plain variables, not a structured binding: the lambda below captures st.
    const double f = open.top().first;
    const size_t st = open.top().second;
    open.pop();
    if (closed[st]) continue;
    if (f >= best) break;
    closed[st] = 1;
    const LaneId id = static_cast<LaneId>(st / 2);
    const Lane& l = town_.lane(id);
    const double entry = entryOf(st), g = label[st].g;
    if (id == goal_lane && entry <= goal_s + 1e-9 && g + (goal_s - entry) < best) {
      best = g + (goal_s - entry);
      best_state = static_cast<long>(st);
    }
    auto relax = [&](size_t m, double cost, Command how) {
      if (closed[m] || g + cost >= label[m].g) return;
      label[m] = {g + cost, static_cast<long>(st), how};
      open.push({g + cost + h(m), m});
    };
    for (LaneId m : l.successors)
      relax(2 * static_cast<size_t>(m), l.length() - entry, laneCommand(town_.lane(m)));
    // A lane change keeps the entry point: the neighbour is driven from there.
    if (l.left != kNone && l.may_change_left)
      relax(2 * static_cast<size_t>(l.left) + st % 2, lane_change_cost_, Command::ChangeLaneLeft);
    if (l.right != kNone && l.may_change_right)
      relax(2 * static_cast<size_t>(l.right) + st % 2, lane_change_cost_, Command::ChangeLaneRight);
  }
  if (best_state < 0)
    throw NoRoute("no route from lane " + std::to_string(start_lane) + " at s " +
                  std::to_string(start_s) + " to lane " + std::to_string(goal_lane) + " at s " +
                  std::to_string(goal_s));
  std::vector<size_t> chain;
  for (long st = best_state; st >= 0; st = label[static_cast<size_t>(st)].parent)
    chain.push_back(static_cast<size_t>(st));
  std::reverse(chain.begin(), chain.end());
  Route r;
  r.length = best;
  for (size_t i = 0; i < chain.size(); ++i) {
    RouteStep step;
    step.lane = static_cast<LaneId>(chain[i] / 2);
    step.command = label[chain[i]].how;
    step.s_begin = entryOf(chain[i]);
    const bool changes_next =
        i + 1 < chain.size() && (label[chain[i + 1]].how == Command::ChangeLaneLeft ||
                                 label[chain[i + 1]].how == Command::ChangeLaneRight);
    // A lane left by a lane change is only touched at its entry point.
    step.s_end = i + 1 == chain.size()
                     ? goal_s
                     : (changes_next ? step.s_begin : town_.lane(step.lane).length());
    r.steps.push_back(step);
  }
  return r;
}

Route RoutePlanner::plan(const Pose2& start, const Vec2& goal) const {
  const LaneFrame a = town_.nearestLane(start.p, start.yaw);
  const LaneFrame b = town_.nearestLane(goal);
  if (a.lane == kNone || b.lane == kNone)
    throw NoRoute("route: start or goal is not near any lane");
  return plan(a.lane, a.s, b.lane, b.s);
}

Route RoutePlanner::random(double min_length, double max_length, uint64_t seed) const {
  std::mt19937_64 rng(seed);
  const auto& spawns = town_.vehicleSpawns();
  if (spawns.empty()) throw NoRoute("route: the town has no spawn points");
  for (int attempt = 0; attempt < 200; ++attempt) {
    const SpawnPoint& a = spawns[rng() % spawns.size()];
    const SpawnPoint& b = spawns[rng() % spawns.size()];
    const double crow = (a.pose.p - b.pose.p).norm();
    if (crow < 0.5 * min_length || crow > max_length) continue;
    try {  // an imported map need not be strongly connected
      Route r = plan(a.lane, a.s, b.lane, b.s);
      if (r.length >= min_length && r.length <= max_length) return r;
    } catch (const NoRoute&) {
    }
  }
  throw NoRoute("route: no route of " + std::to_string(min_length) + "-" +
                std::to_string(max_length) + " m found in town " + town_.name());
}

Route RoutePlanner::randomFrom(LaneId lane, double s, double min_length, double max_length,
                               uint64_t seed) const {
  std::mt19937_64 rng(seed);
  const auto& spawns = town_.vehicleSpawns();
  if (spawns.empty()) throw NoRoute("route: the town has no spawn points");
  const Vec2 from = town_.lane(lane).centre.pointAt(s);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const SpawnPoint& b = spawns[rng() % spawns.size()];
    const double crow = (from - b.pose.p).norm();
    if (crow < 0.5 * min_length || crow > max_length) continue;
    try {
      Route r = plan(lane, s, b.lane, b.s);
      if (r.length >= min_length && r.length <= max_length) return r;
    } catch (const NoRoute&) {
    }
  }
  throw NoRoute("route: no route of " + std::to_string(min_length) + "-" +
                std::to_string(max_length) + " m from lane " + std::to_string(lane) + " in town " +
                town_.name());
}

std::pair<double, double> RoutePlanner::lengthRange(int pairs, uint64_t seed) const {
  std::mt19937_64 rng(seed);
  const auto& spawns = town_.vehicleSpawns();
  if (spawns.empty()) return {0, 0};
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (int k = 0; k < pairs; ++k) {
    const size_t i = rng() % spawns.size(), j = rng() % spawns.size();
    if (i == j) continue;
    const SpawnPoint& a = spawns[i];
    const SpawnPoint& b = spawns[j];
    try {
      const double len = plan(a.lane, a.s, b.lane, b.s).length;
      lo = std::min(lo, len);
      hi = std::max(hi, len);
    } catch (const NoRoute&) {
    }
  }
  return hi > 0 ? std::make_pair(lo, hi) : std::make_pair(0.0, 0.0);
}

Pose2 Route::start(const Town& town) const {
  const RouteStep& s0 = steps.front();
  return town.lane(s0.lane).centre.poseAt(s0.s_begin);
}

std::vector<Waypoint> Route::waypoints(const Town& town, double spacing) const {
  std::vector<Waypoint> out;
  for (size_t i = 0; i < steps.size(); ++i) {
    const RouteStep& st = steps[i];
    const Lane& l = town.lane(st.lane);
    // Every step contributes its entry point (a lane left by a lane change has
    // only that), then points every `spacing` metres; the goal ends the list.
    for (double s = st.s_begin; s < st.s_end - 1e-9 || s == st.s_begin; s += spacing) {
      out.push_back({l.centre.poseAt(s), st.lane, s, st.command});
      if (st.s_end <= st.s_begin) break;
    }
    if (i + 1 == steps.size() && st.s_end > st.s_begin)
      out.push_back({l.centre.poseAt(st.s_end), st.lane, st.s_end, st.command});
  }
  return out;
}

}  // namespace dt
