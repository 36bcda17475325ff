#include "learning/model/encoder.h"

#include "learning/model/lift_splat.h"

namespace dt::mile {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace {

nn::Sequential convBnRelu(int in, int out) {
  return nn::Sequential(convLayer(in, out, 3, 1, 1), BatchNorm(out), nn::ReLU());
}

Tensor resize(const Tensor& x, const Tensor& like) {
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{like.size(-2), like.size(-1)})
                               .mode(torch::kBilinear)
                               .align_corners(false));
}

}  // namespace

AggregationImpl::AggregationImpl(const std::vector<int>& in, int out, int in4)
    : top(register_module("top", convBnRelu(in.at(2), out))),
      skip16(register_module("skip16", convBnRelu(in.at(1), out))),
      skip8(register_module("skip8", convBnRelu(in.at(0), out))) {
  if (in4 > 0) skip4 = register_module("skip4", convBnRelu(in4, out));
}

Tensor AggregationImpl::forward(const std::vector<Tensor>& s) {
  Tensor x = top->forward(s.at(3));
  x = skip16->forward(s.at(2)) + resize(x, s.at(2));
  x = skip8->forward(s.at(1)) + resize(x, s.at(1));
  return skip4 ? skip4->forward(s.at(0)) + resize(x, s.at(0)) : x;
}

ImageEncoderImpl::ImageEncoderImpl(const MileConfig& c, bool lift) {
  const auto& w = c.encoder.widths;
  const std::vector<int> in{w.at(1), w.at(2), w.at(3)};
  const int in4 = c.encoder.lift_stride == 4 ? w.at(0) : 0;
  backbone = register_module("backbone", ResNet18(3, w));
  features = register_module("features", Aggregation(in, c.encoder.features, in4));
  if (lift) {
    depth = register_module("depth", Aggregation(in, c.encoder.features, in4));
    depth_head =
        register_module("depth_head", convLayer(c.encoder.features, c.depth.bins, 1, 1, 0, true));
  }
  mean = register_buffer("mean", torch::tensor({0.485f, 0.456f, 0.406f}).view({1, 3, 1, 1}));
  std = register_buffer("std", torch::tensor({0.229f, 0.224f, 0.225f}).view({1, 3, 1, 1}));
}

std::pair<Tensor, Tensor> ImageEncoderImpl::forward(const Tensor& images) {
  const auto s = backbone->forward((images - mean) / std);
  Tensor f = features->forward(s);
  Tensor d;
  if (depth) d = depth_head->forward(depth->forward(s));
  return {f, d};
}

RouteEncoderImpl::RouteEncoderImpl(const MileConfig& c)
    : backbone(register_module("backbone", ResNet18(1, c.route.widths))),
      fc(register_module("fc", nn::Linear(c.route.widths.at(3), c.route.features))) {}

Tensor RouteEncoderImpl::forward(const Tensor& route) {
  return fc(backbone->forward(route).back().mean({2, 3}));
}

ObservationEncoderImpl::ObservationEncoderImpl(const MileConfig& c) : config(c) {
  image = register_module("image", ImageEncoder(c, !c.ablation.no_3d));
  route = register_module("route", RouteEncoder(c));
  speed = register_module(
      "speed", nn::Sequential(nn::Linear(1, c.speed.features), nn::ReLU(),
                              nn::Linear(c.speed.features, c.speed.features), nn::ReLU()));
  const int in = c.encoder.features + c.route.features + c.speed.features;
  compress = register_module("compress", ResNet18(in, c.compress.widths));
  if (c.compress.widths.at(3) != c.embedding)
    project = register_module("project", nn::Linear(c.compress.widths.at(3), c.embedding));
}

Tensor ObservationEncoderImpl::forward(const Observation& obs, Tensor* bev_features,
                                       Tensor* depth_logits, Tensor* image_features) {
  const int64_t M = obs.image.size(0), N = obs.image.size(1);
  auto [feat, depth] = image->forward(obs.image.flatten(0, 1));
  const int64_t C = feat.size(1), Hf = feat.size(2), Wf = feat.size(3);
  if (image_features) *image_features = feat.view({M, N, C, Hf, Wf});
  Tensor bev;
  if (config.ablation.no_3d) {
    // Cameras side by side: (M, C, Hf, N Wf).
    bev = feat.view({M, N, C, Hf, Wf}).permute({0, 2, 3, 1, 4}).reshape({M, C, Hf, N * Wf});
  } else {
    const Tensor K = obs.intrinsics.flatten(0, 1), E = obs.extrinsics.flatten(0, 1);
    // A rig's geometry rarely changes: reuse the cells while it does not.
    if (!cells_.defined() || cells_.size(0) != K.size(0) || cells_.size(2) != Hf ||
        cells_.size(3) != Wf || !torch::equal(K, cells_K_) || !torch::equal(E, cells_E_)) {
      cells_ = frustumCells(config, K, E, N, obs.image.size(-2), obs.image.size(-1), Hf, Wf);
      cells_K_ = K.clone();
      cells_E_ = E.clone();
    }
    bev = splat(feat, depth.softmax(1), cells_, M, config.bev.featureSize());
    if (depth_logits) *depth_logits = depth.reshape({M, N, depth.size(1), Hf, Wf});
  }
  if (bev_features) *bev_features = bev;
  const Tensor r = route->forward(obs.route);
  const Tensor m = speed->forward(obs.speed / config.speed.normalisation);
  const auto spread = [&](const Tensor& v) {
    return v.view({M, -1, 1, 1}).expand({M, v.size(1), bev.size(2), bev.size(3)});
  };
  Tensor x = compress->forward(torch::cat({bev, spread(r), spread(m)}, 1)).back().mean({2, 3});
  return project ? project(x) : x;
}

}  // namespace dt::mile
