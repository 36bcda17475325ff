// dreamtown._core's SequenceLoader and sequence_spec (python/dreamtown/data.py).
#pragma once

#include <pybind11/pybind11.h>

namespace dt::py_bindings {

void addSequences(pybind11::module_& m);

}  // namespace dt::py_bindings
