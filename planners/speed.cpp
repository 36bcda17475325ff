#include "planners/speed.h"

#include <algorithm>
#include <cmath>

namespace dt {

double plannedAcceleration(const SpeedInputs& in, const SpeedParams& p) {
  const double v = std::max(0.0, in.speed);
  double v0 = std::max(0.1, in.speed_limit);
  if (std::abs(in.curvature_ahead) > 1e-4)
    v0 = std::min(v0, std::sqrt(p.lateral_accel / std::abs(in.curvature_ahead)));
  // Free-road term, then the interaction with the most constraining obstacle:
  // the leader, or a virtual standing vehicle at the stop point.
  double acc = p.max_accel * (1.0 - std::pow(v / v0, 4));
  auto interact = [&](double gap, double obstacle_speed) {
    const double dv = v - obstacle_speed;
    const double s_star =
        p.min_gap +
        std::max(0.0, v * p.time_headway + v * dv / (2 * std::sqrt(p.max_accel * p.comfort_decel)));
    const double g = std::max(gap, 0.1);
    return p.max_accel * (1.0 - std::pow(v / v0, 4) - (s_star / g) * (s_star / g));
  };
  if (in.leader_gap) acc = std::min(acc, interact(*in.leader_gap, std::max(0.0, in.leader_speed)));
  if (in.stop_distance) {
    // A standing obstacle whose rear is at the stop point: min_gap is replaced
    // by the stop margin so the car halts just before the line.
    const double gap = *in.stop_distance - p.stop_margin + p.min_gap;
    acc = std::min(acc, interact(gap, 0.0));
    if (*in.stop_distance < p.stop_margin + 0.3 && v < 0.5)
      acc = std::min(acc, -p.comfort_decel);  // hold
  }
  return std::clamp(acc, -p.max_decel, p.max_accel);
}

}  // namespace dt
