// Top-down map of a Town as a PNG a person can read: roads and junctions,
// lane markings, crosswalks and stop lines, sidewalks, buildings by height,
// trees, street lights, traffic lights by signal group, stop signs, a legend
// and a scale bar.
#pragma once

#include <string>
#include <vector>

#include "world/town.h"

namespace dt {

struct MapOptions {
  double pixels_per_metre = 2.0;
  bool connectors = true;  // draw junction connector lanes
  // Optional window in world metres (min x, min y, max x, max y); empty = whole town.
  std::vector<double> region;
};

// Writes FILE.partial then renames it to `path`. Throws std::runtime_error on I/O failure.
void writeTownMap(const Town& town, const std::string& path, const MapOptions& opt = {});

}  // namespace dt
