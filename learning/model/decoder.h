// MILE's decoder: StyleGAN-like, a learned constant upsampled and styled by
// the latent through adaptive instance norm (AdaIN), ending in 1x1 heads (the
// BEV's classes, centre and offset; the image). Sizes come from MileConfig.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <utility>
#include <vector>

namespace dt::mile {

using torch::Tensor;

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

}  // namespace dt::mile
