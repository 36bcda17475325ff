// Speed planning: an Intelligent Driver Model (Treiber et al. 2000) that
// follows a leader, stops at a stop point (red / yellow light, stop sign, a
// pedestrian in the path), keeps to the speed limit and slows for curvature,
// with comfortable acceleration limits.
#pragma once

#include <optional>

namespace dt {

struct SpeedParams {
  double max_accel = 2.0;      // m/s^2, IDM a
  double comfort_decel = 3.0;  // m/s^2, IDM b
  double max_decel = 8.0;      // m/s^2, emergency limit
  double time_headway = 1.5;   // s, IDM T
  double min_gap = 2.5;        // m, IDM s0 (bumper to bumper at standstill)
  double lateral_accel = 2.0;  // m/s^2 allowed in curves
  double stop_margin = 1.0;    // m short of a stop point
};

struct SpeedInputs {
  double speed = 0;                     // m/s, ego
  double speed_limit = 13.9;            // m/s
  double curvature_ahead = 0;           // 1/m, the largest within the braking distance
  std::optional<double> leader_gap;     // m, bumper to bumper along the path
  double leader_speed = 0;              // m/s
  std::optional<double> stop_distance;  // m from the front bumper to where to stop
  template <class A>
  void state(A& a) {
    a(speed, speed_limit, curvature_ahead, leader_gap, leader_speed, stop_distance);
  }
};

// Commanded longitudinal acceleration (m/s^2, negative = braking).
double plannedAcceleration(const SpeedInputs& in, const SpeedParams& p = {});

}  // namespace dt
