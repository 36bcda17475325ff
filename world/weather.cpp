#include "world/weather.h"

#include <algorithm>
#include <random>

#include "world/util/input_error.h"

namespace dt {

const std::vector<Weather>& weatherPresets() {
  // Figures as CARLA 0.9's presets (cloudiness, precipitation, deposits, wind, sun altitude, fog);
  // azimuths put the noon sun high in the south-east and the sunset sun low in the west.
  auto make = [](const char* name, const char* split, double alt, double az, double cloud,
                 double rain, double deposits, double wet, double wind, double fog, double fog_dist,
                 const char* desc) {
    Weather w;
    w.name = name;
    w.split = split;
    w.sun_altitude_deg = alt;
    w.sun_azimuth_deg = az;
    w.cloudiness = cloud;
    w.precipitation = rain;
    w.precipitation_deposits = deposits;
    w.wetness = wet;
    w.wind_intensity = wind;
    w.fog_density = fog;
    w.fog_distance = fog_dist;
    w.description = desc;
    return w;
  };
  static const std::vector<Weather> presets{
      make("ClearNoon", "train", 45, 135, 5, 0, 0, 0, 10, 2, 0.75, "clear sky, high sun"),
      make("WetNoon", "train", 45, 135, 5, 0, 50, 50, 10, 3, 0.75,
           "clear sky after rain, wet road"),
      make("HardRainNoon", "train", 45, 135, 100, 100, 90, 100, 100, 7, 0.75,
           "overcast, heavy rain"),
      make("ClearSunset", "train", 15, 270, 5, 0, 0, 0, 10, 2, 0.75, "low warm sun in the west"),
      make("SoftRainSunset", "test", 15, 270, 20, 30, 50, 30, 30, 2, 0.75, "low sun, light rain"),
      make("WetSunset", "test", 15, 270, 5, 0, 50, 50, 10, 2, 0.75, "low sun, wet road"),
      make("CloudyNoon", "test", 45, 135, 60, 0, 0, 0, 10, 3, 0.75, "overcast, dry"),
      make("MidRainSunset", "test", 15, 270, 60, 60, 60, 60, 60, 3, 0.75, "low sun, steady rain"),
  };
  return presets;
}

std::string validWeatherNames() {
  std::string s;
  for (const auto& w : weatherPresets()) s += (s.empty() ? "" : ", ") + w.name;
  return s;
}

const Weather& weatherByName(const std::string& name) {
  for (const auto& w : weatherPresets())
    if (w.name == name) return w;
  throw InputError("unknown weather '" + name + "'; valid: " + validWeatherNames());
}

std::vector<std::string> weathersOfSplit(const std::string& split) {
  std::vector<std::string> out;
  for (const auto& w : weatherPresets())
    if (w.split == split) out.push_back(w.name);
  return out;
}

Weather jitterWeather(const Weather& w, uint64_t seed) {
  std::mt19937_64 rng(seed ^ 0x5eed0fa11ULL);
  std::uniform_real_distribution<double> u(-1, 1);
  Weather j = w;
  j.sun_altitude_deg = std::clamp(w.sun_altitude_deg + 5 * u(rng), 1.0, 89.0);
  j.sun_azimuth_deg = w.sun_azimuth_deg + 5 * u(rng);
  auto pct = [&](double v) { return std::clamp(v * (1 + 0.05 * u(rng)), 0.0, 100.0); };
  j.cloudiness = pct(w.cloudiness);
  j.precipitation = pct(w.precipitation);
  j.precipitation_deposits = pct(w.precipitation_deposits);
  j.wetness = pct(w.wetness);
  j.fog_density = pct(w.fog_density);
  return j;
}

}  // namespace dt
