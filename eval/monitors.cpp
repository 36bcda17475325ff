#include "eval/monitors.h"

#include <algorithm>
#include <cmath>

namespace dt {

RouteMonitor::RouteMonitor(const Town& town, const Route& route, MonitorRules rules)
    : town_(town), rules_(rules) {
  std::vector<Vec2> pts;
  for (const auto& w : route.waypoints(town, 1.0))
    if (pts.empty() || (w.pose.p - pts.back()).norm() > 0.2) pts.push_back(w.pose.p);
  if (pts.size() < 2) throw NoRoute("route monitor: the route is too short");
  path_ = Polyline(pts);
  double s0 = 0;
  for (const RouteStep& st : route.steps) {
    const Lane& l = town.lane(st.lane);
    route_lanes_.push_back(l.id);
    if (l.left != kNone) route_lanes_.push_back(l.left);
    if (l.right != kNone) route_lanes_.push_back(l.right);
    if (l.ends_at != kNone && (l.signal_group != kNone || l.stop_sign) &&
        st.s_end >= l.length() - 1e-6)
      lines_.push_back({s0 + (l.length() - 5.0) - st.s_begin, l.id, l.stop_sign});
    s0 += st.s_end - st.s_begin;
  }
  log_.route_length_m = path_.length();
}

void RouteMonitor::begin(const World& world, int ego) {
  const ActorState a = world.actor(ego);
  last_p_ = Vec2(a.position[0], a.position[1]);
  s_ = best_s_ = path_.project(last_p_, 0.0, 15.0).s;
  slow_since_ = world.time();
}

void RouteMonitor::addInfraction(const std::string& type, double t) {
  log_.infractions.push_back({type, t});
}

void RouteMonitor::tick(const World& world, int ego, const VehicleControl& /*applied*/) {
  if (ended_) return;
  const double t = world.time();
  const ActorState a = world.actor(ego);
  const Vec2 p(a.position[0], a.position[1]);
  const auto pr = path_.project(p, s_, 20.0);
  const double prev_front = s_ + a.extent[0];
  s_ = pr.s;
  const double front = s_ + a.extent[0];

  // Outside the route's lanes (off-road, or on a lane not of the route, e.g. the
  // opposite direction): the distance driven there.
  const double moved = (p - last_p_).norm();
  last_p_ = p;
  const LaneFrame f = town_.nearestLane(p, a.yaw, 5.0);
  const bool on_route_lane =
      f.lane != kNone && std::abs(f.d) <= town_.lane(f.lane).width / 2 + 0.3 &&
      std::find(route_lanes_.begin(), route_lanes_.end(), f.lane) != route_lanes_.end();
  const bool in_junction =
      f.lane != kNone && town_.lane(f.lane).isConnector() && town_.isDrivable(p);
  if (!on_route_lane && !in_junction) log_.outside_lanes_m += moved;

  // Collisions with anything but the road surface, one per body and debounce window.
  for (const ContactEvent& e : world.contacts()) {
    BodyRef other;
    if (e.a.id == ego && (e.a.kind == ActorKind::Vehicle))
      other = e.b;
    else if (e.b.id == ego && e.b.kind == ActorKind::Vehicle)
      other = e.a;
    else
      continue;
    if (other.kind == ActorKind::Kerb || other.kind == ActorKind::Ground) continue;
    bool repeat = false;
    for (Touch& tc : touches_)
      if (tc.body == other && t - tc.t < rules_.collision_debounce_s) {
        tc.t = t;
        repeat = true;
      }
    if (repeat) continue;
    touches_.push_back({other, t});
    addInfraction(other.kind == ActorKind::Walker    ? "collision_pedestrian"
                  : other.kind == ActorKind::Vehicle ? "collision_vehicle"
                                                     : "collision_static",
                  t);
  }

  // Stop lines: crossing on red, or past a stop sign without having stopped.
  for (StopLine& ln : lines_) {
    if (ln.passed) continue;
    if (ln.stop_sign && std::abs(a.speed) < rules_.stop_sign_stop_speed && ln.s - front >= -0.5 &&
        ln.s - front <= rules_.stop_sign_zone_m)
      ln.stopped = true;
    if (prev_front < ln.s && front >= ln.s && pr.distance < 3.0) {
      ln.passed = true;
      if (ln.stop_sign && !ln.stopped) addInfraction("stop_sign", t);
      if (!ln.stop_sign) {
        const auto light = world.laneLight(ln.lane);
        if (light && *light == LightState::Red) addInfraction("red_light", t);
      }
    }
  }

  if (pr.distance <= rules_.deviation_m) best_s_ = std::max(best_s_, s_);
  log_.distance_completed_m = std::min(best_s_, path_.length());
  auto finish = [&](const char* infraction, const char* why) {
    if (infraction) addInfraction(infraction, t);
    ended_ = true;
    reason_ = why;
  };
  if (best_s_ >= path_.length() - 2.0) {
    log_.completed = true;
    finish(nullptr, "completed");
  } else if (pr.distance > rules_.deviation_m) {
    finish("route_deviation", "route deviation");
  } else {
    if (std::abs(a.speed) >= rules_.blocked_speed) slow_since_ = t;
    if (t - slow_since_ >= rules_.blocked_s)
      finish("blocked", "blocked");
    else if (t > rules_.timeout_s_per_m * path_.length() + rules_.timeout_extra_s)
      finish("timeout", "timeout");
  }
}

}  // namespace dt
