#include "learning/losses.h"

#include <algorithm>
#include <cmath>

#include "world/bev.h"

namespace dt::mile {

namespace F = torch::nn::functional;

const LossTerm* Losses::find(const std::string& name) const {
  for (const auto& t : terms)
    if (t.name == name) return &t;
  return nullptr;
}

Tensor bevClassFromBits(const Tensor& bits) {
  const Tensor b = bits.to(torch::kLong);
  Tensor cls = torch::zeros_like(b);
  for (int k = 1; k < 8; ++k)
    cls = torch::where(torch::bitwise_and(torch::bitwise_right_shift(b, k), 1).to(torch::kBool), k,
                       cls);
  return cls;
}

Tensor downsampleBev(const Tensor& bev, int f) {
  if (f == 1) return bev;
  const Tensor flat = bev.to(torch::kFloat).flatten(0, bev.dim() - 3).unsqueeze(1);
  const Tensor p = F::max_pool2d(flat, F::MaxPool2dFuncOptions(f)).squeeze(1);
  std::vector<int64_t> shape(bev.sizes().begin(), bev.sizes().end() - 2);
  shape.push_back(p.size(-2));
  shape.push_back(p.size(-1));
  return p.reshape(shape).to(torch::kLong);
}

Targets downsampleTargets(const Targets& t, int f) {
  if (f == 1) return t;
  const auto pool = [f](const Tensor& x, bool max) {
    // (B, T, [C,] S, S) -> (B, T, [C,] S / f, S / f)
    const Tensor flat = x.flatten(0, x.dim() - 3);
    const Tensor p = max ? F::max_pool2d(flat, F::MaxPool2dFuncOptions(f))
                         : F::avg_pool2d(flat, F::AvgPool2dFuncOptions(f));
    std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end() - 2);
    shape.push_back(p.size(-2));
    shape.push_back(p.size(-1));
    return p.reshape(shape);
  };
  Targets d = t;
  d.bev = downsampleBev(t.bev, f);
  d.centre = pool(t.centre, true);
  d.instance_mask = pool(t.instance_mask, true);
  const Tensor share = pool(t.instance_mask, false);
  const Tensor mean = pool(t.offset * t.instance_mask, false) / share.clamp_min(1e-6);
  d.offset = torch::where(share > 0, mean / f, torch::zeros_like(mean));
  return d;
}

Tensor actionLoss(const Tensor& pred, const Tensor& target) {
  return (pred - target).abs().sum(-1).mean();
}

Tensor actionLoss(const Tensor& pred, const Tensor& target, const Tensor& frame_weight) {
  const Tensor w = frame_weight.to(pred.options());
  return ((pred - target).abs().sum(-1) * w).sum() / w.sum().clamp_min(1e-12);
}

namespace {

// The obstacle pixels of the corridor ahead (kObstacleAheadFrom to
// kObstacleAheadTo, kObstacleHalfWidth either side): (B, T, rows, cols) bool,
// row 0 farthest; `row1` the label row past the corridor's nearest.
Tensor corridorObstacles(const MileConfig& c, const Tensor& bev, const char* who, long* row1_out) {
  TORCH_CHECK(bev.dim() == 4 && bev.size(-1) == c.bev.size && bev.size(-2) == c.bev.size, who,
              ": labels of ", c.bev.size, " x ", c.bev.size, " pixels are needed, got ",
              bev.sizes());
  // Pixel centres at integers: rows whose centre lies in the corridor.
  const double res = c.bev.resolution;
  const long row0 = std::lround(std::ceil(c.bev.ego_row - kObstacleAheadTo / res)),
             row1 = std::lround(std::floor(c.bev.ego_row - kObstacleAheadFrom / res)) + 1,
             col0 = std::lround(std::ceil(c.bev.ego_col - kObstacleHalfWidth / res)),
             col1 = std::lround(std::floor(c.bev.ego_col + kObstacleHalfWidth / res)) + 1;
  TORCH_CHECK(row0 >= 0 && row1 <= c.bev.size && col0 >= 0 && col1 <= c.bev.size, who,
              ": the corridor (", kObstacleAheadTo, " m ahead, ", kObstacleHalfWidth,
              " m either side) leaves the BEV grid");
  if (row1_out) *row1_out = row1;
  const Tensor box = bev.slice(2, row0, row1).slice(3, col0, col1);
  return (box == static_cast<int64_t>(kBevVehicle)) | (box == static_cast<int64_t>(kBevPedestrian));
}

}  // namespace

Tensor obstacleAheadFrames(const MileConfig& c, const Tensor& bev) {
  return corridorObstacles(c, bev, "obstacleAheadFrames", nullptr)
      .flatten(2)
      .any(-1)
      .to(torch::kFloat32);
}

Tensor obstacleAheadGap(const MileConfig& c, const Tensor& bev) {
  long row1 = 0;
  const Tensor hit = corridorObstacles(c, bev, "obstacleAheadGap", &row1).any(-1);  // (B, T, rows)
  const int64_t rows = hit.size(-1);
  // Each row's distance ahead of the ego's centre; the nearest row hit.
  const Tensor row = torch::arange(row1 - rows, row1, bev.options().dtype(torch::kFloat32));
  const Tensor ahead = (c.bev.ego_row - row) * c.bev.resolution;  // (rows,)
  const Tensor far = torch::full_like(ahead, kObstacleAheadTo);
  const Tensor d = torch::where(hit, ahead.expand_as(hit), far.expand_as(hit)).amin(-1);
  return (d / kObstacleAheadTo).clamp(0, 1);
}

Tensor topKCrossEntropy(const Tensor& logits, const Tensor& target,
                        const std::vector<double>& class_weights, double top_k) {
  const int64_t M = logits.size(0), K = logits.size(1), pixels = logits.size(2) * logits.size(3);
  // Pixels as rows of K logits: a view of the decoder's channels-last heads,
  // where cross_entropy's log-softmax and NLL run along contiguous rows.
  const Tensor rows = logits.permute({0, 2, 3, 1}).reshape({-1, K});
  const Tensor w = torch::tensor(std::vector<float>(class_weights.begin(), class_weights.end()),
                                 logits.options());
  // Per pixel: w[target] x -log p(target).
  const Tensor nll = F::cross_entropy(
      rows, target.reshape({-1}), F::CrossEntropyFuncOptions().weight(w).reduction(torch::kNone));
  const int64_t k = std::max<int64_t>(1, static_cast<int64_t>(top_k * pixels));
  if (k >= pixels) return nll.mean();
  return std::get<0>(nll.view({M, pixels}).topk(k, 1)).mean();
}

Tensor centreLoss(const Tensor& pred, const Tensor& target) {
  return (pred - target).pow(2).sum(-3).mean();
}

Tensor offsetLoss(const Tensor& pred, const Tensor& target, const Tensor& mask) {
  const Tensor m = mask.to(pred.dtype());
  const Tensor n = m.sum();
  const Tensor err = ((pred - target).abs().sum(-3, true) * m).sum();
  return torch::where(n > 0, err / n.clamp_min(1), err * 0);
}

Tensor gaussianKl(const Gaussian& q, const Gaussian& p) {
  return torch::log(p.sigma / q.sigma) +
         (q.sigma.pow(2) + (q.mu - p.mu).pow(2)) / (2 * p.sigma.pow(2)) - 0.5;
}

Tensor balancedKl(const Gaussian& q, const Gaussian& p, double alpha) {
  const Gaussian q_stop{q.mu.detach(), q.sigma.detach()}, p_stop{p.mu.detach(), p.sigma.detach()};
  const Tensor kl = alpha * gaussianKl(q_stop, p) + (1 - alpha) * gaussianKl(q, p_stop);
  return kl.sum(-1).mean();
}

Tensor imageLoss(const Tensor& pred, const Tensor& target) { return (pred - target).abs().mean(); }

Tensor depthLoss(const Tensor& logits, const Tensor& depth, double min, double step) {
  const int64_t M = logits.size(0), D = logits.size(1), Hf = logits.size(2), Wf = logits.size(3);
  const int64_t H = depth.size(1), W = depth.size(2), cells = Hf * Wf;
  TORCH_CHECK(depth.size(0) == M, "depthLoss: ", M, " logit maps, ", depth.size(0), " depth maps");
  const auto opts = torch::TensorOptions().dtype(torch::kLong).device(depth.device());
  // The feature cell of every pixel, (H, W), and the bin of every pixel, (M, H, W).
  const Tensor rows = torch::div(torch::arange(H, opts) * Hf, H, "floor");
  const Tensor cols = torch::div(torch::arange(W, opts) * Wf, W, "floor");
  const Tensor cell = (rows.view({H, 1}) * Wf + cols.view({1, W})).expand({M, H, W});
  const Tensor m = torch::arange(M, opts).view({M, 1, 1}).expand({M, H, W});
  const Tensor d = depth.detach().to(torch::kFloat32);
  const Tensor bin = torch::round((d - min) / step).to(torch::kLong);
  const Tensor in_bin = d.gt(0) & bin.ge(0) & bin.lt(D);
  const Tensor where = (m * cells + cell).flatten();
  // Pixels per cell, and per cell and bin.
  const auto fopts = d.options();
  const Tensor pixels =
      torch::zeros({M * cells}, fopts).index_add_(0, where, torch::ones({M * H * W}, fopts));
  const Tensor counts =
      torch::zeros({M * cells * D}, fopts)
          .index_add_(0, where * D + bin.flatten().clamp(0, D - 1), in_bin.flatten().to(fopts))
          .view({M * cells, D});
  const Tensor total = counts.sum(1);
  const Tensor valid = (total.ge(0.25 * pixels) & total.gt(0)).to(fopts);
  const Tensor p = counts / total.clamp_min(1).unsqueeze(1);
  const Tensor log_q = torch::log_softmax(
      logits.to(torch::kFloat32).permute({0, 2, 3, 1}).reshape({M * cells, D}), 1);
  const Tensor kl = (torch::xlogy(p, p) - p * log_q).sum(1);
  return (kl * valid).sum() / valid.sum().clamp_min(1);
}

Tensor cameraSegmentationLoss(const Tensor& logits, const Tensor& classes,
                              const std::vector<double>& class_weights) {
  TORCH_CHECK(logits.dim() == 4 && classes.dim() == 3 && logits.size(0) == classes.size(0),
              "cameraSegmentationLoss: logits (M, K, Hf, Wf) and classes (M, H, W)");
  TORCH_CHECK(static_cast<int64_t>(class_weights.size()) == logits.size(1),
              "cameraSegmentationLoss: ", class_weights.size(), " class weights for ",
              logits.size(1), " classes");
  namespace F = torch::nn::functional;
  const Tensor up =
      F::interpolate(logits, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{classes.size(1), classes.size(2)})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
  const Tensor w = torch::tensor(class_weights, torch::kDouble).to(logits.options());
  return F::cross_entropy(up, classes, F::CrossEntropyFuncOptions().weight(w));
}

namespace {

// The losses in float32 whatever the forward pass ran in (bf16 autocast,
// learning/autocast.h): the casts are no-ops in float32 and carry gradients.
MileOutput asFloat32(const MileOutput& o) {
  const auto f = [](const Tensor& t) { return t.defined() ? t.to(torch::kFloat32) : t; };
  MileOutput r = o;
  r.action = f(o.action);
  r.bev.logits = f(o.bev.logits);
  r.bev.centre = f(o.bev.centre);
  r.bev.offset = f(o.bev.offset);
  r.image = f(o.image);
  r.depth = f(o.depth);
  r.lifted = f(o.lifted);
  r.camera = f(o.camera);
  r.obstacle_logit = f(o.obstacle_logit);
  r.gap = f(o.gap);
  r.prior = {f(o.prior.mu), f(o.prior.sigma)};
  r.post = {f(o.post.mu), f(o.post.sigma)};
  return r;
}

}  // namespace

Losses mileLosses(const MileConfig& c, const MileOutput& output, const Targets& targets) {
  const MileOutput out = asFloat32(output);
  Losses L;
  if (c.loss.action_obstacle_weight == 1) {
    L.terms.push_back({"action", c.loss.action, actionLoss(out.action, targets.action)});
  } else {
    const Tensor ahead = obstacleAheadFrames(c, targets.bev);
    L.obstacle_frames = ahead.mean();
    L.terms.push_back(
        {"action", c.loss.action,
         actionLoss(out.action, targets.action, 1 + (c.loss.action_obstacle_weight - 1) * ahead)});
  }
  if (out.bev.logits.defined()) {
    const int factor = static_cast<int>(targets.bev.size(-1) / out.bev.logits.size(-1));
    const Targets t = downsampleTargets(targets, factor);
    L.terms.push_back({"bev_segmentation", c.loss.segmentation,
                       topKCrossEntropy(out.bev.logits.flatten(0, 1), t.bev.flatten(0, 1),
                                        c.loss.class_weights, c.loss.top_k)});
    L.terms.push_back(
        {"bev_centre", c.loss.instance * c.loss.centre, centreLoss(out.bev.centre, t.centre)});
    L.terms.push_back({"bev_offset", c.loss.instance * c.loss.offset,
                       offsetLoss(out.bev.offset, t.offset, t.instance_mask)});
  }
  if (out.prior.mu.defined() && !c.ablation.no_kl)
    L.terms.push_back({"kl", c.loss.kl, balancedKl(out.post, out.prior, c.loss.kl_balancing)});
  if (out.image.defined())
    L.terms.push_back({"image", c.loss.image, imageLoss(out.image, targets.image)});
  if (c.supervisesDepth()) {
    TORCH_CHECK(out.depth.defined() && targets.depth.defined(),
                "loss.depth > 0: the model's depth logits and the cameras' depth are needed");
    L.terms.push_back({"depth", c.loss.depth,
                       depthLoss(out.depth.flatten(0, 2), targets.depth.flatten(0, 2), c.depth.min,
                                 c.depth.step())});
  }
  if (c.supervisesLifted()) {
    TORCH_CHECK(out.lifted.defined(), "loss.lifted > 0: the model's lifted-grid logits are needed");
    const Tensor bev =
        downsampleBev(targets.bev, static_cast<int>(targets.bev.size(-1) / out.lifted.size(-1)));
    L.terms.push_back({"bev_lifted", c.loss.lifted,
                       topKCrossEntropy(out.lifted.flatten(0, 1), bev.flatten(0, 1),
                                        c.loss.class_weights, c.loss.top_k)});
  }
  if (c.supervisesCamera()) {
    TORCH_CHECK(out.camera.defined() && targets.semantic.defined(),
                "loss.camera_segmentation > 0: the model's camera logits and the cameras' "
                "semantic images are needed");
    L.terms.push_back(
        {"camera_segmentation", c.loss.camera_segmentation,
         cameraSegmentationLoss(out.camera.flatten(0, 2), targets.semantic.flatten(0, 2),
                                c.loss.camera_class_weights)});
  }
  if (c.supervisesGap()) {
    TORCH_CHECK(out.gap.defined() && out.obstacle_logit.defined(),
                "loss.obstacle_gap > 0: the model's gap head is needed");
    // Classified, then regressed where there is one: an L1 over every frame
    // would be minimised by "nothing ahead" (the median frame's answer), where
    // the sigmoid saturates and the head stops learning.
    const Tensor ahead = obstacleAheadFrames(c, targets.bev);
    L.terms.push_back({"obstacle_ahead", c.loss.obstacle_gap,
                       F::binary_cross_entropy_with_logits(out.obstacle_logit, ahead)});
    L.terms.push_back({"obstacle_gap", c.loss.obstacle_gap,
                       ((out.gap - obstacleAheadGap(c, targets.bev)).abs() * ahead).sum() /
                           ahead.sum().clamp_min(1)});
  }
  L.total = torch::zeros({}, out.action.options());
  for (const auto& t : L.terms) L.total = L.total + t.weight * t.value;
  return L;
}

}  // namespace dt::mile
