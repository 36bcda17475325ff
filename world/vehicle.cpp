#include "world/vehicle.h"

#include <algorithm>
#include <cmath>

#include "world/util/input_error.h"

namespace dt {

const std::vector<VehicleBlueprint>& vehicleBlueprints() {
  // Dimensions and masses of common cars of each class (kerb weight).
  static const std::vector<VehicleBlueprint> bps{
      {"compact", "small hatchback (e.g. a VW Polo)", 4.05, 1.75, 1.46, 1150, 2.56, 1.50, 0.31,
       3600, 70e3, 11000, 0.61, 0.68},
      {"sedan", "mid-size saloon (e.g. a Toyota Camry)", 4.88, 1.84, 1.45, 1550, 2.82, 1.58, 0.33,
       4800, 150e3, 15000, 0.58, 0.62},
      {"suv", "mid-size SUV (e.g. a Toyota RAV4)", 4.60, 1.86, 1.69, 1700, 2.69, 1.60, 0.36, 5200,
       150e3, 17000, 0.58, 0.95, true},
      {"van", "delivery van (e.g. a Ford Transit)", 5.53, 2.06, 2.55, 2300, 3.30, 1.74, 0.36, 6500,
       125e3, 22000, 0.55, 1.60},
  };
  return bps;
}

int blueprintIndex(const std::string& name) {
  const auto& b = vehicleBlueprints();
  for (size_t i = 0; i < b.size(); ++i)
    if (b[i].name == name) return static_cast<int>(i);
  return -1;
}

const VehicleBlueprint& blueprintByName(const std::string& name) {
  const int i = blueprintIndex(name);
  if (i < 0) {
    std::string valid;
    for (const auto& b : vehicleBlueprints()) valid += (valid.empty() ? "" : ", ") + b.name;
    throw InputError("unknown vehicle blueprint '" + name + "'; valid: " + valid);
  }
  return vehicleBlueprints()[static_cast<size_t>(i)];
}

VehicleControl VehicleControl::fromAction(double acceleration, double steering) {
  VehicleControl c;
  acceleration = std::clamp(acceleration, -1.0, 1.0);
  c.throttle = acceleration > 0 ? acceleration : 0;
  c.brake = acceleration < 0 ? -acceleration : 0;
  c.steer = std::clamp(steering, -1.0, 1.0);
  return c;
}

VehicleControl VehicleControl::clamped() const {
  // Rounded to float, the precision of the dataset's controls (and of
  // CARLA's), so that a control read back from a file or handed in from
  // Python drives exactly as the one it was recorded from.
  auto fin = [](double v, double lo, double hi) {
    return std::isfinite(v) ? static_cast<double>(static_cast<float>(std::clamp(v, lo, hi))) : 0.0;
  };
  return {fin(throttle, 0, 1), fin(brake, 0, 1), fin(steer, -1, 1)};
}

}  // namespace dt
