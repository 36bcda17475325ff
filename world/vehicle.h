// Vehicle blueprints (real dimensions and masses) and the control input.
#pragma once

#include <string>
#include <vector>

namespace dt {

struct VehicleBlueprint {
  std::string name, description;
  double length, width, height;  // m, bounding box
  double mass;                   // kg
  double wheelbase, track, wheel_radius;
  double max_engine_force;  // N at the wheels, low speed
  double max_power;         // W: force is limited to power / speed
  double max_brake_force;   // N, all wheels together
  double max_steer;         // rad, front wheel angle at |steer| = 1
  double drag_area;         // Cd * frontal area, m^2
  bool all_wheel_drive = false;
};

const std::vector<VehicleBlueprint>& vehicleBlueprints();
// Throws InputError naming the valid blueprints.
const VehicleBlueprint& blueprintByName(const std::string& name);
// What the ego drives unless a scenario says otherwise; the BEV label and the
// lifted grid mask its footprint.
inline constexpr const char* kEgoBlueprint = "sedan";
int blueprintIndex(const std::string& name);

// CARLA / MILE conventions: throttle and brake in [0, 1], steer in [-1, 1]
// with negative = left. MILE's action is (acceleration, steering) in [-1, 1]^2,
// acceleration < 0 meaning brake.
struct VehicleControl {
  double throttle = 0, brake = 0, steer = 0;
  static VehicleControl fromAction(double acceleration, double steering);
  double acceleration() const { return throttle > 0 ? throttle : -brake; }
  // Each value in its range (NaN and infinities as 0) and rounded to float.
  VehicleControl clamped() const;
  template <class A>
  void state(A& a) {
    a(throttle, brake, steer);
  }
};

}  // namespace dt
