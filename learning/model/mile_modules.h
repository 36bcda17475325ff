// MILE's building blocks as torch modules, one file each as MILE splits them:
// learning/model/backbone.h (ResNet-18, batch norm), learning/model/lift_splat.h (the
// frustum's cells and the splat), learning/model/encoder.h (the image, route and
// observation encoders: x_t), learning/model/transition.h (the RSSM),
// learning/model/decoder.h (the StyleGAN-like decoder) and learning/model/policy.h. Sizes
// come from MileConfig.
//
// Internal to learning/: these headers include libtorch, so only learning/'s
// sources and its tests include them (the rest of the project sees torch-free
// headers such as learning/config/mile_config.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "learning/model/backbone.h"
#include "learning/model/decoder.h"
#include "learning/model/encoder.h"
#include "learning/model/lift_splat.h"
#include "learning/model/policy.h"
#include "learning/model/transition.h"

namespace dt::mile {

inline int64_t parameterCount(const torch::nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

}  // namespace dt::mile
