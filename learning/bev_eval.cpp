#include "learning/bev_eval.h"

#include <algorithm>
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "learning/data/vpq.h"
#include "learning/losses.h"
#include "learning/model/mile_model.h"
#include "learning/perfect_lift.h"
#include "learning/run_model.h"
#include "learning/tensors.h"
#include "world/bev.h"
#include "world/util/input_error.h"

namespace dt {

using mile::Tensor;

namespace {

// One frame's vehicles for VPQ: classes (S, S), centre (1, S, S), offset
// (2, S, S); pixels outside `keep` (S, S bool) are dropped.
InstanceFrame vehicleFrame(const Tensor& cls, const Tensor& centre, const Tensor& offset,
                           const Tensor& keep) {
  InstanceFrame f;
  f.size = static_cast<int>(cls.size(-1));
  const Tensor m = (cls.eq(kBevVehicle) & keep).to(torch::kUInt8).contiguous();
  const Tensor c = centre.reshape({-1}).to(torch::kFloat32).contiguous();
  const Tensor o = offset.reshape({-1}).to(torch::kFloat32).contiguous();
  f.mask.assign(m.data_ptr<uint8_t>(), m.data_ptr<uint8_t>() + m.numel());
  f.centre.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  f.offset.assign(o.data_ptr<float>(), o.data_ptr<float>() + o.numel());
  return f;
}

double iouOf(double inter, double uni) { return uni > 0 ? inter / uni : 0.0; }

// The acceleration of (B, T, 2) actions summed over the frames of a (B, T, 1) mask.
double accelerationOver(const Tensor& actions, const Tensor& mask) {
  return (actions * mask).select(-1, 0).sum().item<double>();
}

// The near range (BevEvalResult::near_m) as a mask per grid size, each made once.
class NearRange {
 public:
  NearRange(const MileConfig& c, double metres) : c_(c), metres_(metres) {}

  // (S, S) bool of a grid of S x S over the label's extent.
  const Tensor& mask(int S) {
    auto it = masks_.find(S);
    if (it == masks_.end()) it = masks_.emplace(S, make(S)).first;
    return it->second;
  }

 private:
  Tensor make(int S) const {
    const auto& g = c_.bev;
    const double px = g.resolution * g.size / S;  // metres per decoded pixel
    const double half = metres_ / 2 / px, row = g.ego_row * S / g.size,
                 col = g.ego_col * S / g.size;
    // Decoded pixel j pools label pixels [j f, (j + 1) f): its centre, in label
    // pixel-centre coordinates over f, is j + 1/2 - 1/(2 f).
    const Tensor i = torch::arange(S, torch::kDouble) + 0.5 - 0.5 * S / g.size;
    const Tensor rows = (i - row).abs() <= half, cols = (i - col).abs() <= half;
    return rows.unsqueeze(1) & cols.unsqueeze(0);
  }

  const MileConfig& c_;
  double metres_;
  std::map<int, Tensor> masks_;
};

// Intersection and union per scored class (bevScoredClasses), summed over
// every cell ([0]) and over the cells of a mask ([1]).
class ClassIou {
 public:
  ClassIou() {
    for (auto* sums : {&inter_, &union_})
      for (std::vector<double>& v : *sums) v.assign(classes_.size(), 0);
  }

  // Class maps of the same shape; `mask` broadcasts against them.
  void add(const Tensor& pred, const Tensor& gt, const Tensor& mask) {
    for (size_t k = 0; k < classes_.size(); ++k) {
      const Tensor p = pred.eq(classes_[k]), g = gt.eq(classes_[k]);
      const Tensor i = p & g, u = p | g;
      inter_[0][k] += i.sum().item<double>();
      union_[0][k] += u.sum().item<double>();
      inter_[1][k] += (i & mask).sum().item<double>();
      union_[1][k] += (u & mask).sum().item<double>();
    }
  }

  // IoU per class over every cell (0) or the mask's (1); 0 for a class never seen.
  std::vector<double> iou(int part) const {
    std::vector<double> r;
    for (size_t k = 0; k < classes_.size(); ++k)
      r.push_back(iouOf(inter_[part][k], union_[part][k]));
    return r;
  }

 private:
  const std::vector<int>& classes_ = bevScoredClasses();
  std::array<std::vector<double>, 2> inter_, union_;
};

// One batch's BEV at the decoder's size S: the labels, the decoded classes of
// the observed frames and the imagined futures.
struct DecodedFrames {
  mile::Targets t;       // (B, T, ...) downsampled to S
  Tensor observed;       // (B, context, S, S)
  mile::Imagination im;  // one future from the last observed step
  Tensor future;         // (B, horizon, S, S)
  int S = 0;
};

// The decoder's IoU over the observed frames (whole grid, near range, and
// with --ceiling the cells in view), each imagined step, and the lifted
// grid's own head (loss.lifted).
struct DecodedIou {
  explicit DecodedIou(int horizon) : future(horizon) {}

  // `seen`: the lifted grid's cells in view (B context, G, G), or undefined.
  void add(const DecodedFrames& d, const mile::MileOutput& out, const mile::Batch& b,
           int label_size, const Tensor& seen, int context, NearRange& near) {
    const Tensor observed_labels = d.t.bev.slice(1, 0, context);
    observed.add(d.observed, observed_labels, near.mask(d.S));
    if (seen.defined()) {
      namespace F = torch::nn::functional;
      const Tensor in_view = F::interpolate(seen.unsqueeze(1).to(torch::kFloat32),
                                            F::InterpolateFuncOptions()
                                                .size(std::vector<int64_t>{d.S, d.S})
                                                .mode(torch::kNearest))
                                 .gt(0.5)
                                 .view({d.observed.size(0), context, d.S, d.S});
      observed_in_view.add(d.observed, observed_labels, in_view);
    }
    for (size_t k = 0; k < future.size(); ++k)
      future[k].add(d.future.select(1, static_cast<int64_t>(k)),
                    d.t.bev.select(1, context + static_cast<int64_t>(k)), near.mask(d.S));
    if (out.lifted.defined()) {
      const int G = static_cast<int>(out.lifted.size(-1));
      const Tensor g = mile::downsampleBev(b.targets.bev, label_size / G);
      lifted.add(out.lifted.argmax(2), g.slice(1, 0, context), near.mask(G));
    }
  }

  void finish(BevEvalResult& r, bool in_view, bool lifted_head) const {
    for (int c : bevScoredClasses()) r.classes.push_back(bevClassName(c));
    r.observed = observed.iou(0);
    r.observed_near = observed.iou(1);
    if (in_view) r.observed_in_view = observed_in_view.iou(1);
    if (lifted_head) {
      r.lifted = lifted.iou(0);
      r.lifted_near = lifted.iou(1);
    }
    const size_t C = r.classes.size();
    const double horizon = static_cast<double>(future.size());
    r.future_mean.assign(C, 0);
    r.future_mean_near.assign(C, 0);
    for (const ClassIou& step : future) {
      const std::vector<double> all = step.iou(0), near = step.iou(1);
      for (size_t k = 0; k < C; ++k) {
        r.future_mean[k] += all[k] / horizon;
        r.future_mean_near[k] += near[k] / horizon;
      }
      r.future.push_back(all);
    }
  }

  ClassIou observed, observed_in_view, lifted;
  std::vector<ClassIou> future;  // per imagined step
};

// Vehicles' VPQ over the last observed step and the imagined ones, whole grid and near range.
struct VpqPair {
  explicit VpqPair(int horizon) : all(horizon + 1), near(horizon + 1) {}

  void add(const DecodedFrames& d, const mile::MileOutput& out, int context, NearRange& range) {
    const Tensor& near_mask = range.mask(d.S);
    const Tensor whole = torch::ones_like(near_mask);
    const mile::Targets& t = d.t;
    const int last = context - 1, horizon = static_cast<int>(d.future.size(1));
    for (int64_t q = 0; q < d.observed.size(0); ++q)
      for (int m = 0; m < 2; ++m) {
        const Tensor& keep = m == 0 ? whole : near_mask;
        std::vector<InstanceFrame> pred, gt;
        pred.push_back(vehicleFrame(out.bev.logits[q][last].argmax(0), out.bev.centre[q][last],
                                    out.bev.offset[q][last], keep));
        gt.push_back(vehicleFrame(t.bev[q][last], t.centre[q][last], t.offset[q][last], keep));
        for (int k = 0; k < horizon; ++k) {
          pred.push_back(vehicleFrame(d.future[q][k], d.im.bev.centre[q][0][k],
                                      d.im.bev.offset[q][0][k], keep));
          const int f = context + k;
          gt.push_back(vehicleFrame(t.bev[q][f], t.centre[q][f], t.offset[q][f], keep));
        }
        (m == 0 ? all : near).add(pred, gt);
      }
  }

  void finish(BevEvalResult& r) const {
    r.vpq = all.vpq();
    r.vpq_near = near.vpq();
    r.vpq_steps = all.pq();
    for (const auto& c : all.counts()) r.vpq_ground_truth_instances += c.tp + c.fn;
  }

  VpqAccumulator all, near;
};

// BevEvalOptions::ceiling: the perfect lift's IoU (whole grid, near range,
// cells in view) and the share of each class's label cells it reaches.
struct PerfectLiftIou {
  explicit PerfectLiftIou(const MileConfig& c)
      : ego_cells(mile::egoCells(c)),
        reached(bevScoredClasses().size(), 0),
        labelled(bevScoredClasses().size(), 0) {}

  // Returns the cells any camera pixel reaches, (B context, G, G).
  Tensor add(const MileConfig& c, const mile::Batch& b, const mile::Observation& ctx,
             int label_size, int context, double min_share, NearRange& near) {
    const int64_t G = c.bev.featureSize();
    const mile::Observation frames = mile::flattenTime(ctx);  // one geometry a frame
    Tensor mass = mile::perfectLift(c, b.targets.semantic.slice(1, 0, context).flatten(0, 1),
                                    b.targets.depth.slice(1, 0, context).flatten(0, 1),
                                    frames.intrinsics, frames.extrinsics);
    mass.select(1, kBevVehicle).masked_fill_(ego_cells, 0);
    const Tensor share = mass / mass.sum(1, true).clamp_min(1e-12);
    Tensor pred = torch::zeros({mass.size(0), G, G}, torch::kLong);
    for (int k = 1; k < 5; ++k)  // the highest class with its share wins, as in the labels
      pred = torch::where(share.select(1, k) >= min_share, torch::full_like(pred, k), pred);
    const Tensor g = mile::downsampleBev(b.targets.bev, static_cast<int>(label_size / G))
                         .slice(1, 0, context)
                         .flatten(0, 1);
    iou.add(pred, g, near.mask(static_cast<int>(G)));
    const Tensor seen = mass.sum(1) > 0;
    in_view.add(pred, g, seen);
    const std::vector<int>& classes = bevScoredClasses();
    for (size_t k = 0; k < classes.size(); ++k) {
      const Tensor label = g.eq(classes[k]);
      labelled[k] += label.sum().item<double>();
      reached[k] += (label & (mass.select(1, classes[k]) > 0)).sum().item<double>();
    }
    return seen;
  }

  void finish(BevEvalResult& r) const {
    r.ceiling = iou.iou(0);
    r.ceiling_near = iou.iou(1);
    r.ceiling_in_view = in_view.iou(1);
    for (size_t k = 0; k < labelled.size(); ++k)
      r.ceiling_reach.push_back(labelled[k] > 0 ? reached[k] / labelled[k] : 0.0);
  }

  Tensor ego_cells;  // (G, G): the ego's own body, whose vehicle mass is dropped
  ClassIou iou, in_view;
  std::vector<double> reached, labelled;
};

// The camera head's IoU per camera class over the observed frames' pixels,
// its logits upsampled to the image as the loss does.
struct CameraIou {
  void add(const Tensor& logits /* (B, context, N, C, h, w) */,
           const Tensor& semantic /* (B, context, N, H, W) */) {
    const Tensor gt = semantic.flatten(0, 2);  // (M, H, W)
    namespace F = torch::nn::functional;
    const Tensor pred = F::interpolate(logits.flatten(0, 2).to(torch::kFloat32),
                                       F::InterpolateFuncOptions()
                                           .size(std::vector<int64_t>{gt.size(1), gt.size(2)})
                                           .mode(torch::kBilinear)
                                           .align_corners(false))
                            .argmax(1);
    for (int k = 0; k < kCameraClasses; ++k) {
      const Tensor p = pred.eq(k), g = gt.eq(k);
      inter[k] += (p & g).sum().item<double>();
      uni[k] += (p | g).sum().item<double>();
    }
  }

  void finish(BevEvalResult& r) const {
    r.camera_classes = {"other",   "road",       "lane marking", "sidewalk",
                        "vehicle", "pedestrian", "traffic light"};
    for (int k = 0; k < kCameraClasses; ++k) r.camera.push_back(iouOf(inter[k], uni[k]));
  }

  std::vector<double> inter = std::vector<double>(kCameraClasses, 0),
                      uni = std::vector<double>(kCameraClasses, 0);
};

// The policy against the expert over the observed frames, per sequence: mean
// |error| and mean acceleration of its actions over the sequence, and of its
// own actions fed back one frame at a time; and the steering errors of two
// baselines that see no image (steering 0, repeating the expert's last action).
struct ActionErrors {
  // (B, context, 2) each: the sequence's actions, its own stepped ones, the expert's.
  void add(const Tensor& action, const Tensor& own, const Tensor& expert, int64_t B) {
    const Tensor err = (action - expert).abs(), own_err = (own - expert).abs();
    l1_acceleration += err.select(-1, 0).mean().item<double>() * B;
    l1_steering += err.select(-1, 1).mean().item<double>() * B;
    own_l1_acceleration += own_err.select(-1, 0).mean().item<double>() * B;
    own_l1_steering += own_err.select(-1, 1).mean().item<double>() * B;
    expert_mean_abs_steering += expert.select(-1, 1).abs().mean().item<double>() * B;
    if (expert.size(1) > 1)
      repeat_l1_steering +=
          (expert.slice(1, 1) - expert.slice(1, 0, -1)).select(-1, 1).abs().mean().item<double>() *
          B;
    mean_acceleration += action.select(-1, 0).mean().item<double>() * B;
    expert_mean_acceleration += expert.select(-1, 0).mean().item<double>() * B;
  }

  void finish(BevEvalResult& r) const {
    const int n = std::max(1, r.sequences);
    r.action_l1_acceleration = l1_acceleration / n;
    r.action_l1_steering = l1_steering / n;
    r.own_l1_acceleration = own_l1_acceleration / n;
    r.own_l1_steering = own_l1_steering / n;
    r.expert_mean_abs_steering = expert_mean_abs_steering / n;
    r.repeat_l1_steering = repeat_l1_steering / n;
    r.mean_acceleration = mean_acceleration / n;
    r.expert_mean_acceleration = expert_mean_acceleration / n;
  }

  double l1_acceleration = 0, l1_steering = 0, own_l1_acceleration = 0, own_l1_steering = 0;
  double expert_mean_abs_steering = 0, repeat_l1_steering = 0;
  double mean_acceleration = 0, expert_mean_acceleration = 0;
};

// The observed frames whose label has a vehicle or walker in the lane ahead
// (learning/losses.h, obstacleAheadFrames): how many, the policy's errors and
// both accelerations there; and the gap head's finds (loss.obstacle_gap).
struct ObstacleFrames {
  // `bev`: the observed frames' labels (B, context, S, S); `err`: |action - expert|.
  void add(const MileConfig& c, const mile::MileOutput& out, const Tensor& bev, const Tensor& err,
           const Tensor& expert) {
    const Tensor ahead = mile::obstacleAheadFrames(c, bev).unsqueeze(-1);
    if (out.gap.defined()) {
      const Tensor m = ahead.squeeze(-1);  // (B, T)
      const Tensor found = out.obstacle_logit.gt(0).to(torch::kFloat32);
      const Tensor e = (out.gap.to(torch::kFloat32) - mile::obstacleAheadGap(c, bev)).abs() *
                       mile::kObstacleAheadTo;  // metres
      gap_recall += (found * m).sum().item<double>();
      gap_false_alarm += (found * (1 - m)).sum().item<double>();
      gap_l1_m += (e * m).sum().item<double>();
    }
    const Tensor n = ahead.sum();
    frames += static_cast<int>(n.item<double>());
    const Tensor e = (err * ahead).flatten(0, 1).sum(0);
    l1_acceleration += e[0].item<double>();
    l1_steering += e[1].item<double>();
    mean_acceleration += accelerationOver(out.action, ahead);
    expert_mean_acceleration += accelerationOver(expert, ahead);
  }

  void finish(BevEvalResult& r, int context) const {
    const int n = std::max(1, frames);
    const double observed = static_cast<double>(r.sequences) * context;
    r.obstacle_frames = frames;
    r.obstacle_l1_acceleration = l1_acceleration / n;
    r.obstacle_l1_steering = l1_steering / n;
    r.obstacle_mean_acceleration = mean_acceleration / n;
    r.obstacle_expert_mean_acceleration = expert_mean_acceleration / n;
    r.gap_recall = gap_recall / n;
    r.gap_l1_m = gap_l1_m / n;
    r.gap_false_alarm = gap_false_alarm / std::max(1.0, observed - frames);
    r.obstacle_share = frames / std::max(1.0, observed);
  }

  int frames = 0;
  double l1_acceleration = 0, l1_steering = 0, mean_acceleration = 0, expert_mean_acceleration = 0;
  double gap_recall = 0, gap_false_alarm = 0, gap_l1_m = 0;
};

// The observed frames where the expert pulls away: the ego slower than
// sequence.standstill_speed and the expert accelerating.
struct PullAwayFrames {
  // `speed` (B, context, 1); the rest (B, context, 2), `err` |action - expert|.
  void add(double standstill_speed, const Tensor& speed, const Tensor& action, const Tensor& own,
           const Tensor& expert, const Tensor& err) {
    const Tensor start = speed.lt(standstill_speed)
                             .logical_and(expert.select(-1, 0).unsqueeze(-1).gt(0))
                             .to(expert.dtype());  // (B, T, 1)
    frames += static_cast<int>(start.sum().item<double>());
    l1_acceleration += accelerationOver(err, start);
    mean_acceleration += accelerationOver(action, start);
    expert_mean_acceleration += accelerationOver(expert, start);
    own_mean_acceleration += accelerationOver(own, start);
  }

  void finish(BevEvalResult& r, int context) const {
    const int n = std::max(1, frames);
    r.pull_away_frames = frames;
    r.pull_away_l1_acceleration = l1_acceleration / n;
    r.pull_away_mean_acceleration = mean_acceleration / n;
    r.pull_away_own_mean_acceleration = own_mean_acceleration / n;
    r.pull_away_expert_mean_acceleration = expert_mean_acceleration / n;
    r.pull_away_share = frames / std::max(1.0, static_cast<double>(r.sequences) * context);
  }

  int frames = 0;
  double l1_acceleration = 0, mean_acceleration = 0, own_mean_acceleration = 0,
         expert_mean_acceleration = 0;
};

// policy.reads_lifted: how the policy's action over the observed frames moves
// when its read of the lifted head is edited, the latent kept (a car put
// 3.2-12.8 m ahead in its lane; the vehicle channel emptied).
struct LiftedReadProbe {
  void add(const MileConfig& c, mile::MileModel& model, const mile::MileOutput& out) {
    // out.action is the policy's answer to the unedited read.
    const int64_t B = out.action.size(0), T = out.action.size(1);
    const Tensor latent = torch::cat({out.h, out.s}, -1);
    const int64_t v = c.readsEmbedding() ? c.embedding : 0;  // the vehicle channel
    const auto vehicles = [&](Tensor& read) {
      return read.slice(-1, v, v + MileConfig::kLiftedReadRows * MileConfig::kLiftedReadCols)
          .view({B, T, MileConfig::kLiftedReadRows, MileConfig::kLiftedReadCols});
    };
    Tensor car = out.read.clone(), clear = out.read.clone();
    // Pooled rows of 3.2 m from 25.6 m ahead: rows 4-6 are 3.2-12.8 m ahead.
    vehicles(car).slice(2, 4, 7).select(3, MileConfig::kLiftedReadCols / 2).fill_(1);
    vehicles(clear).zero_();
    const auto change = [&](const Tensor& read, double& acc, double& steer) {
      const Tensor d = model->act(latent, read) - out.action;
      acc += d.select(-1, 0).mean().item<double>() * B;
      steer += d.select(-1, 1).abs().mean().item<double>() * B;
    };
    change(car, car_acceleration, car_steering);
    change(clear, clear_acceleration, clear_steering);
  }

  void finish(BevEvalResult& r) const {
    const int n = std::max(1, r.sequences);
    r.read_car_acceleration = car_acceleration / n;
    r.read_car_steering = car_steering / n;
    r.read_clear_acceleration = clear_acceleration / n;
    r.read_clear_steering = clear_steering / n;
  }

  double car_acceleration = 0, car_steering = 0, clear_acceleration = 0, clear_steering = 0;
};

// The observed frames of a batch's observation: images, routes and speeds of
// the first `context` steps (the geometry is per sequence).
mile::Observation contextOf(const mile::Observation& obs, int context) {
  mile::Observation ctx = obs;
  ctx.image = ctx.image.slice(1, 0, context);
  ctx.route = ctx.route.slice(1, 0, context);
  ctx.speed = ctx.speed.slice(1, 0, context);
  return ctx;
}

// The policy's actions over the observed frames stepped one by one, each fed
// back as in closed loop: (B, context, 2).
Tensor ownActions(mile::MileModel& model, const mile::Observation& ctx, int context) {
  mile::MileState state;
  std::vector<Tensor> own;
  for (int t = 0; t < context; ++t) own.push_back(model->step(mile::frameOf(ctx, t), state));
  return torch::stack(own, 1);
}

// The batch's decoded BEV at the decoder's size: the observed frames (posterior
// mean) and the future imagined from the last of them along the actions the
// file recorded (the expert's, which made the labels' future), each state the
// prior's mean. With `own`, along the policy's own actions instead, sampled:
// a future the file has no truth of (docs/evaluation.md).
DecodedFrames decode(mile::MileModel& model, const mile::MileOutput& out, const mile::Batch& b,
                     int label_size, int context, int horizon, bool own = false) {
  DecodedFrames d;
  d.S = static_cast<int>(out.bev.logits.size(-1));
  d.t = mile::downsampleTargets(b.targets, label_size / d.S);
  d.observed = out.bev.logits.argmax(2);
  const Tensor h = out.h.select(1, context - 1), s = out.s.select(1, context - 1);
  d.im = own ? model->imagine(h, s, horizon, 1, mile::stepOf(out.read, context - 1))
             : model->imagineWith(h, s, b.applied.slice(1, context - 1, context - 1 + horizon));
  d.future = d.im.bev.logits.select(1, 0).argmax(2);  // (B, horizon, S, S)
  return d;
}

std::unique_ptr<SequenceLoader> openLoader(const BevEvalOptions& o, const SequenceSpec& spec) {
  try {
    return std::make_unique<SequenceLoader>(o.data, spec, o.batch, 0, 1, 2);
  } catch (const std::invalid_argument& e) {
    throw InputError(o.data + ": " + e.what());
  }
}

}  // namespace

BevEvalResult evaluateBev(const BevEvalOptions& o) {
  if (o.context < 1 || o.horizon < 1 || o.max_sequences < 1 || o.batch < 1)
    throw InputError("context, horizon, sequences and batch must be at least 1");
  mile::RunModel run = mile::loadRunModel(o.checkpoint);
  mile::MileModel& model = run.model;
  const MileConfig& cfg = run.cfg;
  // single_frame and no_segmentation have no imagined BEV: only the policy is scored.
  const bool bev = model->rssm && model->bev_decoder;
  torch::NoGradGuard ng;
  torch::manual_seed(0);  // the imagined futures sample the prior: the same figures every run
  SequenceSpec spec;
  spec.length = o.context + o.horizon;
  spec.frequency_hz = cfg.sequence.frequency_hz;
  spec.height = cfg.image.height;
  spec.width = cfg.image.width;
  spec.semantic = !model->camera_head.is_empty() || o.ceiling;
  spec.depth = o.ceiling;
  const std::unique_ptr<SequenceLoader> loader = openLoader(o, spec);
  BevEvalResult r;
  NearRange near(cfg, r.near_m);
  std::optional<PerfectLiftIou> ceiling;
  if (o.ceiling) ceiling.emplace(cfg);
  DecodedIou decoded(o.horizon), decoded_own(o.horizon);
  VpqPair vpq(o.horizon);
  CameraIou camera;
  ActionErrors actions;
  ObstacleFrames obstacles;
  PullAwayFrames pull_away;
  LiftedReadProbe read_probe;
  const size_t windows = loader->windows();
  while (r.sequences < o.max_sequences && static_cast<size_t>(r.sequences) < windows) {
    const SequenceBatch sb = loader->next();
    const mile::Batch b = mile::toTensors(sb);
    const mile::Observation ctx = contextOf(b.obs, o.context);
    const mile::MileOutput out =
        model->forward(ctx, b.applied.slice(1, 0, o.context));  // eval: posterior mean
    const Tensor seen =
        ceiling ? ceiling->add(cfg, b, ctx, sb.bev, o.context, r.ceiling_share, near) : Tensor();
    if (bev) {
      const DecodedFrames d = decode(model, out, b, sb.bev, o.context, o.horizon);
      decoded.add(d, out, b, sb.bev, seen, o.context, near);
      vpq.add(d, out, o.context, near);
      decoded_own.add(decode(model, out, b, sb.bev, o.context, o.horizon, true), out, b, sb.bev,
                      seen, o.context, near);
    }
    if (out.camera.defined()) camera.add(out.camera, b.targets.semantic.slice(1, 0, o.context));
    const Tensor expert = b.targets.action.slice(1, 0, o.context);
    const Tensor err = (out.action - expert).abs();
    obstacles.add(cfg, out, b.targets.bev.slice(1, 0, o.context), err, expert);
    // Stepped frame by frame: the closed loop's regime.
    const Tensor own = ownActions(model, ctx, o.context);
    actions.add(out.action, own, expert, sb.B);
    pull_away.add(cfg.sequence.standstill_speed, ctx.speed, out.action, own, expert, err);
    if (cfg.readsLifted()) read_probe.add(cfg, model, out);
    r.sequences += sb.B;
  }
  actions.finish(r);
  obstacles.finish(r, o.context);
  pull_away.finish(r, o.context);
  read_probe.finish(r);
  r.standstill_speed = cfg.sequence.standstill_speed;
  r.reads_lifted = cfg.readsLifted();
  r.gap_head = cfg.supervisesGap();
  r.model_hz = spec.frequency_hz;
  r.metres = cfg.bev.size * cfg.bev.resolution;
  r.bev = bev;
  if (spec.semantic) camera.finish(r);
  if (!bev) return r;
  decoded.finish(r, o.ceiling, !model->lifted_head.is_empty());
  BevEvalResult own;
  decoded_own.finish(own, false, false);
  r.future_own_actions = own.future_mean;
  if (ceiling) ceiling->finish(r);
  vpq.finish(r);
  return r;
}

}  // namespace dt
