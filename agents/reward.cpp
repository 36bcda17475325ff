#include "agents/reward.h"

#include <algorithm>
#include <cmath>

namespace dt {

double desiredSpeed(const Hazards& h, const RewardParams& p) {
  double f = 1.0;
  auto lower = [&](const std::optional<double>& d, double range, double stop) {
    if (d && *d <= range) f = std::min(f, std::clamp((*d - stop) / p.window, 0.0, 1.0));
  };
  lower(h.vehicle_gap, p.vehicle_range, p.vehicle_stop);
  lower(h.pedestrian_gap, p.pedestrian_range, p.pedestrian_stop);
  lower(h.stop_line, p.light_range, p.line_stop);
  return p.v_max * f;
}

TickReward tickReward(double v, double v_des, double lateral, double heading_error,
                      double steer_change, const RewardParams& p) {
  TickReward r;
  r.speed = 1.0 - std::abs(v - v_des) / p.speed_scale;
  r.position = -std::abs(lateral) / 2.0;
  r.rotation = -std::abs(heading_error);
  r.action = std::abs(steer_change) > p.jitter ? -p.jitter_penalty : 0.0;
  return r;
}

RewardMonitor::RewardMonitor(const Town& town, const Route& route, const RouteMonitor& monitor,
                             RewardParams p)
    : view_(town, route), monitor_(monitor), p_(p), stopped_at_(view_.stopLines().size(), 0) {}

void RewardMonitor::tick(const World& world, int ego, const VehicleControl& applied) {
  const ActorState a = world.actor(ego);
  const Vec2 pos(a.position[0], a.position[1]);
  const auto pr = view_.locate(pos, s_, 20.0);
  s_ = pr.s;
  const double front = s_ + a.extent[0];
  Hazards h;
  const RouteView::Ahead ahead = view_.actorsAhead(world, ego, s_, p_.light_range, 1.9);
  h.vehicle_gap = ahead.vehicle_gap;
  h.pedestrian_gap = ahead.walker_gap;
  const auto& lines = view_.stopLines();
  for (size_t i = 0; i < lines.size(); ++i) {
    const double dist = lines[i].s - front;
    if (dist < 0) continue;
    if (dist > p_.light_range) break;
    if (lines[i].stop_sign) {
      if (std::abs(a.speed) < 0.1 && dist < 4.0) stopped_at_[i] = 1;
      if (stopped_at_[i]) continue;
    } else if (world.lightState(lines[i].junction, lines[i].group) == LightState::Green) {
      continue;
    }
    h.stop_line = dist;
    break;
  }
  last_ =
      tickReward(a.speed, desiredSpeed(h, p_), pr.d, wrapAngle(a.yaw - view_.path().headingAt(s_)),
                 applied.steer - last_steer_, p_);
  last_steer_ = applied.steer;
  // New infractions carry their terminal penalty, scaled by the speed of impact.
  const auto& inf = monitor_.log().infractions;
  for (; seen_infractions_ < inf.size(); ++seen_infractions_) {
    const std::string& t = inf[seen_infractions_].type;
    if (t.rfind("collision_", 0) == 0 || t == "red_light" || t == "stop_sign")
      last_.terminal += -1.0 - std::abs(a.speed);
  }
  total_ += last_.total();
  terminal_ += last_.terminal;
  ++ticks_;
}

void RewardMonitor::end(const World&, int) {
  if (!monitor_.log().completed) {
    total_ += -1.0;
    terminal_ += -1.0;
  }
}

}  // namespace dt
