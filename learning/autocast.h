// Mixed precision for a forward pass (config key `precision`). Inside an
// AutocastScope of "bf16", libtorch's CPU autocast runs convolutions, linear
// layers and matrix products in bfloat16 (oneDNN's kernels; fast where the CPU
// has AVX512-BF16 or AMX) and keeps the weights, the optimiser and the ops on
// its float32 list in float32. The losses take the outputs as float32
// (losses.cpp), and the backward pass runs outside the scope, as autocast
// wants. "fp32" is a no-op. Internal (torch).
#pragma once

#include <c10/core/ScalarType.h>

#include <string>

namespace dt::mile {

// Whether the CPU has bfloat16 arithmetic (AVX512-BF16 or AMX-BF16), read
// from a /proc/cpuinfo text: without it oneDNN emulates bf16 and a bf16
// forward pass runs about 10x slower than fp32 (docs/training.md).
bool cpuHasBf16(const std::string& cpuinfo);
// The same for this machine (false where /proc/cpuinfo cannot be read).
bool cpuHasBf16();

class AutocastScope {
 public:
  explicit AutocastScope(const std::string& precision);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool on_ = false, was_enabled_ = false;
  c10::ScalarType was_dtype_{};
};

}  // namespace dt::mile
