#include "planners/tracker.h"

#include <algorithm>
#include <cmath>

namespace dt {

VehicleControl Tracker::control(const Pose2& pose, double speed, const Vec2& target, double accel,
                                double wheelbase, double max_steer, double dt) {
  const Vec2 d = target - pose.p;
  const double alpha = wrapAngle(std::atan2(d.y(), d.x()) - pose.yaw);
  const double wheel = std::atan2(2.0 * wheelbase * std::sin(alpha), std::max(d.norm(), 1e-3));
  // Track the planned acceleration: feed-forward (pedal ~ accel / 4 m/s^2) plus
  // PI on the measured acceleration error.
  const double measured = started_ ? (speed - last_speed_) / dt : accel;
  started_ = true;
  last_speed_ = speed;
  const double err = accel - measured;
  integral_ = std::clamp(integral_ + err * dt, -2.0, 2.0);
  double pedal = accel / 4.0 + p_.kp * err / 4.0 + p_.ki * integral_ / 4.0;
  if (accel < -0.5) pedal = std::min(pedal, accel / 8.0);  // braking: never less than asked
  if (speed < 0.3 && accel <= 0) pedal = -0.6;             // hold still
  // CARLA's sign: positive steer turns right, so negate the left-positive angle.
  return VehicleControl::fromAction(pedal, -wheel / max_steer);
}

}  // namespace dt
