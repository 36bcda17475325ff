#include "learning/perfect_lift.h"

#include "learning/model/lift_splat.h"
#include "world/bev.h"
#include "world/vehicle.h"

namespace dt::mile {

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
  const Tensor cells = frustumCells(c, K.flatten(0, 1), E.flatten(0, 1), N, H, W, Hf, Wf);
  return splat(features, hist, cells, M, c.bev.featureSize());
}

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

}  // namespace dt::mile
