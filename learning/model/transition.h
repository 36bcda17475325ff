// MILE's transition model: the recurrent state-space model (RSSM) whose
// deterministic state h_t a GRU carries from the last stochastic state and
// action, with Gaussian prior and posterior heads over s_t. Sizes come from
// MileConfig.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <torch/torch.h>

#include "learning/config/mile_config.h"

namespace dt::mile {

using torch::Tensor;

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

}  // namespace dt::mile
