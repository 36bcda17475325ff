// `dreamtown train`: MILE trained offline on a collected dataset. A run
// directory holds config.yaml (every setting, resolved), metrics.jsonl (one
// line per logged step: step, loss, every loss term, lr, samples_per_s),
// checkpoints/last.pt (model, optimiser, schedule, sampler state, step),
// curves.png and pictures/ (BEV: ground truth, prediction, imagination) and,
// with held-out data, held_out.jsonl (its loss at every checkpoint).
// --resume continues the same run from its last checkpoint; --init starts a
// new run from another run's weights. Torch-free header.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "learning/config/mile_config.h"
#include "learning/data/sequences.h"
#include "world/util/chart.h"

namespace dt {

struct TrainOptions {
  std::string data, preset = "tiny", out;
  std::string init;  // another run's checkpoint: its weights start this run (fine-tuning)
  std::vector<std::string> overrides;  // "dotted.key=value"
  int64_t steps = 0;                   // 0: the config's optimiser.steps (or --minutes)
  double minutes = 0;                  // > 0: stop after this long (the schedule fits it)
  int64_t stop_after = 0;  // > 0: checkpoint and stop after this many steps (a time slice)
  bool resume = false;
  int threads = 0;  // torch intra-op threads; 0 = every core
  int log_every = 10, checkpoint_every = 200, picture_every = 500;
  int loader_workers = 1;
  // Datasets (a comma list) whose loss is measured, never trained on, at
  // every checkpoint: RUN/held_out.jsonl, the same sequences each time.
  std::string held_out;
  int held_out_batches = 8;
};

struct TrainResult {
  int64_t steps = 0, total_steps = 0;
  double wall_s = 0, samples_per_s = 0, loss = 0;
  std::string checkpoint;
};

// Throws InputError (bad preset, key, data directory, or a run made with other
// settings) and std::runtime_error (I/O).
TrainResult train(const TrainOptions& opt);

// The run's training curves (RUN/curves.png and .svg) from RUN/metrics.jsonl:
// the total loss and each term (raw values faint, a moving average on top),
// the held-out loss where RUN/held_out.jsonl has it, and the learning rate. No panels while it has
// no lines. train() draws it when it ends; `dreamtown plot RUN` whenever asked.
Chart curvesChart(const std::string& run);
// The windows a config's model trains on: its sequence length and rate, the
// standstill rule, its image size, and depth and semantic images where its
// losses need them (dreamtown.data.Sequences reads with the same spec).
SequenceSpec sequenceSpec(const MileConfig& cfg);

}  // namespace dt
