// MILE's modules alone: Lift-Splat geometry against world/bev.h and the built-in
// rigs, the splat kernel against the outer product it replaces, the style
// decoder learning spatial labels, and AdaIN's kernel against tensor ops.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "tests/learning/mile_support.h"
#include "world/bev.h"
#include "world/rig.h"

using namespace dt;
using namespace dt::mile;
using dt::test::rigGeometry;
using dt::test::toTensor;

namespace {

CameraSpec camera(double x, double y, double z, double yaw, int size, double hfov = 90) {
  CameraSpec c;
  c.x = x;
  c.y = y;
  c.z = z;
  c.yaw_deg = yaw;
  c.hfov_deg = hfov;
  c.sensor_width = c.width = c.sensor_height = c.height = size;
  return c;
}

struct Cell {
  int row, col;
  float value;
};

// One feature (channel 0, value 1) at feature cell (i, j) of camera `which`,
// with all its depth mass in bin k: the BEV cells that receive it.
std::vector<Cell> landing(const MileConfig& c, const std::vector<CameraSpec>& cams, int which,
                          int i, int j, int k) {
  std::vector<Tensor> K, E;
  for (const auto& cam : cams) {
    K.push_back(toTensor(cam.intrinsics()));
    E.push_back(toTensor(cam.extrinsics()));
  }
  const int64_t n = cams.size(), H = cams[0].height, W = cams[0].width;
  const int64_t Hf = H / 8, Wf = W / 8, G = c.bev.featureSize();
  Tensor feat = torch::zeros({n, 2, Hf, Wf}), depth = torch::zeros({n, c.depth.bins, Hf, Wf});
  feat[which][0][i][j] = 1;
  depth[which][k][i][j] = 1;
  const Tensor cells = frustumCells(c, torch::stack(K), torch::stack(E), n, H, W, Hf, Wf);
  const Tensor bev = splat(feat, depth, cells, 1, G);
  EXPECT_EQ(bev.sizes().vec(), (std::vector<int64_t>{1, 2, G, G}));
  EXPECT_EQ(bev[0][1].abs().sum().item<float>(), 0.0f);  // channel 1 was empty
  std::vector<Cell> out;
  const Tensor nz = torch::nonzero(bev[0][0]);
  for (int64_t r = 0; r < nz.size(0); ++r) {
    const int row = nz[r][0].item<int>(), col = nz[r][1].item<int>();
    out.push_back({row, col, bev[0][0][row][col].item<float>()});
  }
  return out;
}

// The feature cell world/bev.h puts an ego point in.
Cell expected(const MileConfig& c, double x, double y) {
  const BevPoint p = egoToBev({x, y});
  const int ds = c.bev.feature_downsample;
  return {static_cast<int>(std::floor((p.row + 0.5) / ds)),
          static_cast<int>(std::floor((p.col + 0.5) / ds)), 1};
}

void expectLanding(const std::vector<Cell>& got, const Cell& want, const char* what) {
  ASSERT_EQ(got.size(), 1u) << what;
  EXPECT_EQ(got[0].row, want.row) << what;
  EXPECT_EQ(got[0].col, want.col) << what;
  EXPECT_FLOAT_EQ(got[0].value, 1.0f) << what;
}

}  // namespace

// 72 x 72 pinhole cameras, 90 deg: f = 36 px and the principal point (36, 36)
// is the centre of feature cell (4, 4) at stride 8. Bin k is k + 1 metres away.
TEST(MileLift, FeatureLandsWhereTheCameraModelPutsIt) {
  const MileConfig c = loadMileConfig("full");
  ASSERT_EQ(c.bev.featureSize(), 48);
  const CameraSpec front = camera(0, 0, 1.5, 0, 72), left = camera(0, 0.5, 1.5, 90, 72);
  const CameraSpec back = camera(-1, 0, 1.5, 180, 72);
  // On the optical axis, 10 m ahead: ego (10, 0), label pixel (110, 96), cell (27, 24).
  expectLanding(landing(c, {front}, 0, 4, 4, 9), {27, 24, 1}, "front, on axis");
  expectLanding(landing(c, {front}, 0, 4, 4, 9), expected(c, 10, 0), "front, on axis");
  // Feature column 8 is 32 px right of the centre: 10 m ahead, 8.9 m to the right.
  expectLanding(landing(c, {front}, 0, 4, 8, 9), expected(c, 10, -10 * 32.0 / 36), "front, right");
  // Feature row 8 is below the centre: 8.9 m lower, in the same BEV cell (depth is along the axis).
  expectLanding(landing(c, {front}, 0, 8, 4, 9), expected(c, 10, 0), "front, below");
  // Looking left from y = 0.5: 10 m away is ego (0, 10.5).
  expectLanding(landing(c, {left}, 0, 4, 4, 9), expected(c, 0, 10.5), "left camera");
  // Looking back from x = -1: 3 m away is ego (-4, 0), 20 pixels below the ego.
  expectLanding(landing(c, {back}, 0, 4, 4, 2), expected(c, -4, 0), "back camera");
  // 37 m ahead is off the 32 m the grid sees forwards.
  EXPECT_TRUE(landing(c, {front}, 0, 4, 4, 36).empty());
  // Several cameras pool into one grid: camera 1 of a front + left pair.
  expectLanding(landing(c, {front, left}, 1, 4, 4, 9), expected(c, 0, 10.5), "pair, left");
}

// The built-in rigs at a model resolution: a point projected into a camera
// with its intrinsics and extrinsics is lifted back to within a cell of it.
TEST(MileLift, RigProjectionsRoundTrip) {
  const MileConfig c = loadMileConfig("tiny", {"image.height=112", "image.width=240"});
  for (const std::string rig : {"front", "surround6"}) {
    const auto [K, E] = rigGeometry(c, rig);
    const int64_t n = K.size(0), Hf = c.image.height / 8, Wf = c.image.width / 8;
    const Tensor cells = frustumCells(c, K, E, n, c.image.height, c.image.width, Hf, Wf);
    for (int64_t cam = 0; cam < n; ++cam) {
      // Along the camera's heading and to its left, half a metre below it:
      // 12 m ahead, or 4 m when it looks back (the grid sees 6.4 m behind).
      const auto& spec = loadRig(rig).cameras[cam];
      const double yaw = spec.yaw_deg * M_PI / 180;
      const double ahead = std::cos(yaw) < -0.1 ? 4 : 12, left = ahead / 6;
      const double px = spec.x + ahead * std::cos(yaw) - left * std::sin(yaw);
      const double py = spec.y + ahead * std::sin(yaw) + left * std::cos(yaw);
      const Tensor ego = torch::tensor({px, py, spec.z - 0.5, 1.0}, torch::kDouble);
      const Tensor p_cam = torch::inverse(E[cam].to(torch::kDouble)).matmul(ego).slice(0, 0, 3);
      const Tensor uvw = K[cam].to(torch::kDouble).matmul(p_cam);
      const double depth = uvw[2].item<double>();
      const double u = uvw[0].item<double>() / depth, v = uvw[1].item<double>() / depth;
      ASSERT_GT(depth, 0) << rig << " " << cam;
      ASSERT_TRUE(u >= 0 && u < c.image.width && v >= 0 && v < c.image.height)
          << rig << " " << cam << ": (" << u << ", " << v << ")";
      const int64_t i = static_cast<int64_t>(v / 8), j = static_cast<int64_t>(u / 8);
      const int64_t k = std::lround(depth - c.depth.min);
      const int64_t cell = cells[cam][k][i][j].item<int64_t>();
      const int G = c.bev.featureSize();
      const Cell want = expected(c, px, py);
      ASSERT_GE(cell, 0) << rig << " " << cam;
      EXPECT_LE(std::abs(cell / G - want.row), 1) << rig << " " << cam;
      EXPECT_LE(std::abs(cell % G - want.col), 1) << rig << " " << cam;
    }
  }
}

// The decoder alone carries spatial structure from its constant to the
// output: two latents, each with its own half-plane label, are learnt within
// a few hundred steps (a check made while finding why tiny's BEV predictions
// were one class: the cause was the top-k loss, docs/training.md).
TEST(MileDecoder, LearnsSpatialLabelsFromTheLatent) {
  torch::manual_seed(3);
  const int latent = 16;
  StyleDecoder dec(latent, std::vector<int>{16, 16, 16, 8, 8}, 3, 3, std::vector<int>{3});
  const Tensor z = torch::randn({2, latent});
  const int64_t S = 48;
  const Tensor row = torch::arange(S).view({S, 1}).expand({S, S});
  const Tensor col = torch::arange(S).view({1, S}).expand({S, S});
  // sample 0: class 1 in the top half; sample 1: class 2 in the left half.
  const Tensor target =
      torch::stack({torch::where(row < S / 2, 1, 0), torch::where(col < S / 2, 2, 0)});
  torch::optim::Adam opt(dec->parameters(), torch::optim::AdamOptions(3e-3));
  double accuracy = 0;
  for (int step = 0; step < 300; ++step) {
    const Tensor logits = dec->forward(z)[0];
    ASSERT_EQ(logits.size(-1), S);
    const Tensor loss = torch::nn::functional::cross_entropy(logits, target);
    opt.zero_grad();
    loss.backward();
    opt.step();
    accuracy = logits.argmax(1).eq(target).to(torch::kFloat).mean().item<double>();
  }
  EXPECT_GT(accuracy, 0.95);
}

// AdaIN runs a kernel with its own backward on channels-last input and tensor
// ops on NCHW input: the same values and gradients (input and style) either
// way, and the output keeps the input's memory format.
TEST(MileDecoder, AdaInIsTheSameInBothMemoryFormats) {
  torch::manual_seed(4);
  AdaIn norm(12, 5);
  const Tensor latent = torch::randn({3, 12});
  const Tensor x = torch::randn({3, 5, 7, 9}) * 3 + 1;
  const auto run = [&](torch::MemoryFormat f) {
    const Tensor xi = x.contiguous(f).detach().requires_grad_(true);
    const Tensor y = norm(xi, latent);
    EXPECT_TRUE(y.is_contiguous(f));
    norm->zero_grad();
    (y * torch::linspace(-1, 1, y.numel()).view_as(y)).sum().backward();
    return std::make_tuple(y.detach().contiguous(), xi.grad().contiguous(),
                           norm->affine->weight.grad().clone(), norm->affine->bias.grad().clone());
  };
  // NCHW runs on tensor ops (autograd's backward), channels-last on the kernel.
  const auto [y_nchw, g_nchw, w_nchw, b_nchw] = run(torch::MemoryFormat::Contiguous);
  const auto [y_nhwc, g_nhwc, w_nhwc, b_nhwc] = run(torch::MemoryFormat::ChannelsLast);
  EXPECT_TRUE(torch::allclose(y_nchw, y_nhwc, 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(g_nchw, g_nhwc, 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(w_nchw, w_nhwc, 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(b_nchw, b_nhwc, 1e-4, 1e-5));
  EXPECT_GT(g_nchw.abs().sum().item<double>(), 0.1);
  EXPECT_GT(w_nchw.abs().sum().item<double>(), 0.1);
  // Per sample and channel, the output's mean and std are the style's bias and scale.
  const Tensor style = norm->affine(latent).view({3, 2, 5});
  const auto [var, mean] = torch::var_mean(y_nchw, {2, 3}, false);
  EXPECT_TRUE(torch::allclose(mean, style.select(1, 1), 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(var.sqrt(), style.select(1, 0).abs(), 1e-3, 1e-3));
}

// The splat kernel (its own backward) against the outer product and
// index_add it replaces: values and gradients, for two frames of two cameras
// with cells outside the grid, channels-last and NCHW input.
TEST(MileLift, SplatKernelMatchesTheOuterProduct) {
  torch::manual_seed(5);
  const int64_t frames = 2, n = 2, cams = frames * n, C = 3, D = 4, H = 5, W = 6, G = 7;
  const Tensor feat = torch::randn({cams, C, H, W});
  const Tensor depth = torch::rand({cams, D, H, W});
  // Each point's cell in its own frame's grid, a third of them outside (-1).
  const Tensor frame = torch::div(torch::arange(cams), n, "floor").view({cams, 1, 1, 1});
  Tensor cells = frame * (G * G) + torch::randint(0, G * G, {cams, D, H, W});
  cells = torch::where(torch::rand({cams, D, H, W}) < 0.33, torch::full_like(cells, -1), cells);
  const Tensor weights = torch::randn({frames, C, G, G});
  // The reference: every point's C features times its depth, summed per cell.
  const auto reference = [&](const Tensor& f, const Tensor& d) {
    const Tensor lifted = (d.unsqueeze(-1) * f.permute({0, 2, 3, 1}).unsqueeze(1)).reshape({-1, C});
    const Tensor flat = torch::where(cells >= 0, cells, torch::full_like(cells, frames * G * G));
    const Tensor pooled =
        torch::zeros({frames * G * G + 1, C}).index_add(0, flat.reshape(-1), lifted);
    return pooled.slice(0, 0, frames * G * G).view({frames, G, G, C}).permute({0, 3, 1, 2});
  };
  for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
    const auto grads = [&](bool kernel) {
      const Tensor f = feat.detach().contiguous(format).requires_grad_(true);
      const Tensor d = depth.detach().contiguous(format).requires_grad_(true);
      const Tensor bev = kernel ? splat(f, d, cells, frames, G) : reference(f, d);
      (bev * weights).sum().backward();
      return std::make_tuple(bev.detach().contiguous(), f.grad().contiguous(),
                             d.grad().contiguous());
    };
    const auto [bev_k, f_k, d_k] = grads(true);
    const auto [bev_r, f_r, d_r] = grads(false);
    EXPECT_EQ(bev_k.sizes().vec(), (std::vector<int64_t>{frames, C, G, G}));
    EXPECT_TRUE(torch::allclose(bev_k, bev_r, 1e-5, 1e-5));
    EXPECT_TRUE(torch::allclose(f_k, f_r, 1e-4, 1e-5));
    EXPECT_TRUE(torch::allclose(d_k, d_r, 1e-4, 1e-5));
    EXPECT_GT(bev_r.abs().sum().item<double>(), 1.0);
    // Points outside the grid get no depth gradient.
    const Tensor outside = (cells < 0).to(torch::kFloat);
    EXPECT_EQ((d_k * outside).abs().sum().item<double>(), 0.0);
  }
}
