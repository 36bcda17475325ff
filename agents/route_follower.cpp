#include "agents/route_follower.h"

#include <algorithm>
#include <cmath>

namespace dt {

RouteFollower::RouteFollower(const Town& town, const Route& route, FollowerOptions opt)
    : town_(town), opt_(opt), tracker_(opt.tracker) {
  const auto wps = route.waypoints(town, 1.0);
  std::vector<Vec2> pts;
  for (const auto& w : wps)
    if (pts.empty() || (w.pose.p - pts.back()).norm() > 0.2) {
      pts.push_back(w.pose.p);
      limit_.push_back(town.lane(w.lane).speed_limit);
    }
  if (pts.size() < 2) throw NoRoute("route follower: the route is too short to drive");
  path_ = Polyline(pts);
  // Stop lines 5 m before the end of each controlled lane on the route.
  double s_lane_start = 0;
  for (size_t i = 0; i < route.steps.size(); ++i) {
    const RouteStep& st = route.steps[i];
    const Lane& l = town.lane(st.lane);
    const double driven = st.s_end - st.s_begin;
    if (l.ends_at != kNone && (l.signal_group != kNone || l.stop_sign) &&
        st.s_end >= l.length() - 1e-6)
      stops_.push_back({s_lane_start + (l.length() - 5.0) - st.s_begin, l.ends_at,
                        l.stop_sign ? kNone : l.signal_group});
    s_lane_start += driven;
  }
}

VehicleControl RouteFollower::act(const World& world, int vehicle) {
  const ActorState me = world.actor(vehicle);
  const Vec2 p(me.position[0], me.position[1]);
  const auto pr = path_.project(p, s_, 10.0);
  s_ = pr.s;
  const double half_len = me.extent[0];
  const double front = s_ + half_len;

  SpeedInputs in;
  in.speed = me.speed;
  const size_t idx = std::min(pr.segment, limit_.size() - 1);
  in.speed_limit = std::min(limit_[idx], opt_.max_speed);
  // Curvature over the braking distance ahead (and at least 10 m).
  const double horizon = 10.0 + me.speed * me.speed / (2 * opt_.speed.comfort_decel);
  for (double a = s_; a < std::min(path_.length(), s_ + horizon); a += 2.0)
    in.curvature_ahead = std::max(in.curvature_ahead, std::abs(path_.curvatureAt(a)));

  // Actors in the corridor ahead: the nearest vehicle is the leader; walkers are
  // obstacles to stop for.
  for (const ActorState& a : world.snapshot().actors) {
    if (a.id == vehicle) continue;
    const Vec2 q(a.position[0], a.position[1]);
    if ((q - p).norm() > opt_.perception + 10) continue;
    const auto qa = path_.project(q, s_ + 20, 35.0);
    const double ahead = qa.s - s_;
    if (ahead <= 0 || ahead > opt_.perception) continue;
    const double reach = opt_.corridor + (a.kind == ActorKind::Walker ? 0.6 : a.extent[1]);
    if (std::abs(qa.d) > reach) continue;
    const double gap = ahead - half_len - a.extent[0];
    if (a.kind == ActorKind::Walker) {
      in.stop_distance = std::min(in.stop_distance.value_or(1e9), gap - 1.5);
    } else if (!in.leader_gap || gap < *in.leader_gap) {
      in.leader_gap = gap;
      in.leader_speed = std::max(0.0, a.speed);
    }
  }
  // The next stop line that binds: red (or a yellow we can stop for), or a stop
  // sign not yet stopped at.
  for (StopPoint& sp : stops_) {
    if (!opt_.obey_lights) break;
    const double dist = sp.s - front;
    if (dist < -1.0 || sp.cleared) continue;
    if (dist > opt_.perception) break;
    bool stop = false;
    if (sp.group == kNone) {
      if (dist < 2.5 && me.speed < 0.2) sp.cleared = true;  // full stop made: go on
      stop = !sp.cleared;
    } else {
      const LightState ls = world.lightState(sp.junction, sp.group);
      const double brake_dist = me.speed * me.speed / (2 * opt_.speed.comfort_decel);
      stop = ls == LightState::Red || (ls == LightState::Yellow && dist > brake_dist);
      if (ls == LightState::Green) sp.cleared = dist < 0;  // passing on green
    }
    if (stop) {
      in.stop_distance = std::min(in.stop_distance.value_or(1e9), std::max(dist, 0.0));
      break;
    }
  }
  last_ = in;
  last_acc_ = plannedAcceleration(in, opt_.speed);
  if (finished()) last_acc_ = -opt_.speed.comfort_decel;
  const Vec2 target = path_.pointAt(s_ + tracker_.lookahead(me.speed));
  const auto& bp = vehicleBlueprints()[static_cast<size_t>(me.blueprint)];
  return tracker_.control({p, me.yaw}, me.speed, target, last_acc_, bp.wheelbase, bp.max_steer,
                          world.config().tick_s);
}

}  // namespace dt
