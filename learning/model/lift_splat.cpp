#include "learning/model/lift_splat.h"

#include <ATen/Parallel.h>

namespace dt::mile {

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

}  // namespace dt::mile
