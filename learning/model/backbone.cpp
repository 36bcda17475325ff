#include "learning/model/backbone.h"

#include <utility>

namespace dt::mile {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

nn::Conv2d convLayer(int in, int out, int k, int stride, int pad, bool bias) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(bias));
}

namespace {

nn::Sequential stage(int in, int out, int stride) {
  return nn::Sequential(BasicBlock(in, out, stride), BasicBlock(out, out, 1));
}

RankSum& batchNormSync() {
  static RankSum sum;
  return sum;
}

}  // namespace

void setBatchNormSync(RankSum sum) { batchNormSync() = std::move(sum); }

BatchNormImpl::BatchNormImpl(int channels)
    : weight(register_parameter("weight", torch::ones({channels}))),
      bias(register_parameter("bias", torch::zeros({channels}))),
      running_mean(register_buffer("running_mean", torch::zeros({channels}))),
      running_var(register_buffer("running_var", torch::ones({channels}))),
      num_batches_tracked(register_buffer("num_batches_tracked", torch::zeros({}, torch::kLong))) {}

Tensor BatchNormImpl::forward(const Tensor& x) {
  const RankSum& sum = batchNormSync();
  if (is_training()) {
    torch::NoGradGuard ng;
    num_batches_tracked += 1;
  }
  if (!is_training() || !sum)
    return F::batch_norm(x, running_mean, running_var,
                         F::BatchNormFuncOptions()
                             .weight(weight)
                             .bias(bias)
                             .training(is_training())
                             .momentum(momentum)
                             .eps(eps));
  // Every rank's sums of x and x^2 and its count, summed: the statistics of
  // the whole global batch, with gradients through them to every rank's x.
  const int64_t C = x.size(1);
  const Tensor count = torch::full({1}, static_cast<double>(x.numel() / C), x.options());
  const Tensor local = torch::cat({x.sum({0, 2, 3}), x.pow(2).sum({0, 2, 3}), count});
  const Tensor all = sum(local);
  const Tensor n = all[2 * C];
  const Tensor mean = all.slice(0, 0, C) / n;
  const Tensor var = (all.slice(0, C, 2 * C) / n - mean.pow(2)).clamp_min(0);
  {
    torch::NoGradGuard ng;
    running_mean.mul_(1 - momentum).add_(mean.detach() * momentum);
    running_var.mul_(1 - momentum).add_(var.detach() * (n / (n - 1).clamp_min(1)) * momentum);
  }
  const Tensor scale = (torch::rsqrt(var + eps) * weight).view({1, C, 1, 1});
  return (x - mean.view({1, C, 1, 1})) * scale + bias.view({1, C, 1, 1});
}

BasicBlockImpl::BasicBlockImpl(int in, int out, int stride)
    : conv1(register_module("conv1", convLayer(in, out, 3, stride, 1))),
      conv2(register_module("conv2", convLayer(out, out, 3, 1, 1))),
      bn1(register_module("bn1", BatchNorm(out))),
      bn2(register_module("bn2", BatchNorm(out))) {
  if (stride != 1 || in != out)
    downsample = register_module("downsample",
                                 nn::Sequential(convLayer(in, out, 1, stride), BatchNorm(out)));
}

Tensor BasicBlockImpl::forward(const Tensor& x) {
  Tensor y = torch::relu(bn1(conv1(x)));
  y = bn2(conv2(y));
  return torch::relu(y + (downsample ? downsample->forward(x) : x));
}

ResNet18Impl::ResNet18Impl(int in_channels, const std::vector<int>& w)
    : conv1(register_module("conv1", convLayer(in_channels, w.at(0), 7, 2, 3))),
      bn1(register_module("bn1", BatchNorm(w.at(0)))),
      layer1(register_module("layer1", stage(w.at(0), w.at(0), 1))),
      layer2(register_module("layer2", stage(w.at(0), w.at(1), 2))),
      layer3(register_module("layer3", stage(w.at(1), w.at(2), 2))),
      layer4(register_module("layer4", stage(w.at(2), w.at(3), 2))) {}

std::vector<Tensor> ResNet18Impl::forward(const Tensor& x) {
  // The memory format of the convolution path libtorch picks (ConvParams::
  // use_mkldnn): oneDNN for batches (it works in channels-last), its native
  // kernels for a single small image (they work in NCHW, and channels-last
  // costs a copy per layer). Batch 1 recurrent driving: 39 -> 49 Hz.
  const auto format =
      x.size(0) > 1 ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
  Tensor y = torch::relu(bn1(conv1(x.contiguous(format))));
  y = F::max_pool2d(y, F::MaxPool2dFuncOptions(3).stride(2).padding(1));
  std::vector<Tensor> out;
  out.push_back(y = layer1->forward(y));
  out.push_back(y = layer2->forward(y));
  out.push_back(y = layer3->forward(y));
  out.push_back(layer4->forward(y));
  return out;
}

}  // namespace dt::mile
