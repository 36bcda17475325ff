// The registries `dreamtown list` prints and `dreamtown.towns()` and its
// siblings return in Python: one list of {name, split, description} items per
// registry, the same in both.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace dt::app {

// towns, weathers, styles, blueprints, rigs, planners, agents, suites, presets.
const std::vector<std::string>& registryNames();
// The items of one registry; throws InputError naming the valid registries.
nlohmann::json registryItems(const std::string& what);

}  // namespace dt::app
