// Between C++ and Python, for the extension and for the interpreter `eval`
// embeds: observation fields become nested dicts of numpy arrays that own
// their buffer, and an action in any of the forms Python gives it becomes a
// VehicleControl.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "app/bridge/env_core.h"
#include "world/vehicle.h"

namespace dt::py {

pybind11::dtype dtypeOf(Dtype t);
// The field's bytes handed to a read-only numpy array (no copy).
pybind11::array toArray(Field&& f);
// "cameras/front/rgb" goes to d["cameras"]["front"]["rgb"].
void insertField(pybind11::dict& root, const std::string& name, pybind11::object value);
pybind11::dict toDict(std::vector<Field> fields);
// An Env's set-up from the dict dreamtown.env.core_arguments makes (town,
// weather, rig, min_route_m, max_route_m, vehicles, walkers, jaywalkers,
// parked_per_km, max_seconds, privileged, expert).
EnvConfig envConfigFrom(const pybind11::dict& d);
// Car `car`'s `info` after a step or reset (docs/python.md): the score so
// far, the new infractions, the end, the tick, the previous observation's
// BEV flow (privileged), the route's length.
pybind11::dict infoDict(const EnvCore& env, int car);
// The infractions new this tick, as dicts with type, t and (if any) with.
pybind11::list infractionList(const StepInfo& i);

// A float32 [acceleration, steering] array (any sequence of two numbers) or a
// dict with throttle, brake and steer (missing keys 0). Throws
// std::invalid_argument saying what is wrong: a wrong shape or type, an
// unknown key, a value that is not finite.
VehicleControl controlFrom(pybind11::handle action);

}  // namespace dt::py
