#include "agents/monitors.h"

#include <algorithm>
#include <cmath>

namespace dt {

RouteMonitor::RouteMonitor(const Town& town, const Route& route, MonitorRules rules)
    : town_(town), rules_(rules), view_(town, route), lines_(view_.stopLines().size()) {
  log_.route_length_m = view_.length();
}

uint64_t RouteMonitor::tickLimit(double tick_s) const {
  return static_cast<uint64_t>(
             (rules_.timeout_s_per_m * log_.route_length_m + rules_.timeout_extra_s) / tick_s) +
         10;
}

void RouteMonitor::begin(const World& world, int ego) {
  const ActorState a = world.actor(ego);
  last_p_ = Vec2(a.position[0], a.position[1]);
  s_ = best_s_ = view_.locate(last_p_, 0.0, 15.0).s;
  slow_since_ = world.time();
}

void RouteMonitor::addInfraction(const std::string& type, double t, const std::string& with) {
  log_.infractions.push_back({type, t, with});
}

void RouteMonitor::tick(const World& world, int ego, const VehicleControl& /*applied*/) {
  if (ended_) return;
  const double t = world.time();
  const ActorState a = world.actor(ego);
  const Vec2 p(a.position[0], a.position[1]);
  const auto pr = view_.locate(p, s_, 20.0);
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
      std::find(view_.lanes().begin(), view_.lanes().end(), f.lane) != view_.lanes().end();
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
    const bool parked = other.kind == ActorKind::Vehicle &&
                        std::find(parked_.begin(), parked_.end(), other.id) != parked_.end();
    const std::string with = parked ? "parked car"
                             : other.kind == ActorKind::Prop && other.id >= 0 &&
                                     static_cast<size_t>(other.id) < town_.props().size()
                                 ? propKindName(town_.props()[static_cast<size_t>(other.id)].kind)
                                 : actorKindName(other.kind);
    addInfraction(other.kind == ActorKind::Walker    ? "collision_pedestrian"
                  : other.kind == ActorKind::Vehicle ? "collision_vehicle"
                                                     : "collision_static",
                  t, with);
  }

  // Stop lines: crossing on red, or past a stop sign without having stopped.
  for (size_t i = 0; i < lines_.size(); ++i) {
    const RouteView::StopLine& ln = view_.stopLines()[i];
    LineState& st = lines_[i];
    if (st.passed) continue;
    if (ln.stop_sign && std::abs(a.speed) < rules_.stop_sign_stop_speed && ln.s - front >= -0.5 &&
        ln.s - front <= rules_.stop_sign_zone_m)
      st.stopped = true;
    if (prev_front < ln.s && front >= ln.s && pr.distance < 3.0) {
      st.passed = true;
      if (ln.stop_sign && !st.stopped) addInfraction("stop_sign", t);
      if (!ln.stop_sign && world.lightState(ln.junction, ln.group) == LightState::Red)
        addInfraction("red_light", t);
    }
  }

  if (pr.distance <= rules_.deviation_m) best_s_ = std::max(best_s_, s_);
  log_.distance_completed_m = std::min(best_s_, view_.length());
  auto finish = [&](const char* infraction, const char* why) {
    if (infraction) addInfraction(infraction, t);
    ended_ = true;
    reason_ = why;
  };
  if (best_s_ >= view_.length() - 2.0) {
    log_.completed = true;
    finish(nullptr, "completed");
  } else if (pr.distance > rules_.deviation_m) {
    finish("route_deviation", "route deviation");
  } else {
    if (std::abs(a.speed) >= rules_.blocked_speed) slow_since_ = t;
    if (t - slow_since_ >= rules_.blocked_s)
      finish("blocked", "blocked");
    else if (t > rules_.timeout_s_per_m * view_.length() + rules_.timeout_extra_s)
      finish("timeout", "timeout");
  }
}

void SpeedMonitor::tick(const World& world, int ego, const VehicleControl&) {
  const ActorState a = world.actor(ego);
  const double v = std::abs(a.speed);
  sum_ += v;
  max_ = std::max(max_, v);
  ++ticks_;
  const LaneFrame f = town_.nearestLane(Vec2(a.position[0], a.position[1]), a.yaw, 5.0);
  if (f.lane != kNone && v > 1.1 * town_.lane(f.lane).speed_limit) over_s_ += world.config().tick_s;
}

SpeedStats SpeedMonitor::stats() const {
  return {ticks_ ? sum_ / static_cast<double>(ticks_) : 0.0, max_, over_s_};
}

}  // namespace dt
