// MILE's policy: an MLP from the latent state [h_t, s_t] (and what it reads
// beside it) to the action (acceleration, steering) in [-1, 1].
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace dt::mile {

using torch::Tensor;

// MLP with ReLUs -> tanh (acceleration, steering).
struct PolicyImpl : torch::nn::Module {
  PolicyImpl(int in, const std::vector<int>& widths);
  Tensor forward(const Tensor& x);
  torch::nn::Sequential net{nullptr};
};
TORCH_MODULE(Policy);

}  // namespace dt::mile
