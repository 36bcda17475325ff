// MILE's convolutional building blocks: a convolution layer, batch norm
// (synchronised across data-parallel ranks while training), torchvision's
// BasicBlock and ResNet-18 without its classifier. The encoders are made of them.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace dt::mile {

using torch::Tensor;

// A k x k convolution, `stride`, `pad`, without a bias unless asked.
torch::nn::Conv2d convLayer(int in, int out, int k, int stride = 1, int pad = 0, bool bias = false);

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

}  // namespace dt::mile
