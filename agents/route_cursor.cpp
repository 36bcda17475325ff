#include "agents/route_cursor.h"

#include <algorithm>

namespace dt {

RouteCursor::RouteCursor(const Route& route, const Town& town)
    : waypoints_(route.waypoints(town, 1.0)) {}

void RouteCursor::update(const Vec2& q) {
  double best = 1e18;
  const size_t hi = std::min(waypoints_.size(), i_ + 40);
  for (size_t i = i_; i < hi; ++i) {
    const double d = (waypoints_[i].pose.p - q).norm();
    if (d < best) best = d, i_ = i;
  }
}

Command RouteCursor::command() const {
  return waypoints_.empty() ? Command::FollowLane : waypoints_[i_].command;
}

std::vector<Vec2> RouteCursor::mapPoints() const {
  std::vector<Vec2> pts;
  for (size_t i = i_ > 20 ? i_ - 20 : 0; i < std::min(waypoints_.size(), i_ + 80); ++i)
    pts.push_back(waypoints_[i].pose.p);
  return pts;
}

}  // namespace dt
