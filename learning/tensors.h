// A loader's SequenceBatch as the model's tensors: observations and the
// losses' targets (BEV classes from the label bits, instance masks). For the
// trainer and the offline evaluations. Internal (torch).
#pragma once

#include "learning/losses.h"
#include "learning/sequences.h"

namespace dt::mile {

struct Batch {
  Observation obs;
  Targets targets;
};

Batch toTensors(const SequenceBatch& b);

}  // namespace dt::mile
