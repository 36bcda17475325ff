#include "learning/model/transition.h"

namespace dt::mile {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace {

Tensor leaky(const Tensor& x) { return F::leaky_relu(x, F::LeakyReLUFuncOptions()); }

}  // namespace

GaussianHeadImpl::GaussianHeadImpl(int in, int state, double min_std_)
    : fc1(register_module("fc1", nn::Linear(in, in))),
      fc2(register_module("fc2", nn::Linear(in, 2 * state))),
      min_std(min_std_) {}

Gaussian GaussianHeadImpl::forward(const Tensor& x) {
  const auto parts = fc2(leaky(fc1(x))).chunk(2, -1);
  return {parts[0], F::softplus(parts[1]) + min_std};
}

RssmImpl::RssmImpl(const MileConfig& c)
    : action_layer(register_module("action_layer", nn::Linear(2, c.rssm.action_latent))),
      pre_gru(register_module("pre_gru",
                              nn::Linear(c.rssm.state + c.rssm.action_latent, c.rssm.hidden))),
      gru(register_module("gru", nn::GRUCell(c.rssm.hidden, c.rssm.hidden))),
      prior_head(
          register_module("prior", GaussianHead(c.rssm.hidden, c.rssm.state, c.rssm.min_std))),
      posterior_head(register_module(
          "posterior", GaussianHead(c.rssm.hidden + c.embedding, c.rssm.state, c.rssm.min_std))) {}

Tensor RssmImpl::transition(const Tensor& h, const Tensor& s, const Tensor& action) {
  const Tensor a = leaky(action_layer(action));
  return gru(leaky(pre_gru(torch::cat({s, a}, -1))), h);
}

}  // namespace dt::mile
