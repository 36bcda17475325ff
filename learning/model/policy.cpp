#include "learning/model/policy.h"

namespace dt::mile {

namespace nn = torch::nn;

PolicyImpl::PolicyImpl(int in, const std::vector<int>& widths) {
  net = nn::Sequential();
  int prev = in;
  for (int w : widths) {
    net->push_back(nn::Linear(prev, w));
    net->push_back(nn::ReLU());
    prev = w;
  }
  net->push_back(nn::Linear(prev, 2));
  net->push_back(nn::Tanh());
  register_module("net", net);
}

Tensor PolicyImpl::forward(const Tensor& x) { return net->forward(x); }

}  // namespace dt::mile
