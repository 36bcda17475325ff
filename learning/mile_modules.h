// MILE's building blocks as torch modules: ResNet-18 backbones, the image
// encoder with its depth distribution, Lift-Splat pooling into the BEV grid,
// the observation encoder (BEV features + route + speed -> x_t), the RSSM, the
// StyleGAN-like decoder and the policy. Sizes come from MileConfig.
//
// Internal to learning/: this header includes libtorch, so only learning/'s
// sources and its tests include it (the rest of the project sees torch-free
// headers such as learning/mile_config.h).
#pragma once

#include <torch/torch.h>

#include <functional>
#include <string>
#include <vector>

#include "learning/mile_config.h"

namespace dt::mile {

using torch::Tensor;

// Batch norm over (N, C, H, W). While training under data parallelism its
// statistics span every rank's batch (sync batch norm: setBatchNormSync), so
// K ranks of B normalise as one batch of K x B; otherwise it is torch's own.
// Its parameters and buffers are named as BatchNorm's.
struct BatchNormImpl : torch::nn::Module {
  explicit BatchNormImpl(int channels);
  Tensor forward(const Tensor& x);
  Tensor weight, bias, running_mean, running_var, num_batches_tracked;
  double momentum = 0.1, eps = 1e-5;
};
TORCH_MODULE(BatchNorm);

// A differentiable sum across data-parallel ranks (its backward sums the
// gradients likewise); empty: batch norm stays local. Set by the trainer.
using RankSum = std::function<Tensor(const Tensor&)>;
void setBatchNormSync(RankSum sum);

// torchvision's BasicBlock: two 3x3 convolutions with batch norm and a residual.
struct BasicBlockImpl : torch::nn::Module {
  BasicBlockImpl(int in, int out, int stride);
  Tensor forward(const Tensor& x);
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  BatchNorm bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};  // 1x1 conv + BN when the shape changes
};
TORCH_MODULE(BasicBlock);

// ResNet-18 without its classifier: a 7x7/2 stem, a 3x3/2 max pool, then four
// stages of two blocks each of `widths` channels, at strides 4, 8, 16 and 32.
// With widths {64, 128, 256, 512} and 3 input channels: torchvision's 11.18 M.
struct ResNet18Impl : torch::nn::Module {
  ResNet18Impl(int in_channels, const std::vector<int>& widths);
  std::vector<Tensor> forward(const Tensor& x);  // the four stages' outputs
  torch::nn::Conv2d conv1{nullptr};
  BatchNorm bn1{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
};
TORCH_MODULE(ResNet18);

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

// A diagonal Gaussian.
struct Gaussian {
  Tensor mu, sigma;
  Tensor sample() const { return mu + sigma * torch::randn_like(sigma); }
};

// Linear -> LeakyReLU -> Linear to (mu, softplus + min_std), as MILE's
// RepresentationModel: the prior reads h_t, the posterior [h_t, x_t].
struct GaussianHeadImpl : torch::nn::Module {
  GaussianHeadImpl(int in, int state, double min_std);
  Gaussian forward(const Tensor& x);
  torch::nn::Linear fc1{nullptr}, fc2{nullptr};
  double min_std;
};
TORCH_MODULE(GaussianHead);

// The recurrent state-space model: h_t = GRU(pre([s_{t-1}, act(a_{t-1})]), h_{t-1}).
struct RssmImpl : torch::nn::Module {
  explicit RssmImpl(const MileConfig& c);
  Tensor transition(const Tensor& h, const Tensor& s, const Tensor& action);
  Gaussian prior(const Tensor& h) { return prior_head(h); }
  Gaussian posterior(const Tensor& h, const Tensor& x) {
    return posterior_head(torch::cat({h, x}, -1));
  }
  torch::nn::Linear action_layer{nullptr}, pre_gru{nullptr};
  torch::nn::GRUCell gru{nullptr};
  GaussianHead prior_head{nullptr}, posterior_head{nullptr};
};
TORCH_MODULE(Rssm);

// StyleGAN's adaptive instance norm: normalise each channel over space, then
// scale and shift it by an affine map of the latent.
struct AdaInImpl : torch::nn::Module {
  AdaInImpl(int latent, int channels);
  Tensor forward(const Tensor& x, const Tensor& latent);
  torch::nn::Linear affine{nullptr};
  int channels;
};
TORCH_MODULE(AdaIn);

// 3x3 conv (no bias) -> LeakyReLU -> AdaIN.
struct ConvAdaInImpl : torch::nn::Module {
  ConvAdaInImpl(int in, int out, int latent);
  Tensor forward(const Tensor& x, const Tensor& latent);
  torch::nn::Conv2d conv{nullptr};
  AdaIn norm{nullptr};
};
TORCH_MODULE(ConvAdaIn);

// The learned constant (widths[0] x rows x cols), AdaIN, a conv; then per
// further width a x2 bilinear upsampling and two convs, each followed by AdaIN
// of the latent; then 1x1 convolutions to the heads' channels (one module).
struct StyleDecoderImpl : torch::nn::Module {
  StyleDecoderImpl(int latent, const std::vector<int>& widths, int rows, int cols,
                   const std::vector<int>& heads);
  std::vector<Tensor> forward(const Tensor& latent);  // (M, L) -> one (M, head, H, W) per head
  Tensor constant;
  AdaIn first_norm{nullptr};
  ConvAdaIn first_conv{nullptr};
  std::vector<std::pair<ConvAdaIn, ConvAdaIn>> blocks;
  torch::nn::Conv2d head{nullptr};  // every head's channels, in order
  std::vector<int64_t> split;
};
TORCH_MODULE(StyleDecoder);

// MLP with ReLUs -> tanh (acceleration, steering).
struct PolicyImpl : torch::nn::Module {
  PolicyImpl(int in, const std::vector<int>& widths);
  Tensor forward(const Tensor& x);
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(Policy);

int64_t parameterCount(const torch::nn::Module& m);

}  // namespace dt::mile
