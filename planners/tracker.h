// Tracking: pure pursuit for steering along a path, a PI loop for speed, both
// turned into the vehicle's throttle / brake / steer (and so MILE's action).
#pragma once

#include "world/geometry.h"
#include "world/vehicle.h"

namespace dt {

struct TrackerParams {
  // Short at low speed: junction turns have radii of 5-10 m and a long
  // lookahead cuts them onto the kerb.
  double lookahead_min = 2.5, lookahead_gain = 0.5;  // lookahead = min + gain * speed (m)
  double kp = 0.5, ki = 0.1;                         // acceleration error -> pedal
};

class Tracker {
 public:
  explicit Tracker(TrackerParams p = {}) : p_(p) {}
  double lookahead(double speed) const {
    return p_.lookahead_min + p_.lookahead_gain * std::max(0.0, speed);
  }
  // `target` is the lookahead point on the path (world frame); `accel` the
  // planned acceleration; `pose` and `speed` the vehicle's; dt the control period.
  VehicleControl control(const Pose2& pose, double speed, const Vec2& target, double accel,
                         double wheelbase, double max_steer, double dt);

  template <class A>
  void state(A& a) {
    a(integral_, last_speed_, started_);
  }

 private:
  TrackerParams p_;
  double integral_ = 0, last_speed_ = 0;
  bool started_ = false;
};

}  // namespace dt
