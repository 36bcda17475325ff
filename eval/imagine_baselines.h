// Reference world models for `imagine` (docs/evaluation.md, "Imagination
// against the branches"): bounds to read a learned model's figures against,
// on the same episodes and branches.
// - `oracle:` imagines by driving the simulator (WorldModel::offerSimulator)
//   with the given actions: IoU 1, and the action sensitivity the branches'
//   futures allow (the ceiling);
// - `blind:` imagines the true future of braking whatever the actions: exact
//   for `brake`, sensitivity 0 (a perfect model of one future that ignores
//   its actions).
// Both drive as the privileged expert (rrtconnect) with a model step every
// 0.2 s, imagine class maps of 96 x 96, and plan to hold the control they
// drive with (the `own` branch).
#pragma once

#include "eval/evaluate.h"

namespace dt {

// Matches "oracle:" and "blind:".
AgentKind imagineBaselines();

}  // namespace dt
