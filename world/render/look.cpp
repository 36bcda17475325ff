#include "world/render/look.h"

#include <algorithm>
#include <cmath>

#include "world/geometry.h"

namespace dt {

namespace {

Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float t) {
  return a + (b - a) * t;
}

}  // namespace

Look lookOf(const Weather& w) {
  Look L;
  const float alt = static_cast<float>(w.sun_altitude_deg * kPi / 180),
              az = static_cast<float>(w.sun_azimuth_deg * kPi / 180);
  // Azimuth counter-clockwise from +x (east) in the town frame.
  L.sun_dir =
      Eigen::Vector3f(std::cos(alt) * std::cos(az), std::cos(alt) * std::sin(az), std::sin(alt));
  L.cloud = static_cast<float>(w.cloudiness / 100);
  L.rain = static_cast<float>(w.precipitation / 100);
  const float day = std::clamp((static_cast<float>(w.sun_altitude_deg) - 5.0f) / 40.0f, 0.0f, 1.0f);
  const Eigen::Vector3f warm(1.0f, 0.58f, 0.32f), white(1.0f, 0.97f, 0.92f);
  L.sun_colour = mix(warm, white, day) * (1.05f - 0.8f * L.cloud) * (0.75f + 0.25f * day);
  const Eigen::Vector3f amb_clear =
      mix(Eigen::Vector3f(0.32f, 0.26f, 0.3f), Eigen::Vector3f(0.36f, 0.4f, 0.47f), day);
  L.ambient =
      mix(amb_clear, Eigen::Vector3f(0.52f, 0.53f, 0.55f) * (0.75f + 0.25f * day), L.cloud) *
      (1.0f - 0.25f * L.rain);
  const Eigen::Vector3f zen_clear =
      mix(Eigen::Vector3f(0.22f, 0.26f, 0.48f), Eigen::Vector3f(0.22f, 0.45f, 0.85f), day);
  const Eigen::Vector3f hor_clear =
      mix(Eigen::Vector3f(1.0f, 0.55f, 0.3f), Eigen::Vector3f(0.7f, 0.8f, 0.95f), day);
  const Eigen::Vector3f grey =
      Eigen::Vector3f(0.62f, 0.63f, 0.66f) * (0.7f + 0.3f * day) * (1.0f - 0.3f * L.rain);
  L.zenith = mix(zen_clear, grey * 0.9f, L.cloud);
  L.horizon = mix(hor_clear, grey, L.cloud);
  L.fog_colour = mix(L.horizon, grey, 0.5f);
  L.fog_density = 0.0006f + static_cast<float>(w.fog_density / 100) * 0.02f + L.rain * 0.012f;
  L.wet = static_cast<float>(std::max(w.wetness, w.precipitation_deposits) / 100);
  L.puddles = static_cast<float>(w.precipitation_deposits / 100);
  L.fog_sky = std::min(0.9f, L.fog_density * 60.0f);
  return L;
}

}  // namespace dt
