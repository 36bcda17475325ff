#include "agents/route_follower.h"

#include <algorithm>
#include <cmath>

namespace dt {

RouteFollower::RouteFollower(const Town& town, const Route& route, FollowerOptions opt)
    : opt_(opt), view_(town, route), cleared_(view_.stopLines().size(), 0), tracker_(opt.tracker) {}

VehicleControl RouteFollower::act(const World& world, int vehicle) {
  const ActorState me = world.actor(vehicle);
  const Vec2 p(me.position[0], me.position[1]);
  const auto pr = view_.locate(p, s_);
  s_ = pr.s;
  const double front = s_ + me.extent[0];
  const Polyline& path = view_.path();

  SpeedInputs in;
  in.speed = me.speed;
  in.speed_limit = std::min(view_.speedLimit(pr), opt_.max_speed);
  // Curvature over the braking distance ahead (and at least 10 m).
  const double horizon = 10.0 + me.speed * me.speed / (2 * opt_.speed.comfort_decel);
  for (double a = s_; a < std::min(path.length(), s_ + horizon); a += 2.0)
    in.curvature_ahead = std::max(in.curvature_ahead, std::abs(path.curvatureAt(a)));
  // The nearest vehicle ahead is the leader; a walker is something to stop for.
  const RouteView::Ahead ahead =
      view_.actorsAhead(world, vehicle, s_, opt_.perception, opt_.corridor, ignore_);
  in.leader_gap = ahead.vehicle_gap;
  in.leader_speed = ahead.vehicle_speed;
  if (ahead.walker_gap) in.stop_distance = *ahead.walker_gap - 1.5;
  // The next stop line that binds: red (or a yellow we can stop for), or a stop
  // sign not yet stopped at.
  const auto& lines = view_.stopLines();
  for (size_t i = 0; i < lines.size() && opt_.obey_lights; ++i) {
    const auto& sp = lines[i];
    const double dist = sp.s - front;
    if (dist < -1.0 || cleared_[i]) continue;
    if (dist > opt_.perception) break;
    bool stop = false;
    if (sp.stop_sign) {
      if (dist < 2.5 && me.speed < 0.2) cleared_[i] = 1;  // full stop made: go on
      stop = !cleared_[i];
    } else {
      const LightState ls = world.lightState(sp.junction, sp.group);
      const double brake_dist = me.speed * me.speed / (2 * opt_.speed.comfort_decel);
      stop = ls == LightState::Red || (ls == LightState::Yellow && dist > brake_dist);
      if (ls == LightState::Green && dist < 0) cleared_[i] = 1;  // passing on green
    }
    if (stop) {
      in.stop_distance = std::min(in.stop_distance.value_or(1e9), std::max(dist, 0.0));
      break;
    }
  }
  last_ = in;
  last_acc_ = finished() ? -opt_.speed.comfort_decel : plannedAcceleration(in, opt_.speed);
  Vec2 target = path.pointAt(s_ + tracker_.lookahead(me.speed));
  if (detour_) {
    const auto dp = detour_->project(p);
    target = detour_->pointAt(dp.s + tracker_.lookahead(me.speed));
    // Slow for the detour's own bends too.
    for (double a = dp.s; a < std::min(detour_->length(), dp.s + horizon); a += 1.0)
      last_.curvature_ahead = std::max(last_.curvature_ahead, std::abs(detour_->curvatureAt(a)));
    last_acc_ = finished() ? -opt_.speed.comfort_decel : plannedAcceleration(last_, opt_.speed);
  }
  const auto& bp = vehicleBlueprints()[static_cast<size_t>(me.blueprint)];
  return tracker_.control({p, me.yaw}, me.speed, target, last_acc_, bp.wheelbase, bp.max_steer,
                          world.config().tick_s);
}

}  // namespace dt
