// `dreamtown export-model`: a trained run's model as a directory to ship.
// Torch-free header.
#pragma once

#include <cstdint>
#include <string>

namespace dt {

// A run's model as a directory to ship or share: OUT/checkpoints/last.pt with
// the weights alone (no optimiser, sampler or RNG state), beside the run's
// config.yaml and dataset.json: the layout `mile:OUT/checkpoints/last.pt`
// loads. Each file is written as X.partial and renamed. Throws InputError
// for a checkpoint that does not load as its run's model.
struct ExportResult {
  int64_t step = 0;
  uint64_t bytes = 0;  // of the exported last.pt
  std::string checkpoint;
};
ExportResult exportModel(const std::string& checkpoint, const std::string& out_dir);

}  // namespace dt
