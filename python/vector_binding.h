// dreamtown._core's VectorCore (python/dreamtown/vector.py).
#pragma once

#include <pybind11/pybind11.h>

namespace dt::py_bindings {

void addVector(pybind11::module_& m);

}  // namespace dt::py_bindings
