// Bad user input: an unknown name, a malformed value or file. The CLI maps it
// to exit code 2 and Python to ValueError; the message names the input and
// what would be valid.
#pragma once

#include <stdexcept>

namespace dt {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace dt
