// MILE's observation encoder e_phi: the image encoder with its depth
// distribution and feature aggregation, the route encoder, and the encoder
// that lifts the images to BEV (learning/model/lift_splat.h), joins route and speed
// to it and compresses it to x_t. Sizes come from MileConfig.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include <utility>
#include <vector>

#include "learning/config/mile_config.h"
#include "learning/model/backbone.h"

namespace dt::mile {

// MILE's feature aggregation: stride 32 -> 16 -> 8, each level a 3x3 conv + BN +
// ReLU of the backbone's features added to the coarser level upsampled.
// With `in4` > 0 (encoder.lift_stride 4, not MILE) the stride-4 stage joins
// the same way and the output is at 1/4.
struct AggregationImpl : torch::nn::Module {
  AggregationImpl(const std::vector<int>& in /* stride 8, 16, 32 */, int out, int in4 = 0);
  // The backbone's stages, strides 4, 8, 16, 32.
  Tensor forward(const std::vector<Tensor>& stages);
  torch::nn::Sequential top{nullptr}, skip16{nullptr}, skip8{nullptr}, skip4{nullptr};
};
TORCH_MODULE(Aggregation);

// Image -> C_e features at 1/8 and (when lifting) D depth logits at 1/8 (1/4
// with encoder.lift_stride 4).
// Reads RGB in [0, 1]; normalises with ImageNet's statistics.
struct ImageEncoderImpl : torch::nn::Module {
  ImageEncoderImpl(const MileConfig& c, bool depth);
  // images (M, 3, H, W) -> {features (M, C_e, H/8, W/8), depth logits (M, D, H/8, W/8) or
  // undefined}
  std::pair<Tensor, Tensor> forward(const Tensor& images);
  ResNet18 backbone{nullptr};
  Aggregation features{nullptr}, depth{nullptr};
  torch::nn::Conv2d depth_head{nullptr};
  Tensor mean, std;  // buffers
};
TORCH_MODULE(ImageEncoder);

// Route map (M, 1, S, S) in [0, 1] -> (M, route.features): ResNet-18, mean pool, linear.
struct RouteEncoderImpl : torch::nn::Module {
  explicit RouteEncoderImpl(const MileConfig& c);
  Tensor forward(const Tensor& route);
  ResNet18 backbone{nullptr};
  torch::nn::Linear fc{nullptr};
};
TORCH_MODULE(RouteEncoder);

// What one frame gives the encoder; leading dimension M frames.
struct Observation {
  Tensor image;       // (M, N, 3, H, W) float RGB in [0, 1], N cameras
  Tensor intrinsics;  // (M, N, 3, 3) of the image at H x W
  Tensor extrinsics;  // (M, N, 4, 4) camera to ego
  Tensor route;       // (M, 1, route.size, route.size) in [0, 1]
  Tensor speed;       // (M, 1) m/s
};

// e_phi: images lifted and pooled to BEV (or, with no_3d, image features side
// by side), route and speed features broadcast over it, a ResNet-18 down to
// x_t (M, embedding). forward() caches the frustum cells of the last camera
// geometry: one encoder serves one thread at a time.
struct ObservationEncoderImpl : torch::nn::Module {
  explicit ObservationEncoderImpl(const MileConfig& c);
  // `bev_features`: when given, receives the pooled (M, C_e, G, G) grid (or the
  // image features with no_3d), before route and speed join it. `depth`: when
  // given, receives the depth logits (M, N, D, H/8, W/8) (undefined with no_3d).
  // `image_features`: when given, receives the image encoder's features
  // (M, N, C_e, H/8, W/8).
  Tensor forward(const Observation& obs, Tensor* bev_features = nullptr, Tensor* depth = nullptr,
                 Tensor* image_features = nullptr);
  MileConfig config;
  ImageEncoder image{nullptr};
  RouteEncoder route{nullptr};
  torch::nn::Sequential speed{nullptr};
  ResNet18 compress{nullptr};
  torch::nn::Linear project{nullptr};  // only when compress.widths[3] != embedding

 private:
  Tensor cells_, cells_K_, cells_E_;  // frustumCells of the last geometry seen
};
TORCH_MODULE(ObservationEncoder);

}  // namespace dt::mile
