// A Python world model in `imagine` (dreamtown.evaluate_world_model): an
// object with reset(info), observe(obs) each step, imagine(actions) and,
// optionally, act(obs) when it also drives (else the privileged expert
// drives and the model only watches) and plan(steps) for the `own` branch.
// Its rate is its `hz` attribute (default: every tick). imagine gets a
// (T, 2) float32 array of (acceleration, steering) and returns the BEV of
// each step ahead: (T, 192, 192) uint8 bit-packed as the label (bit k =
// class k), or (T, 8, 192, 192) probabilities (a pixel takes the highest
// class above 0.5). Copying its own state to imagine without changing it is
// the model's business. An exception or a wrong shape ends the episode with
// a named error, as for `python:` agents.
#pragma once

#include <map>
#include <string>

#include "app/bridge/python_agent.h"

namespace dt::py {

// Objects already made in Python, by the names given to them.
AgentKind pythonWorldModels(std::map<std::string, pybind11::object> models);

}  // namespace dt::py
