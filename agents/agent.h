// An Agent drives one vehicle of a World: each control tick it observes and
// returns a control. Privileged agents (experts, traffic) read the World's
// state directly; a learned agent will read only its sensors.
#pragma once

#include <string>

#include "world/vehicle.h"
#include "world/world.h"

namespace dt {

class Agent {
 public:
  virtual ~Agent() = default;
  virtual std::string name() const = 0;
  // Called once per tick before World::tick(); must not change the World.
  virtual VehicleControl act(const World& world, int vehicle) = 0;
};

}  // namespace dt
