// The fixed manoeuvres a fork's branch drives (`imagine`'s brake, keep, left
// and right; `collect --branches`): each one action held for the whole
// branch, made from the control the car held at the fork.
#pragma once

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "agents/world_model.h"

namespace dt {

inline const std::vector<std::string>& manoeuvreNames() {
  static const std::vector<std::string> names = {"brake", "keep", "left", "right"};
  return names;
}

// `held`: the car's action at the fork. brake: full brake, wheels straight;
// keep: `held`; left / right: `held` with its steering `steer_step` to that
// side (negative steering is left).
inline ModelAction manoeuvre(const std::string& name, const ModelAction& held,
                             double steer_step = 0.5) {
  if (name == "brake") return {-1.0, 0.0};
  if (name == "keep") return held;
  if (name == "left") return {held.acceleration, std::clamp(held.steering - steer_step, -1.0, 1.0)};
  if (name == "right")
    return {held.acceleration, std::clamp(held.steering + steer_step, -1.0, 1.0)};
  throw std::invalid_argument("manoeuvre: unknown manoeuvre '" + name + "'");
}

}  // namespace dt
