// The perfect lift (eval-bev --ceiling, not MILE): the cameras' own classes
// and depth at the model's image size, splatted with the model's geometry
// into its lifted grid, whatever the weights: what that grid can hold. For
// learning/bev_eval.cpp.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include "learning/config/mile_config.h"

namespace dt::mile {

using torch::Tensor;

// M frames of N cameras: camera classes (M, N, H, W) uint8 and depth
// (M, N, H, W) in metres at the model's image size, intrinsics and extrinsics
// (M, N, ...). Returns the mass (M, 5, G, G) the grid's cells receive of
// other, road, lane marking, vehicle and pedestrian (channel = BEV class for
// the last four).
Tensor perfectLift(const MileConfig& c, const Tensor& semantic, const Tensor& depth,
                   const Tensor& K, const Tensor& E);

// (G, G): the lifted grid's cells that overlap the ego's own footprint.
Tensor egoCells(const MileConfig& c);

}  // namespace dt::mile
