// Shared by learning/'s tests: the built-in camera rigs as the model's
// geometry tensors, and random observations and targets of a config's sizes.
#pragma once

#include <torch/torch.h>

#include <string>

#include "learning/losses.h"
#include "learning/model/mile_model.h"
#include "world/rig.h"

namespace dt::test {

inline torch::Tensor toTensor(const Eigen::MatrixXd& m) {
  torch::Tensor t = torch::empty({m.rows(), m.cols()}, torch::kFloat);
  for (int r = 0; r < m.rows(); ++r)
    for (int c = 0; c < m.cols(); ++c) t[r][c] = static_cast<float>(m(r, c));
  return t;
}

// A camera's intrinsics for its image resized to width x height (pixel edges
// at integers, so a resize scales K's rows exactly).
inline Eigen::Matrix3d scaledIntrinsics(const CameraSpec& cam, int width, int height) {
  Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
  S(0, 0) = double(width) / cam.width;
  S(1, 1) = double(height) / cam.height;
  return S * cam.intrinsics();
}

// (N, 3, 3) intrinsics at the config's image size and (N, 4, 4) extrinsics of a built-in rig.
inline std::pair<torch::Tensor, torch::Tensor> rigGeometry(const MileConfig& c,
                                                           const std::string& rig) {
  std::vector<torch::Tensor> K, E;
  for (const CameraSpec& cam : loadRig(rig).cameras) {
    K.push_back(toTensor(scaledIntrinsics(cam, c.image.width, c.image.height)));
    E.push_back(toTensor(cam.extrinsics()));
  }
  return {torch::stack(K), torch::stack(E)};
}

// Random images, routes and speeds for B sequences of T frames, with the rig's geometry.
inline mile::Observation randomObservation(const MileConfig& c, int64_t B, int64_t T,
                                           const std::string& rig = "front") {
  auto [K, E] = rigGeometry(c, rig);
  const int64_t N = K.size(0);
  mile::Observation o;
  o.image = torch::rand({B, T, N, 3, c.image.height, c.image.width});
  o.intrinsics = K.unsqueeze(0).expand({B, N, 3, 3}).contiguous();
  o.extrinsics = E.unsqueeze(0).expand({B, N, 4, 4}).contiguous();
  o.route = (torch::rand({B, T, 1, c.route.size, c.route.size}) > 0.8).to(torch::kFloat);
  o.speed = torch::rand({B, T, 1}) * 10;
  return o;
}

inline mile::Targets randomTargets(const MileConfig& c, int64_t B, int64_t T) {
  const int64_t S = c.bev.size;
  mile::Targets t;
  t.action = torch::rand({B, T, 2}) * 2 - 1;
  t.bev = mile::bevClassFromBits(torch::randint(0, 256, {B, T, S, S}, torch::kLong));
  t.centre = torch::rand({B, T, 1, S, S});
  t.instance_mask = (torch::rand({B, T, 1, S, S}) > 0.7).to(torch::kFloat);
  t.offset = torch::randn({B, T, 2, S, S}) * t.instance_mask;
  t.image = torch::rand({B, T, 3, c.image.height, c.image.width});
  t.depth = torch::rand({B, T, 1, c.image.height, c.image.width}) * 40;  // one camera (front)
  t.semantic = torch::randint(0, 7, {B, T, 1, c.image.height, c.image.width}, torch::kLong);
  return t;
}

}  // namespace dt::test
