// A loader's SequenceBatch as the model's tensors: observations and the
// losses' targets (BEV classes from the label bits, instance masks). For the
// trainer and the offline evaluations. Internal (torch).
#pragma once

#include "learning/data/sequences.h"
#include "learning/losses.h"

namespace dt::mile {

struct Batch {
  Observation obs;
  Targets targets;
  // (B, T, 2) what the vehicle drove with from frame t: the transition's
  // a_t. The expert's action (targets.action) but under steering noise or a
  // DAgger learner, where the label is the expert's and the motion the car's.
  Tensor applied;
};

Batch toTensors(const SequenceBatch& b);

}  // namespace dt::mile
