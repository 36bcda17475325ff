// The weather registry: CARLA's preset names with their parameters, and the
// train / test split (docs/world.md). Renderers read these; the World carries the
// active preset (with a small per-episode jitter drawn from the seed).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace dt {

struct Weather {
  std::string name;
  std::string split;  // "train" or "test"
  // CARLA's conventions: angles in degrees, the rest in [0, 100] except fog_distance (m).
  double sun_altitude_deg = 45;
  double sun_azimuth_deg = 0;
  double cloudiness = 0;
  double precipitation = 0;
  double precipitation_deposits = 0;  // puddles / standing water
  double wetness = 0;
  double wind_intensity = 0;
  double fog_density = 0;
  double fog_distance = 0;
  std::string description;
};

const std::vector<Weather>& weatherPresets();
// Throws InputError (world/util/input_error.h) naming the valid presets.
const Weather& weatherByName(const std::string& name);
// The presets of a split ("train" or "test"), in the registry's order.
std::vector<std::string> weathersOfSplit(const std::string& split);
std::string validWeatherNames();
// Small deterministic variation of a preset for one episode (sun +-5 deg, others +-5 %).
Weather jitterWeather(const Weather& w, uint64_t seed);

}  // namespace dt
