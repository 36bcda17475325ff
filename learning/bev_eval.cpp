#include "learning/bev_eval.h"

#include <array>

#include "learning/losses.h"
#include "learning/mile_modules.h"
#include "learning/run_model.h"
#include "learning/tensors.h"
#include "learning/vpq.h"
#include "world/bev.h"
#include "world/town_catalog.h"
#include "world/vehicle.h"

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

// The perfect lift (BevEvalOptions::ceiling) of M frames of N cameras:
// camera classes (M, N, H, W) uint8 and depth (M, N, H, W) in metres at the
// model's image size, intrinsics and extrinsics (M, N, ...). Returns the mass
// (M, 5, G, G) the grid's cells receive of other, road, lane marking, vehicle
// and pedestrian (channel = BEV class for the last four).
Tensor perfectLift(const MileConfig& c, const Tensor& semantic, const Tensor& depth,
                   const Tensor& K, const Tensor& E) {
  namespace F = torch::nn::functional;
  const int64_t M = semantic.size(0), N = semantic.size(1), H = semantic.size(2),
                W = semantic.size(3);
  // Camera class -> channel: other, road, lane marking, sidewalk (other),
  // vehicle, pedestrian, traffic light (other: the lamp, not the label's band).
  const Tensor channel = torch::tensor({0, 1, 2, 0, 3, 4, 0}, torch::kLong);
  static_assert(kBevRoad == 1 && kBevLaneMarking == 2 && kBevVehicle == 3 && kBevPedestrian == 4);
  const auto pool = [&](const Tensor& onehot /* (MN, H, W, k) */) {
    // The encoder's cells (1/8, or 1/4 with encoder.lift_stride 4): each cell's share of its
    // pixels.
    return F::avg_pool2d(onehot.permute({0, 3, 1, 2}).to(torch::kFloat32),
                         F::AvgPool2dFuncOptions(c.encoder.lift_stride).ceil_mode(true));
  };
  const Tensor cls = channel.index({semantic.flatten(0, 1).to(torch::kLong)});
  const Tensor features = pool(F::one_hot(cls, 5));
  // Nearest depth bin; depths outside the bins give no mass.
  const Tensor bin =
      torch::round((depth.flatten(0, 1) - c.depth.min) / c.depth.step()).to(torch::kLong);
  const Tensor inside = (bin >= 0) & (bin < c.depth.bins);
  const Tensor hist =
      pool(F::one_hot(torch::where(inside, bin, torch::zeros_like(bin)), c.depth.bins) *
           inside.unsqueeze(-1));
  const int64_t Hf = features.size(2), Wf = features.size(3);
  const Tensor cells = mile::frustumCells(c, K.flatten(0, 1), E.flatten(0, 1), N, H, W, Hf, Wf);
  return mile::splat(features, hist, cells, M, c.bev.featureSize());
}

// (G, G): the lifted grid's cells that overlap the ego's own footprint.
Tensor egoCells(const MileConfig& c) {
  const VehicleBlueprint& ego = blueprintByName(kEgoBlueprint);
  const auto& g = c.bev;
  const int64_t G = g.featureSize();
  const double ds = g.feature_downsample;
  // Cell i spans label pixel-centre coordinates [i ds - 1/2, (i + 1) ds - 1/2).
  const Tensor lo = torch::arange(G, torch::kDouble) * ds - 0.5, hi = lo + ds;
  const Tensor x_hi = (g.ego_row - lo) * g.resolution, x_lo = (g.ego_row - hi) * g.resolution;
  const Tensor y_hi = (g.ego_col - lo) * g.resolution, y_lo = (g.ego_col - hi) * g.resolution;
  const Tensor rows = (x_lo < ego.length / 2) & (x_hi > -ego.length / 2);
  const Tensor cols = (y_lo < ego.width / 2) & (y_hi > -ego.width / 2);
  return rows.unsqueeze(1) & cols.unsqueeze(0);
}

}  // namespace

BevEvalResult evaluateBev(const BevEvalOptions& o) {
  if (o.context < 1 || o.horizon < 1 || o.max_sequences < 1 || o.batch < 1)
    throw InputError("context, horizon, sequences and batch must be at least 1");
  mile::RunModel run = mile::loadRunModel(o.checkpoint);
  mile::MileModel& model = run.model;
  // single_frame and no_segmentation have no imagined BEV: only the policy is scored.
  const bool bev = model->rssm && model->bev_decoder;
  torch::NoGradGuard ng;
  torch::manual_seed(0);  // the imagined futures sample the prior: the same figures every run
  SequenceSpec spec;
  spec.length = o.context + o.horizon;
  spec.frequency_hz = run.cfg.sequence.frequency_hz;
  spec.height = run.cfg.image.height;
  spec.width = run.cfg.image.width;
  spec.semantic = !model->camera_head.is_empty() || o.ceiling;
  spec.depth = o.ceiling;
  std::unique_ptr<SequenceLoader> loader;
  try {
    loader = std::make_unique<SequenceLoader>(o.data, spec, o.batch, 0, 1, 2);
  } catch (const std::invalid_argument& e) {
    throw InputError(o.data + ": " + e.what());
  }
  const std::vector<int>& classes = bevScoredClasses();
  const size_t C = classes.size();
  // Per class, [0] over the whole grid and [1] inside the near range
  // (BevEvalResult::near_m): the observed frames, then each imagined step.
  using Sums = std::array<std::vector<double>, 2>;
  const Sums zero = {std::vector<double>(C, 0), std::vector<double>(C, 0)};
  Sums inter_obs = zero, union_obs = zero, inter_lifted = zero, union_lifted = zero;
  Sums inter_ceiling = zero, union_ceiling = zero;
  // [1] inside the cells in the cameras' view ([0]: the whole grid again).
  Sums inter_obs_view = zero, union_obs_view = zero, inter_ceiling_view = zero,
       union_ceiling_view = zero;
  std::vector<double> reached(C, 0), labelled(C, 0);
  std::vector<double> inter_camera(kCameraClasses, 0), union_camera(kCameraClasses, 0);
  std::vector<Sums> inter(o.horizon, zero), uni(o.horizon, zero);
  BevEvalResult r;
  // Vehicles' VPQ over the last observed step and the imagined ones, whole grid and near range.
  VpqAccumulator vpq_all(o.horizon + 1), vpq_near(o.horizon + 1);
  Tensor near, near_lifted;  // the near range at the decoder's and at the grid's size, once known
  const Tensor ego_cells = o.ceiling ? egoCells(run.cfg) : Tensor();
  // `in_range`: the near range's mask at the prediction's size.
  auto accumulate = [&](const Tensor& pred, const Tensor& gt, Sums& in, Sums& un,
                        const Tensor& in_range) {
    for (size_t k = 0; k < C; ++k) {
      const Tensor p = pred.eq(classes[k]), g = gt.eq(classes[k]);
      const Tensor i = p & g, u = p | g;
      in[0][k] += i.sum().item<double>();
      un[0][k] += u.sum().item<double>();
      in[1][k] += (i & in_range).sum().item<double>();
      un[1][k] += (u & in_range).sum().item<double>();
    }
  };
  auto nearMask = [&](int S) {
    const auto& g = run.cfg.bev;
    const double px = g.resolution * g.size / S;  // metres per decoded pixel
    const double half = r.near_m / 2 / px, row = g.ego_row * S / g.size,
                 col = g.ego_col * S / g.size;
    // Decoded pixel j pools label pixels [j f, (j + 1) f): its centre, in label
    // pixel-centre coordinates over f, is j + 1/2 - 1/(2 f).
    const Tensor i = torch::arange(S, torch::kDouble) + 0.5 - 0.5 * S / g.size;
    const Tensor rows = (i - row).abs() <= half, cols = (i - col).abs() <= half;
    return rows.unsqueeze(1) & cols.unsqueeze(0);
  };
  const size_t windows = loader->windows();
  while (r.sequences < o.max_sequences && static_cast<size_t>(r.sequences) < windows) {
    const SequenceBatch sb = loader->next();
    const mile::Batch b = mile::toTensors(sb);
    mile::Observation ctx = b.obs;
    ctx.image = ctx.image.slice(1, 0, o.context);
    ctx.route = ctx.route.slice(1, 0, o.context);
    ctx.speed = ctx.speed.slice(1, 0, o.context);
    const mile::MileOutput out =
        model->forward(ctx, b.applied.slice(1, 0, o.context));  // eval: posterior mean
    Tensor seen;
    if (o.ceiling) {
      const int64_t G = run.cfg.bev.featureSize();
      if (!near_lifted.defined()) near_lifted = nearMask(static_cast<int>(G));
      const mile::Observation frames = mile::flattenTime(ctx);  // one geometry a frame
      Tensor mass = perfectLift(run.cfg, b.targets.semantic.slice(1, 0, o.context).flatten(0, 1),
                                b.targets.depth.slice(1, 0, o.context).flatten(0, 1),
                                frames.intrinsics, frames.extrinsics);
      mass.select(1, kBevVehicle).masked_fill_(ego_cells, 0);
      const Tensor share = mass / mass.sum(1, true).clamp_min(1e-12);
      Tensor pred = torch::zeros({mass.size(0), G, G}, torch::kLong);
      for (int k = 1; k < 5; ++k)  // the highest class with its share wins, as in the labels
        pred = torch::where(share.select(1, k) >= r.ceiling_share, torch::full_like(pred, k), pred);
      const Tensor g = mile::downsampleBev(b.targets.bev, static_cast<int>(sb.bev / G))
                           .slice(1, 0, o.context)
                           .flatten(0, 1);
      accumulate(pred, g, inter_ceiling, union_ceiling, near_lifted);
      seen = mass.sum(1) > 0;  // (B context, G, G): the cells any camera pixel reaches
      accumulate(pred, g, inter_ceiling_view, union_ceiling_view, seen);
      for (size_t k = 0; k < C; ++k) {
        const Tensor label = g.eq(classes[k]);
        labelled[k] += label.sum().item<double>();
        reached[k] += (label & (mass.select(1, classes[k]) > 0)).sum().item<double>();
      }
    }
    if (bev) {
      const int S = static_cast<int>(out.bev.logits.size(-1));
      if (!near.defined()) near = nearMask(S);
      const mile::Targets t = mile::downsampleTargets(b.targets, static_cast<int>(sb.bev / S));
      accumulate(out.bev.logits.argmax(2), t.bev.slice(1, 0, o.context), inter_obs, union_obs,
                 near);
      if (seen.defined()) {
        namespace F = torch::nn::functional;
        const Tensor in_view =
            F::interpolate(
                seen.unsqueeze(1).to(torch::kFloat32),
                F::InterpolateFuncOptions().size(std::vector<int64_t>{S, S}).mode(torch::kNearest))
                .gt(0.5)
                .view({sb.B, o.context, S, S});
        accumulate(out.bev.logits.argmax(2), t.bev.slice(1, 0, o.context), inter_obs_view,
                   union_obs_view, in_view);
      }
      const mile::Imagination im =
          model->imagine(out.h.select(1, o.context - 1), out.s.select(1, o.context - 1), o.horizon,
                         1, mile::stepOf(out.read, o.context - 1));
      const Tensor future = im.bev.logits.select(1, 0).argmax(2);  // (B, horizon, S, S)
      for (int k = 0; k < o.horizon; ++k)
        accumulate(future.select(1, k), t.bev.select(1, o.context + k), inter[k], uni[k], near);
      if (out.lifted.defined()) {
        const int G = static_cast<int>(out.lifted.size(-1));
        if (!near_lifted.defined()) near_lifted = nearMask(G);
        const Tensor g = mile::downsampleBev(b.targets.bev, static_cast<int>(sb.bev / G));
        accumulate(out.lifted.argmax(2), g.slice(1, 0, o.context), inter_lifted, union_lifted,
                   near_lifted);
      }
      const Tensor all = torch::ones_like(near);
      for (int64_t q = 0; q < sb.B; ++q) {
        const int last = o.context - 1;
        for (int m = 0; m < 2; ++m) {
          const Tensor& keep = m == 0 ? all : near;
          std::vector<InstanceFrame> pred, gt;
          pred.push_back(vehicleFrame(out.bev.logits[q][last].argmax(0), out.bev.centre[q][last],
                                      out.bev.offset[q][last], keep));
          gt.push_back(vehicleFrame(t.bev[q][last], t.centre[q][last], t.offset[q][last], keep));
          for (int k = 0; k < o.horizon; ++k) {
            pred.push_back(
                vehicleFrame(future[q][k], im.bev.centre[q][0][k], im.bev.offset[q][0][k], keep));
            const int f = o.context + k;
            gt.push_back(vehicleFrame(t.bev[q][f], t.centre[q][f], t.offset[q][f], keep));
          }
          (m == 0 ? vpq_all : vpq_near).add(pred, gt);
        }
      }
    }
    if (out.camera.defined()) {
      const Tensor gt = b.targets.semantic.slice(1, 0, o.context).flatten(0, 2);  // (M, H, W)
      namespace F = torch::nn::functional;
      const Tensor pred = F::interpolate(out.camera.flatten(0, 2).to(torch::kFloat32),
                                         F::InterpolateFuncOptions()
                                             .size(std::vector<int64_t>{gt.size(1), gt.size(2)})
                                             .mode(torch::kBilinear)
                                             .align_corners(false))
                              .argmax(1);
      for (int k = 0; k < kCameraClasses; ++k) {
        const Tensor p = pred.eq(k), g = gt.eq(k);
        inter_camera[k] += (p & g).sum().item<double>();
        union_camera[k] += (p | g).sum().item<double>();
      }
    }
    const Tensor expert = b.targets.action.slice(1, 0, o.context);
    const Tensor err = (out.action - expert).abs();
    r.action_l1_acceleration += err.select(-1, 0).mean().item<double>() * sb.B;
    r.action_l1_steering += err.select(-1, 1).mean().item<double>() * sb.B;
    // The acceleration of (B, T, 2) actions summed over the frames of a (B, T, 1) mask.
    const auto accelerationOver = [](const Tensor& actions, const Tensor& mask) {
      return (actions * mask).select(-1, 0).sum().item<double>();
    };
    {  // the frames with an obstacle in the lane ahead
      const Tensor bev = b.targets.bev.slice(1, 0, o.context);
      const Tensor ahead = mile::obstacleAheadFrames(run.cfg, bev).unsqueeze(-1);
      if (out.gap.defined()) {
        const Tensor m = ahead.squeeze(-1);  // (B, T)
        const Tensor found = out.obstacle_logit.gt(0).to(torch::kFloat32);
        const Tensor e =
            (out.gap.to(torch::kFloat32) - mile::obstacleAheadGap(run.cfg, bev)).abs() *
            mile::kObstacleAheadTo;  // metres
        r.gap_recall += (found * m).sum().item<double>();
        r.gap_false_alarm += (found * (1 - m)).sum().item<double>();
        r.gap_l1_m += (e * m).sum().item<double>();
      }
      const Tensor n = ahead.sum();
      r.obstacle_frames += static_cast<int>(n.item<double>());
      const Tensor e = (err * ahead).flatten(0, 1).sum(0);
      r.obstacle_l1_acceleration += e[0].item<double>();
      r.obstacle_l1_steering += e[1].item<double>();
      r.obstacle_mean_acceleration += accelerationOver(out.action, ahead);
      r.obstacle_expert_mean_acceleration += accelerationOver(expert, ahead);
    }
    // The frames where the expert pulls away from (nearly) at rest.
    const Tensor start = ctx.speed.lt(run.cfg.sequence.standstill_speed)
                             .logical_and(expert.select(-1, 0).unsqueeze(-1).gt(0))
                             .to(expert.dtype());  // (B, T, 1)
    r.pull_away_frames += static_cast<int>(start.sum().item<double>());
    r.pull_away_l1_acceleration += accelerationOver(err, start);
    r.pull_away_mean_acceleration += accelerationOver(out.action, start);
    r.pull_away_expert_mean_acceleration += accelerationOver(expert, start);
    // The same frames stepped recurrently, each action fed back as in closed
    // loop; and two baselines that see no image: steering 0, and repeating the
    // expert's previous action (what a policy copying a_{t-1} from h_t scores).
    mile::MileState state;
    std::vector<Tensor> own;
    for (int t = 0; t < o.context; ++t) own.push_back(model->step(mile::frameOf(ctx, t), state));
    const Tensor own_actions = torch::stack(own, 1);
    const Tensor own_err = (own_actions - expert).abs();
    r.pull_away_own_mean_acceleration += accelerationOver(own_actions, start);
    r.own_l1_acceleration += own_err.select(-1, 0).mean().item<double>() * sb.B;
    r.own_l1_steering += own_err.select(-1, 1).mean().item<double>() * sb.B;
    r.expert_mean_abs_steering += expert.select(-1, 1).abs().mean().item<double>() * sb.B;
    if (o.context > 1)
      r.repeat_l1_steering +=
          (expert.slice(1, 1) - expert.slice(1, 0, -1)).select(-1, 1).abs().mean().item<double>() *
          sb.B;
    if (run.cfg.readsLifted()) {
      // out.action is the policy's answer to the unedited read.
      const Tensor latent = torch::cat({out.h, out.s}, -1);
      const int64_t v = run.cfg.readsEmbedding() ? run.cfg.embedding : 0;  // the vehicle channel
      const auto vehicles = [&](Tensor& read) {
        return read.slice(-1, v, v + MileConfig::kLiftedReadRows * MileConfig::kLiftedReadCols)
            .view({sb.B, o.context, MileConfig::kLiftedReadRows, MileConfig::kLiftedReadCols});
      };
      Tensor car = out.read.clone(), clear = out.read.clone();
      // Pooled rows of 3.2 m from 25.6 m ahead: rows 4-6 are 3.2-12.8 m ahead.
      vehicles(car).slice(2, 4, 7).select(3, MileConfig::kLiftedReadCols / 2).fill_(1);
      vehicles(clear).zero_();
      const auto change = [&](const Tensor& read, double& acc, double& steer) {
        const Tensor d = model->act(latent, read) - out.action;
        acc += d.select(-1, 0).mean().item<double>() * sb.B;
        steer += d.select(-1, 1).abs().mean().item<double>() * sb.B;
      };
      change(car, r.read_car_acceleration, r.read_car_steering);
      change(clear, r.read_clear_acceleration, r.read_clear_steering);
    }
    r.mean_acceleration += out.action.select(-1, 0).mean().item<double>() * sb.B;
    r.expert_mean_acceleration += expert.select(-1, 0).mean().item<double>() * sb.B;
    r.sequences += sb.B;
  }
  for (double* x : {&r.action_l1_acceleration, &r.action_l1_steering, &r.mean_acceleration,
                    &r.expert_mean_acceleration, &r.own_l1_acceleration, &r.own_l1_steering,
                    &r.expert_mean_abs_steering, &r.repeat_l1_steering, &r.read_car_acceleration,
                    &r.read_car_steering, &r.read_clear_acceleration, &r.read_clear_steering})
    *x /= std::max(1, r.sequences);
  for (double* x :
       {&r.obstacle_l1_acceleration, &r.obstacle_l1_steering, &r.obstacle_mean_acceleration,
        &r.obstacle_expert_mean_acceleration, &r.gap_recall, &r.gap_l1_m})
    *x /= std::max(1, r.obstacle_frames);
  r.gap_false_alarm /=
      std::max(1.0, static_cast<double>(r.sequences) * o.context - r.obstacle_frames);
  r.obstacle_share =
      r.obstacle_frames / std::max(1.0, static_cast<double>(r.sequences) * o.context);
  for (double* x : {&r.pull_away_l1_acceleration, &r.pull_away_mean_acceleration,
                    &r.pull_away_own_mean_acceleration, &r.pull_away_expert_mean_acceleration})
    *x /= std::max(1, r.pull_away_frames);
  r.pull_away_share =
      r.pull_away_frames / std::max(1.0, static_cast<double>(r.sequences) * o.context);
  r.standstill_speed = run.cfg.sequence.standstill_speed;
  r.reads_lifted = run.cfg.readsLifted();
  r.gap_head = run.cfg.supervisesGap();
  r.model_hz = spec.frequency_hz;
  r.metres = run.cfg.bev.size * run.cfg.bev.resolution;
  r.bev = bev;
  auto iou = [](double i, double u) { return u > 0 ? i / u : 0.0; };
  if (spec.semantic) {
    r.camera_classes = {"other",   "road",       "lane marking", "sidewalk",
                        "vehicle", "pedestrian", "traffic light"};
    for (int k = 0; k < kCameraClasses; ++k)
      r.camera.push_back(iou(inter_camera[k], union_camera[k]));
  }
  if (!bev) return r;
  for (int c : classes) r.classes.push_back(bevClassName(c));
  for (size_t k = 0; k < C; ++k) {
    r.observed.push_back(iou(inter_obs[0][k], union_obs[0][k]));
    r.observed_near.push_back(iou(inter_obs[1][k], union_obs[1][k]));
    if (o.ceiling) {
      r.ceiling.push_back(iou(inter_ceiling[0][k], union_ceiling[0][k]));
      r.ceiling_near.push_back(iou(inter_ceiling[1][k], union_ceiling[1][k]));
      r.ceiling_reach.push_back(labelled[k] > 0 ? reached[k] / labelled[k] : 0.0);
      r.ceiling_in_view.push_back(iou(inter_ceiling_view[1][k], union_ceiling_view[1][k]));
      r.observed_in_view.push_back(iou(inter_obs_view[1][k], union_obs_view[1][k]));
    }
    if (!model->lifted_head.is_empty()) {
      r.lifted.push_back(iou(inter_lifted[0][k], union_lifted[0][k]));
      r.lifted_near.push_back(iou(inter_lifted[1][k], union_lifted[1][k]));
    }
  }
  r.future_mean.assign(C, 0);
  r.future_mean_near.assign(C, 0);
  for (int s = 0; s < o.horizon; ++s) {
    std::vector<double> row;
    for (size_t k = 0; k < C; ++k) {
      row.push_back(iou(inter[s][0][k], uni[s][0][k]));
      r.future_mean[k] += row.back() / o.horizon;
      r.future_mean_near[k] += iou(inter[s][1][k], uni[s][1][k]) / o.horizon;
    }
    r.future.push_back(row);
  }
  r.vpq = vpq_all.vpq();
  r.vpq_near = vpq_near.vpq();
  r.vpq_steps = vpq_all.pq();
  for (const auto& c : vpq_all.counts()) r.vpq_ground_truth_instances += c.tp + c.fn;
  return r;
}

}  // namespace dt
