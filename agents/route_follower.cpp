#include "agents/route_follower.h"

#include <algorithm>
#include <cmath>

#include "agents/junction_arbiter.h"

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
  if (stop_at_)
    in.stop_distance = std::min(in.stop_distance.value_or(1e9), std::max(*stop_at_ - front, 0.0));
  // Junction right of way: ask for the next connector when close to it,
  // nothing else holds us and there is room to leave it (do not block the
  // box); wait before it when refused. A grant not used within a few seconds
  // lapses, so that waits cannot go round in a circle.
  if (opt_.arbiter) {
    const auto& entries = view_.junctionEntries();
    while (entry_ < entries.size() && s_ - me.extent[0] > entries[entry_].s_exit) {
      if (granted_) opt_.arbiter->release(vehicle);
      granted_ = false;
      ++entry_;
    }
    if (entry_ < entries.size()) {
      const auto& en = entries[entry_];
      const double dist = en.s_entry - front;
      const double reach = 4.0 + me.speed * me.speed / (2 * opt_.speed.comfort_decel);
      const bool held = in.stop_distance && *in.stop_distance < dist + 0.5;
      const double room = in.leader_gap ? front + *in.leader_gap - en.s_exit : 1e9;
      const bool exit_clear = room > 2 * me.extent[0] + 1.5 || in.leader_speed > 2.0;
      if (!granted_ && !held && exit_clear && dist < reach)
        granted_ = opt_.arbiter->request(world, vehicle, en.connector);
      unused_ = granted_ && dist > 0 && me.speed < 0.2 ? unused_ + 1 : 0;
      if (granted_ && dist > 0.5 &&
          (held || !exit_clear || unused_ * world.config().tick_s > 4.0)) {
        opt_.arbiter->release(vehicle);  // stopping before the junction after all
        granted_ = false;
        unused_ = 0;
      }
      if (!granted_ && dist < reach && dist > 0.0)
        in.stop_distance = std::min(in.stop_distance.value_or(1e9), std::max(dist - 0.5, 0.0));
    }
  }
  last_ = in;
  last_acc_ = finished() ? -opt_.speed.comfort_decel : plannedAcceleration(in, opt_.speed);
  Vec2 target = path.pointAt(s_ + tracker_.lookahead(me.speed));
  if (detour_) {
    const auto dp = detour_->project(p);
    // A shorter look ahead on detours: they pass close to what they go round,
    // and pure pursuit cuts corners by about the look-ahead's sagitta.
    target = detour_->pointAt(dp.s + std::max(2.0, 0.6 * tracker_.lookahead(me.speed)));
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
