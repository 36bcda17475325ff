#include "learning/mile_modules.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>

namespace dt::mile {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

namespace {

nn::Conv2d conv(int in, int out, int k, int stride = 1, int pad = 0, bool bias = false) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad).bias(bias));
}

nn::Sequential stage(int in, int out, int stride) {
  return nn::Sequential(BasicBlock(in, out, stride), BasicBlock(out, out, 1));
}

nn::Sequential convBnRelu(int in, int out) {
  return nn::Sequential(conv(in, out, 3, 1, 1), BatchNorm(out), nn::ReLU());
}

Tensor leaky(const Tensor& x) { return F::leaky_relu(x, F::LeakyReLUFuncOptions()); }

Tensor resize(const Tensor& x, const Tensor& like) {
  return F::interpolate(x, F::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{like.size(-2), like.size(-1)})
                               .mode(torch::kBilinear)
                               .align_corners(false));
}

}  // namespace

namespace {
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
    : conv1(register_module("conv1", conv(in, out, 3, stride, 1))),
      conv2(register_module("conv2", conv(out, out, 3, 1, 1))),
      bn1(register_module("bn1", BatchNorm(out))),
      bn2(register_module("bn2", BatchNorm(out))) {
  if (stride != 1 || in != out)
    downsample =
        register_module("downsample", nn::Sequential(conv(in, out, 1, stride), BatchNorm(out)));
}

Tensor BasicBlockImpl::forward(const Tensor& x) {
  Tensor y = torch::relu(bn1(conv1(x)));
  y = bn2(conv2(y));
  return torch::relu(y + (downsample ? downsample->forward(x) : x));
}

ResNet18Impl::ResNet18Impl(int in_channels, const std::vector<int>& w)
    : conv1(register_module("conv1", conv(in_channels, w.at(0), 7, 2, 3))),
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
        register_module("depth_head", conv(c.encoder.features, c.depth.bins, 1, 1, 0, true));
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

Tensor depthBins(const MileConfig& c) {
  return torch::arange(c.depth.bins, torch::kDouble) * c.depth.step() + c.depth.min;
}

Tensor frustumCells(const MileConfig& c, const Tensor& intrinsics, const Tensor& extrinsics,
                    int64_t n_cameras, int64_t image_h, int64_t image_w, int64_t feature_h,
                    int64_t feature_w) {
  torch::NoGradGuard no_grad;
  const auto dbl = torch::TensorOptions().dtype(torch::kDouble).device(intrinsics.device());
  const Tensor K = intrinsics.to(dbl), M = extrinsics.to(dbl);
  const int64_t cams = K.size(0);
  // Feature cell centres in input pixels: cell j spans [j, j + 1) * W / Wf.
  const Tensor u = (torch::arange(feature_w, dbl) + 0.5) * (double(image_w) / feature_w);
  const Tensor v = (torch::arange(feature_h, dbl) + 0.5) * (double(image_h) / feature_h);
  const auto grid = torch::meshgrid({v, u}, "ij");
  const Tensor pix =
      torch::stack({grid[1], grid[0], torch::ones_like(grid[0])}, -1);  // (Hf, Wf, 3)
  // Rays with unit depth: K^-1 (u, v, 1), per camera: (cams, Hf, Wf, 3).
  const Tensor rays = torch::einsum("nij,hwj->nhwi", {torch::inverse(K), pix});
  const Tensor depths = depthBins(c).to(dbl.device());
  const Tensor cam = rays.unsqueeze(1) * depths.view({1, -1, 1, 1, 1});  // (cams, D, Hf, Wf, 3)
  const Tensor R = M.slice(1, 0, 3).slice(2, 0, 3), t = M.slice(1, 0, 3).select(2, 3);
  const Tensor ego = torch::einsum("nij,ndhwj->ndhwi", {R, cam}) + t.view({cams, 1, 1, 1, 3});
  const Tensor x = ego.select(-1, 0), y = ego.select(-1, 1), z = ego.select(-1, 2);
  const double ds = c.bev.feature_downsample;
  const int64_t G = c.bev.featureSize();
  const Tensor row = torch::floor((c.bev.ego_row - x / c.bev.resolution + 0.5) / ds);
  const Tensor col = torch::floor((c.bev.ego_col - y / c.bev.resolution + 0.5) / ds);
  const Tensor inside =
      (row >= 0) & (row < G) & (col >= 0) & (col < G) & (z >= c.bev.z_min) & (z < c.bev.z_max);
  const Tensor frame = torch::div(torch::arange(cams, dbl.dtype(torch::kLong)), n_cameras, "floor")
                           .view({-1, 1, 1, 1});
  const Tensor cell = frame * (G * G) + row.to(torch::kLong) * G + col.to(torch::kLong);
  return torch::where(inside, cell, torch::full_like(cell, -1));
}

namespace {

// Lift-splat without the lifted tensor: pooled[cell(p, d)] += depth(p, d)
// feature(p) for every pixel p and depth bin d of every camera, with its
// backward written out. As tensor ops (outer product, index_add) the
// (points, C) product was built, gathered back (index_select) and multiplied
// out again in the backward: 15 % of a tiny training step (bench train).
struct SplatFn : torch::autograd::Function<SplatFn> {
  // features (cams, P, C), depth (cams, P, D), cells (cams, P, D) int64 into
  // frames * G * G, or -1; cameras of frame f are f n .. f n + n - 1.
  static Tensor forward(torch::autograd::AutogradContext* ctx, const Tensor& features_in,
                        const Tensor& depth_in, const Tensor& cells_in, int64_t frames,
                        int64_t grid) {
    const Tensor f = features_in.contiguous(), d = depth_in.contiguous(),
                 cells = cells_in.contiguous();
    TORCH_CHECK(f.scalar_type() == torch::kFloat32 && d.scalar_type() == torch::kFloat32,
                "splat: float features and depth");
    const int64_t cams = f.size(0), P = f.size(1), C = f.size(2), D = d.size(2);
    const int64_t per_frame = cams / frames, cells_per_frame = grid * grid;
    Tensor pooled = torch::zeros({frames * cells_per_frame, C}, f.options());
    const float *pf = f.data_ptr<float>(), *pd = d.data_ptr<float>();
    const int64_t* pc = cells.data_ptr<int64_t>();
    float* out = pooled.data_ptr<float>();
    // Frames in parallel: a frame's cameras write only to its own grid.
    at::parallel_for(0, frames, 1, [&](int64_t f0, int64_t f1) {
      for (int64_t cam = f0 * per_frame; cam < f1 * per_frame; ++cam)
        for (int64_t p = 0; p < P; ++p) {
          const float* feat = pf + (cam * P + p) * C;
          const float* prob = pd + (cam * P + p) * D;
          const int64_t* cell = pc + (cam * P + p) * D;
          for (int64_t k = 0; k < D; ++k) {
            if (cell[k] < 0) continue;
            float* row = out + cell[k] * C;
            const float w = prob[k];
            for (int64_t c = 0; c < C; ++c) row[c] += w * feat[c];
          }
        }
    });
    ctx->save_for_backward({f, d, cells});
    return pooled;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &f = saved[0], &d = saved[1], &cells = saved[2];
    const Tensor g = grads[0].contiguous();
    const int64_t cams = f.size(0), P = f.size(1), C = f.size(2), D = d.size(2);
    Tensor df = torch::zeros_like(f), dd = torch::empty_like(d);
    const float *pf = f.data_ptr<float>(), *pd = d.data_ptr<float>(), *pg = g.data_ptr<float>();
    const int64_t* pc = cells.data_ptr<int64_t>();
    float *pdf = df.data_ptr<float>(), *pdd = dd.data_ptr<float>();
    // d feature(p) = sum_d depth(p, d) g[cell(p, d)]; d depth(p, d) = g[cell] . feature(p).
    at::parallel_for(0, cams * P, 64, [&](int64_t i0, int64_t i1) {
      for (int64_t i = i0; i < i1; ++i) {
        const float* feat = pf + i * C;
        const float* prob = pd + i * D;
        const int64_t* cell = pc + i * D;
        float* gfeat = pdf + i * C;
        float* gprob = pdd + i * D;
        for (int64_t k = 0; k < D; ++k) {
          if (cell[k] < 0) {
            gprob[k] = 0;
            continue;
          }
          const float* row = pg + cell[k] * C;
          const float w = prob[k];
          float dot = 0;
          for (int64_t c = 0; c < C; ++c) {
            dot += row[c] * feat[c];
            gfeat[c] += w * row[c];
          }
          gprob[k] = dot;
        }
      }
    });
    return {df, dd, Tensor(), Tensor(), Tensor()};
  }
};

}  // namespace

Tensor splat(const Tensor& features, const Tensor& depth_probs, const Tensor& cells, int64_t frames,
             int64_t grid) {
  const int64_t cams = features.size(0), C = features.size(1), D = depth_probs.size(1);
  const int64_t P = features.size(2) * features.size(3);
  // (cams, P, channels) rows: views of channels-last maps (the encoder's).
  const auto rows = [&](const Tensor& x, int64_t n) {
    return x.permute({0, 2, 3, 1}).reshape({cams, P, n});
  };
  // Sums in float32 (the inputs are bf16 under autocast, learning/autocast.h).
  const Tensor pooled =
      SplatFn::apply(rows(features.to(torch::kFloat32), C),
                     rows(depth_probs.to(torch::kFloat32), D), rows(cells, D), frames, grid);
  return pooled.view({frames, grid, grid, C}).permute({0, 3, 1, 2});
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

AdaInImpl::AdaInImpl(int latent, int channels_)
    : affine(register_module("affine", nn::Linear(latent, 2 * channels_))), channels(channels_) {}

namespace {

// Instance normalisation with a per-sample, per-channel scale and bias on
// (N, P, C) contiguous memory (the decoder's channels-last maps, P = H W
// pixels), with its backward written out: two passes over the map each way.
// As a graph of tensor ops (var_mean, addcmul) its backward took nine passes
// and 37 % of a tiny training step's backward (bench train).
struct AdaInChannelsLast : torch::autograd::Function<AdaInChannelsLast> {
  static constexpr double kEps = 1e-8;  // MILE's

  static Tensor forward(torch::autograd::AutogradContext* ctx, const Tensor& x_in,
                        const Tensor& scale_in, const Tensor& bias_in) {
    const Tensor x = x_in.contiguous(), scale = scale_in.contiguous(), bias = bias_in.contiguous();
    TORCH_CHECK(x.scalar_type() == torch::kFloat32 && x.dim() == 3, "AdaIN: (N, P, C) float");
    const int64_t N = x.size(0), P = x.size(1), C = x.size(2);
    Tensor y = torch::empty_like(x);
    Tensor mean = torch::empty({N, C}, x.options()), rstd = torch::empty({N, C}, x.options());
    const float *px = x.data_ptr<float>(), *ps = scale.data_ptr<float>(),
                *pb = bias.data_ptr<float>();
    float *py = y.data_ptr<float>(), *pm = mean.data_ptr<float>(), *pr = rstd.data_ptr<float>();
    at::parallel_for(0, N, 1, [&](int64_t n0, int64_t n1) {
      std::vector<double> sum(C), sq(C);
      std::vector<float> a(C), b(C);
      for (int64_t n = n0; n < n1; ++n) {
        const float* xn = px + n * P * C;
        std::fill(sum.begin(), sum.end(), 0.0);
        std::fill(sq.begin(), sq.end(), 0.0);
        for (int64_t p = 0; p < P; ++p)
          for (int64_t c = 0; c < C; ++c) {
            const double v = xn[p * C + c];
            sum[c] += v;
            sq[c] += v * v;
          }
        for (int64_t c = 0; c < C; ++c) {
          const double m = sum[c] / P, var = std::max(0.0, sq[c] / P - m * m);
          const double r = 1.0 / std::sqrt(var + kEps);
          pm[n * C + c] = static_cast<float>(m);
          pr[n * C + c] = static_cast<float>(r);
          a[c] = static_cast<float>(ps[n * C + c] * r);
          b[c] = static_cast<float>(pb[n * C + c] - m * ps[n * C + c] * r);
        }
        float* yn = py + n * P * C;
        for (int64_t p = 0; p < P; ++p)
          for (int64_t c = 0; c < C; ++c) yn[p * C + c] = xn[p * C + c] * a[c] + b[c];
      }
    });
    ctx->save_for_backward({x, scale, mean, rstd});
    return y;
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const Tensor &x = saved[0], &scale = saved[1], &mean = saved[2], &rstd = saved[3];
    const Tensor g = grads[0].contiguous();
    const int64_t N = x.size(0), P = x.size(1), C = x.size(2);
    Tensor dx = torch::empty_like(x);
    Tensor dscale = torch::empty({N, C}, x.options()), dbias = torch::empty({N, C}, x.options());
    const float *px = x.data_ptr<float>(), *pg = g.data_ptr<float>(), *ps = scale.data_ptr<float>(),
                *pm = mean.data_ptr<float>(), *pr = rstd.data_ptr<float>();
    float *pdx = dx.data_ptr<float>(), *pds = dscale.data_ptr<float>(),
          *pdb = dbias.data_ptr<float>();
    at::parallel_for(0, N, 1, [&](int64_t n0, int64_t n1) {
      std::vector<double> sg(C), sgx(C);
      std::vector<float> m(C), r(C), k0(C), k1(C), a(C);
      for (int64_t n = n0; n < n1; ++n) {
        const float *xn = px + n * P * C, *gn = pg + n * P * C;
        for (int64_t c = 0; c < C; ++c) {
          m[c] = pm[n * C + c];
          r[c] = pr[n * C + c];
        }
        std::fill(sg.begin(), sg.end(), 0.0);
        std::fill(sgx.begin(), sgx.end(), 0.0);
        for (int64_t p = 0; p < P; ++p)
          for (int64_t c = 0; c < C; ++c) {
            const float gv = gn[p * C + c], xh = (xn[p * C + c] - m[c]) * r[c];
            sg[c] += gv;
            sgx[c] += static_cast<double>(gv) * xh;
          }
        // y = s xh + b: ds = sum g xh, db = sum g, and with g' = s g,
        // dx = r (g' - mean(g') - xh mean(g' xh)).
        for (int64_t c = 0; c < C; ++c) {
          const double s = ps[n * C + c];
          pds[n * C + c] = static_cast<float>(sgx[c]);
          pdb[n * C + c] = static_cast<float>(sg[c]);
          a[c] = static_cast<float>(s * r[c]);
          k0[c] = static_cast<float>(sg[c] / P);
          k1[c] = static_cast<float>(sgx[c] / P);
        }
        float* dn = pdx + n * P * C;
        for (int64_t p = 0; p < P; ++p)
          for (int64_t c = 0; c < C; ++c) {
            const float xh = (xn[p * C + c] - m[c]) * r[c];
            dn[p * C + c] = a[c] * (gn[p * C + c] - k0[c] - xh * k1[c]);
          }
      }
    });
    return {dx, dscale, dbias};
  }
};

}  // namespace

Tensor AdaInImpl::forward(const Tensor& in, const Tensor& latent) {
  // scale (x - mean) / std + bias per sample and channel. Channels-last maps
  // (the decoder's) go to the kernel above on their (N, H W, C) view; NCHW
  // ones (batch-1 inference) to tensor ops.
  // Statistics in float32: under bf16 autocast (learning/autocast.h) the
  // convolution before it gives bf16, and the casts keep channels-last.
  const int64_t N = in.size(0), C = in.size(1), H = in.size(2), W = in.size(3);
  const Tensor x = in.to(torch::kFloat32);
  const Tensor style = affine(latent).view({N, 2, channels}).to(torch::kFloat32);
  if (x.is_contiguous(torch::MemoryFormat::ChannelsLast) && C > 1) {
    const Tensor y = AdaInChannelsLast::apply(x.permute({0, 2, 3, 1}).view({N, H * W, C}),
                                              style.select(1, 0), style.select(1, 1));
    return y.view({N, H, W, C}).permute({0, 3, 1, 2});
  }
  const auto [var, mean] = torch::var_mean(x, {-2, -1}, /*unbiased=*/false, /*keepdim=*/true);
  const Tensor a = style.select(1, 0).view({N, C, 1, 1}) * torch::rsqrt(var + 1e-8);
  return torch::addcmul(style.select(1, 1).view({N, C, 1, 1}) - mean * a, x, a);
}

ConvAdaInImpl::ConvAdaInImpl(int in, int out, int latent)
    : conv(register_module("conv", dt::mile::conv(in, out, 3, 1, 1))),
      norm(register_module("norm", AdaIn(latent, out))) {}

Tensor ConvAdaInImpl::forward(const Tensor& x, const Tensor& latent) {
  return norm(F::leaky_relu(conv(x), F::LeakyReLUFuncOptions().inplace(true)), latent);
}

StyleDecoderImpl::StyleDecoderImpl(int latent, const std::vector<int>& widths, int rows, int cols,
                                   const std::vector<int>& head_channels) {
  const int w0 = widths.at(0);
  constant = register_parameter("constant", torch::randn({w0, rows, cols}));
  first_norm = register_module("first_norm", AdaIn(latent, w0));
  first_conv = register_module("first_conv", ConvAdaIn(w0, w0, latent));
  for (size_t i = 1; i < widths.size(); ++i) {
    const std::string n = "block" + std::to_string(i);
    blocks.emplace_back(register_module(n + "_conv1", ConvAdaIn(widths[i - 1], widths[i], latent)),
                        register_module(n + "_conv2", ConvAdaIn(widths[i], widths[i], latent)));
  }
  int outputs = 0;
  for (int c : head_channels) outputs += c;
  head = register_module("head", conv(widths.back(), outputs, 1, 1, 0, true));
  split = std::vector<int64_t>(head_channels.begin(), head_channels.end());
}

std::vector<Tensor> StyleDecoderImpl::forward(const Tensor& latent) {
  // Channels-last: oneDNN's convolutions with few channels are many times faster so.
  Tensor x = constant.unsqueeze(0)
                 .expand({latent.size(0), -1, -1, -1})
                 .contiguous(torch::MemoryFormat::ChannelsLast);
  x = first_conv(first_norm(x, latent), latent);
  for (auto& [a, b] : blocks) {
    x = F::interpolate(x, F::InterpolateFuncOptions()
                              .scale_factor(std::vector<double>{2.0, 2.0})
                              .mode(torch::kBilinear)
                              .align_corners(false));
    x = b(a(x, latent), latent);
  }
  // The 1x1 heads as one matrix product over channels-last pixels (oneDNN's
  // 1x1 convolutions with a handful of channels are slow), split along the
  // contiguous last axis: each head is a channels-last view, whose pixels
  // the losses read as (pixels, channels) rows. Split along the (N, C, H, W)
  // view's channels, or as one product per head, the head with the losses
  // took 3x and 2x as long forward and backward (48 x 8 x 96 x 96, 1 thread).
  const Tensor w = head->weight.view({head->weight.size(0), head->weight.size(1)});
  const Tensor y = torch::linear(x.permute({0, 2, 3, 1}), w, head->bias);
  std::vector<Tensor> out;
  for (const Tensor& part : y.split_with_sizes(split, -1))
    out.push_back(part.permute({0, 3, 1, 2}));
  return out;
}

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

int64_t parameterCount(const nn::Module& m) {
  int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

}  // namespace dt::mile
