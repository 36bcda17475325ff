// A weather preset as the renderer's lighting: the sun's direction and colour,
// ambient light, sky, fog, wetness, puddles, cloud and rain.
#pragma once

#include <Eigen/Core>

#include "world/weather.h"

namespace dt {

// Lighting parameters of a weather preset.
struct Look {
  Eigen::Vector3f sun_dir, sun_colour, ambient, zenith, horizon, fog_colour;
  float fog_density, wet, puddles, cloud, rain, fog_sky;
};

Look lookOf(const Weather& w);

}  // namespace dt
