#include "learning/model/decoder.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "learning/model/backbone.h"

namespace dt::mile {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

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
    : conv(register_module("conv", convLayer(in, out, 3, 1, 1))),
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
  head = register_module("head", convLayer(widths.back(), outputs, 1, 1, 0, true));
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

}  // namespace dt::mile
