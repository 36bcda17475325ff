// `dreamtown bench train | infer`: the model's speed on this machine, each
// against a baseline measured in the same run. Torch-free header.
#pragma once

#include <cstdint>
#include <string>

namespace dt {

struct TrainBench {
  std::string preset, precision;  // precision: the config's, or the bench's --precision
  int batch = 0, length = 0, steps = 0, threads = 0;
  double fp32_samples_per_s = 0;  // with bf16: the same steps in float32, in the same run
  double samples_per_s = 0;  // sequences of `length` frames a second, forward + backward + AdamW
  double forward_flops = 0;  // per batch, counted by torch's profiler (conv, matmul, add, mul)
  double model_flops_per_s = 0;  // 3 x forward flops (forward + backward) x steps / s
  double gemm_flops_per_s = 0;   // a 2048 x 2048 float matmul, same threads
  double ratio = 0;              // model / gemm
  int64_t parameters = 0;
};

struct InferBench {
  std::string preset;
  int length = 0, steps = 0, threads = 0;
  double recurrent_hz = 0;  // one recurrent step (state carried), batch 1
  double reset_hz = 0;      // the state recomputed from the last `length` frames each step
  double speedup = 0;
};

// Random inputs of the preset's shapes, the front camera's geometry; synthetic
// data so the figures are the model's, not the loader's. Throws InputError on
// a bad preset.
// `precision` empty: the preset's; else fp32 or bf16 (InputError otherwise).
TrainBench benchTrain(const std::string& preset, int steps = 6, int threads = 0,
                      const std::string& precision = "");
InferBench benchInfer(const std::string& preset, int steps = 30, int threads = 0);

}  // namespace dt
