// An OpenDRIVE file made a Town through the same builder as our own styles:
// the file's roads, lanes, junction movements and control; the builder's
// connector lanes, sidewalks, crosswalks, buildings and props.
#pragma once

#include <string>
#include <vector>

#include "world/opendrive/opendrive.h"
#include "world/town.h"

namespace dt::odr {

// Builds a Town from a parsed map; `warnings` receives what was approximated
// (flattened elevation, lane types not modelled). Throws InputError naming the
// element when the map cannot be built faithfully.
Town buildTown(const Map& m, std::vector<std::string>* warnings = nullptr);

// parseOpenDrive + buildTown, logging the warnings.
Town importOpenDrive(const std::string& path);

}  // namespace dt::odr
