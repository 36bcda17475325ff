// Lift-Splat (Philion and Fidler), as MILE lifts its image features: the BEV
// cell each frustum point of each camera falls in, the depth bins, and the
// sum-pooling of features times depth probabilities into the grid.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>

#include "learning/config/mile_config.h"

namespace dt::mile {

using torch::Tensor;

// Lift-Splat geometry. For each camera and each frustum point (depth bin k,
// feature row i, column j), the index of the BEV feature cell it falls in:
// b * G^2 + row * G + col, with b = camera index / n_cameras and G =
// bev.featureSize(); -1 outside the grid or outside [bev.z_min, bev.z_max).
//
// The point is depth_k * K^-1 (u, v, 1) in the camera frame (OpenCV axes: x
// right, y down, z forward; depth is z), with (u, v) the centre of feature cell
// (i, j) in input-image pixels, pixel edges at integers as in
// CameraSpec::intrinsics (so the centre of input pixel c is at u = c + 0.5). It
// moves to the ego frame (ISO: x forward, y left, z up) by the camera-to-ego
// extrinsics, then to label pixel-centre coordinates as world/bev.h does, row =
// ego_row - x / resolution and col = ego_col - y / resolution, and to the cell
// floor((row + 0.5) / downsample), floor((col + 0.5) / downsample).
//
// intrinsics (M * n_cameras, 3, 3) of the image as the model sees it,
// extrinsics (M * n_cameras, 4, 4); returns int64 (M * n_cameras, D, Hf, Wf).
Tensor frustumCells(const MileConfig& c, const Tensor& intrinsics, const Tensor& extrinsics,
                    int64_t n_cameras, int64_t image_h, int64_t image_w, int64_t feature_h,
                    int64_t feature_w);
// The depth bins' centres in metres, D of them.
Tensor depthBins(const MileConfig& c);

// Sum-pools the outer product of features (M * n, C, Hf, Wf) and depth
// probabilities (M * n, D, Hf, Wf) into the cells (from frustumCells):
// returns (M, C, G, G), every camera of a frame in the same grid.
Tensor splat(const Tensor& features, const Tensor& depth_probs, const Tensor& cells, int64_t frames,
             int64_t grid);

}  // namespace dt::mile
