// A JSON value read as a C++ value with the checks nlohmann's get<>() leaves
// out: an integer field must hold a JSON integer within the type's range
// (get<uint64_t>() of 5.7e21 is undefined behaviour, of 2.5 a silent 2).
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

#include "world/util/input_error.h"

namespace dt {

// `what` names the field in the InputError ("log.jsonl:3: 'route_seed'").
template <typename T>
T jsonValue(const nlohmann::json& v, const std::string& what) {
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!v.is_number_integer())
      throw InputError(what + " has the wrong type (an integer is needed, not " +
                       std::string(v.type_name()) + ")");
    constexpr auto hi = static_cast<uint64_t>(std::numeric_limits<T>::max());
    if (v.is_number_unsigned()) {
      const auto u = v.get<uint64_t>();
      if (u > hi) throw InputError(what + " is out of range: " + v.dump());
      return static_cast<T>(u);
    }
    const auto s = v.get<int64_t>();
    if (s < static_cast<int64_t>(std::numeric_limits<T>::min()) ||
        (s > 0 && static_cast<uint64_t>(s) > hi))
      throw InputError(what + " is out of range: " + v.dump());
    return static_cast<T>(s);
  } else {
    try {
      return v.get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw InputError(what + " has the wrong type (" + e.what() + ")");
    }
  }
}

}  // namespace dt
