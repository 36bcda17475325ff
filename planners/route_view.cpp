#include "planners/route_view.h"

#include <algorithm>
#include <cmath>

namespace dt {

RouteView::RouteView(const Town& town, const Route& route) : town_(town) {
  std::vector<Vec2> pts;
  for (const auto& w : route.waypoints(town, 1.0))
    if (pts.empty() || (w.pose.p - pts.back()).norm() > 0.2) {
      pts.push_back(w.pose.p);
      limit_.push_back(town.lane(w.lane).speed_limit);
    }
  if (pts.size() < 2) throw NoRoute("route: too short to drive");
  path_ = Polyline(pts);
  // Stop lines are 5 m before the end of each controlled lane the route drives to its end.
  double s0 = 0;
  for (const RouteStep& st : route.steps) {
    const Lane& l = town.lane(st.lane);
    lanes_.push_back(l.id);
    if (l.left != kNone) lanes_.push_back(l.left);
    if (l.right != kNone) lanes_.push_back(l.right);
    if (l.isConnector()) entries_.push_back({s0, s0 + st.s_end - st.s_begin, l.id, l.junction});
    if (l.ends_at != kNone && (l.signal_group != kNone || l.stop_sign) &&
        st.s_end >= l.length() - 1e-6)
      stops_.push_back({s0 + (l.length() - 5.0) - st.s_begin, l.id, l.ends_at,
                        l.stop_sign ? kNone : l.signal_group, l.stop_sign});
    s0 += st.s_end - st.s_begin;
  }
}

double RouteView::speedLimit(const Polyline::Projection& at) const {
  return limit_[std::min(at.segment, limit_.size() - 1)];
}

RouteView::Ahead RouteView::actorsAhead(const World& world, int ego, double s, double range,
                                        double corridor, const std::vector<int>& ignore,
                                        double walker_lead_s) const {
  Ahead out;
  const ActorState me = world.actor(ego);
  const Vec2 p(me.position[0], me.position[1]);
  for (const ActorState& a : world.snapshot().actors) {
    if (a.id == ego || std::find(ignore.begin(), ignore.end(), a.id) != ignore.end()) continue;
    const Vec2 q(a.position[0], a.position[1]);
    if ((q - p).norm() > range + 10) continue;
    const auto qa = path_.project(q, s + range / 2, range / 2 + 15.0);
    const double ahead = qa.s - s;
    if (ahead <= 0 || ahead > range) continue;
    const double reach = corridor + (a.kind == ActorKind::Walker ? 0.6 : a.extent[1]);
    if (std::abs(qa.d) > reach) {
      if (a.kind != ActorKind::Walker) continue;
      // A walker stepping into the path: where it will be in walker_lead_s.
      const Vec2 soon = q + walker_lead_s * Vec2(a.velocity[0], a.velocity[1]);
      const auto qs = path_.project(soon, qa.s, 5.0);
      const bool crosses = (qs.d > 0) != (qa.d > 0);
      if (std::abs(qs.d) > reach && !crosses) continue;
    }
    const double gap = ahead - me.extent[0] - a.extent[0];
    if (a.kind == ActorKind::Walker) {
      if (gap < -0.3) continue;  // beside us, not ahead: driving on does not reach it
      if (!out.walker_gap || gap < *out.walker_gap) out.walker_gap = gap;
    } else if (!out.vehicle_gap || gap < *out.vehicle_gap) {
      out.vehicle_gap = gap;
      out.vehicle_speed = std::max(0.0, a.speed);
    }
  }
  return out;
}

}  // namespace dt
