#include "learning/tensors.h"

namespace dt::mile {

namespace {

Tensor wrap(const std::vector<float>& v, std::vector<int64_t> shape) {
  return torch::from_blob(const_cast<float*>(v.data()), shape, torch::kFloat32).clone();
}
}  // namespace

Batch toTensors(const SequenceBatch& b) {
  const int64_t B = b.B, T = b.T, N = b.N, H = b.H, W = b.W, G = b.bev, R = b.route;
  Batch out;
  out.obs.image = wrap(b.image, {B, T, N, 3, H, W});
  out.obs.intrinsics = wrap(b.intrinsics, {B, N, 3, 3});
  out.obs.extrinsics = wrap(b.extrinsics, {B, N, 4, 4});
  out.obs.route = wrap(b.route_map, {B, T, 1, R, R});
  out.obs.speed = wrap(b.speed, {B, T, 1});
  out.targets.action = wrap(b.action, {B, T, 2});
  out.applied = wrap(b.applied, {B, T, 2});
  const Tensor bits =
      torch::from_blob(const_cast<uint8_t*>(b.bev_bits.data()), {B, T, G, G}, torch::kUInt8)
          .clone();
  out.targets.bev = bevClassFromBits(bits);
  out.targets.centre = wrap(b.centre, {B, T, 1, G, G});
  out.targets.offset = wrap(b.offset, {B, T, 2, G, G});
  // Instances are vehicles (bit 3) and pedestrians (bit 4).
  const Tensor inst = bits.bitwise_and(static_cast<int64_t>((1 << 3) | (1 << 4))).ne(0);
  out.targets.instance_mask = inst.unsqueeze(2).to(torch::kFloat32);
  out.targets.image = out.obs.image.select(2, 0);
  if (!b.depth.empty()) out.targets.depth = wrap(b.depth, {B, T, N, H, W});
  if (!b.semantic.empty())
    out.targets.semantic =
        torch::from_blob(const_cast<uint8_t*>(b.semantic.data()), {B, T, N, H, W}, torch::kUInt8)
            .to(torch::kLong);
  return out;
}

}  // namespace dt::mile
