// A training run's checkpoints: RUN/checkpoints/last.pt holds the model, the
// optimiser, the step, the schedule's length, the sampler's place and torch's
// RNG (rank 0's; every other data-parallel rank keeps its own RNG beside it),
// so that --resume continues as if never stopped; and --init, another run's
// weights as a new run's start.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <cstdint>
#include <string>

#include "learning/data/sequences.h"
#include "learning/model/mile_model.h"

namespace dt::mile {

// What a checkpoint holds beside the weights and the optimiser's state.
struct Checkpoint {
  int64_t step = 0, total = 0;
  SequenceSampler::State sampler;
};

// Writes `path` (as path.partial, renamed) with torch's RNG state.
void saveCheckpoint(const std::string& path, MileModel& model, torch::optim::AdamW& opt,
                    const Checkpoint& c);
// Loads the weights and the optimiser's state, and restores torch's RNG.
// Throws InputError for a file that is not a readable checkpoint.
Checkpoint loadCheckpoint(const std::string& path, MileModel& model, torch::optim::AdamW& opt);

// Data-parallel ranks draw their own noise: rank r > 0 keeps its RNG state
// beside the checkpoint `ckpt` (rank 0's is inside it). Loading throws
// InputError where it is missing (resumed with another number of ranks).
void saveRankRng(const std::string& ckpt, int rank);
void loadRankRng(const std::string& ckpt, int rank);

// --init: another run's weights as the starting point. Every parameter and
// buffer is copied by name and must have this config's shape, but for one
// case: where this config's policy reads more beside [h_t, s_t] than the
// other's, appended after what that one reads (e.g. policy.reads_lifted
// added), the policy's first layer takes the other's columns and zeros for
// the new inputs, so the run starts from the other's actions. The optimiser
// and the schedule start afresh. Throws InputError for a checkpoint that is
// missing or of another structure or size.
void initFrom(const std::string& checkpoint, const MileConfig& cfg, MileModel& model);

}  // namespace dt::mile
