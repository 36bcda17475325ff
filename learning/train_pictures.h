// The trainer's pictures: a sheet of BEV ground truth, prediction and
// imagination (with the lifted head, depth and camera classes where the run
// supervises them) for the first sequence of a batch (curvesChart, in
// trainer.h, is made in the same file).
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <string>

#include "learning/model/mile_model.h"
#include "learning/tensors.h"

namespace dt::mile {

// Restores torch's RNG when it goes out of scope: pictures (imagination
// samples the prior) and held-out losses must not change what training
// draws next.
struct RngFork {
  Tensor saved;
  RngFork();
  ~RngFork();
  RngFork(const RngFork&) = delete;
  RngFork& operator=(const RngFork&) = delete;
};

// Ground truth, prediction (posterior) and imagination (prior + own actions
// from the middle of the sequence) for the first sequence of `batch`, as a
// PNG at `path`. Leaves torch's RNG as it found it (imagination samples the
// prior: pictures must not change what training draws next) and the model in
// training mode.
void writePictures(MileModel& model, const Batch& batch, const std::string& path);

}  // namespace dt::mile
