// MILE's building blocks as torch modules, one file each as MILE splits them:
// learning/backbone.h (ResNet-18, batch norm), learning/lift_splat.h (the
// frustum's cells and the splat), learning/encoder.h (the image, route and
// observation encoders: x_t), learning/transition.h (the RSSM),
// learning/decoder.h (the StyleGAN-like decoder) and learning/policy.h. Sizes
// come from MileConfig.
//
// Internal to learning/: these headers include libtorch, so only learning/'s
// sources and its tests include them (the rest of the project sees torch-free
// headers such as learning/mile_config.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "learning/backbone.h"
#include "learning/decoder.h"
#include "learning/encoder.h"
#include "learning/lift_splat.h"
#include "learning/policy.h"
#include "learning/transition.h"

namespace dt::mile {

inline int64_t parameterCount(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

}  // namespace dt::mile
