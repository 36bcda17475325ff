// The MILE model: observation encoder, RSSM, BEV (and optional image)
// decoder and policy, wired as the thesis's chapter "Learning a World Model and
// a Driving Policy": trained on sequences, run one recurrent step at a time when
// driving, and rolled forward on its own actions to imagine futures.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "learning/model/mile_modules.h"

namespace dt::mile {

// BEV decoder heads at bev_decoder.outputSize(): class logits (8), the
// instance centre heatmap (1, sigmoid) and offsets to it (2, label pixels).
struct BevPrediction {
  Tensor logits, centre, offset;
};

// Everything one sequence gives the losses; leading dimensions (B, T).
struct MileOutput {
  Tensor action;         // (B, T, 2) in [-1, 1]: acceleration, steering
  BevPrediction bev;     // undefined with no_segmentation
  Tensor image;          // (B, T, 3, H, W) of camera 0; only with an image decoder
  Gaussian prior, post;  // (B, T, state); undefined with single_frame
  Tensor h, s;           // (B, T, hidden) and (B, T, state), the states the heads read
  Tensor x;              // (B, T, embedding): x_t, the encoder's output
  // (B, T, R): what the policy reads beside [h_t, s_t]: x_t (policy.reads_embedding)
  // then the lifted head's window (policy.reads_lifted); undefined with neither.
  Tensor read;
  Tensor depth;   // (B, T, N, D, H/8, W/8) depth logits; only with loss.depth > 0
  Tensor lifted;  // (B, T, classes, G, G) lifted grid's class logits; only with loss.lifted > 0
  // (B, T, N, kCameraClasses, H/8, W/8) the image features' class logits; only with
  // loss.camera_segmentation > 0
  Tensor camera;
  // Only with loss.obstacle_gap > 0, (B, T): the gap head's logit that a
  // vehicle or walker is in the lane ahead, and its distance to the nearest
  // one over kObstacleAheadTo, in [0, 1] (learning/losses.h)
  Tensor obstacle_logit, gap;
};

// The recurrent state carried from one control step to the next.
struct MileState {
  Tensor h, s, action;  // (B, hidden), (B, state), (B, 2); undefined before the first step
  Tensor x;             // (B, embedding): the last observation's x_t
  Tensor read;          // (B, R): the last observation's read (MileOutput::read)
};

// Futures imagined from a state: (B, samples, steps, ...).
struct Imagination {
  Tensor action;
  BevPrediction bev;
};

class MileModelImpl : public torch::nn::Module {
 public:
  explicit MileModelImpl(const MileConfig& c);

  // obs with leading dimensions (B, T) (intrinsics and extrinsics may be
  // (B, N, ...) for the whole sequence), the expert's actions (B, T, 2), which
  // the transition reads unless rssm.own_actions feeds it the policy's output.
  // Training mode samples s_t from the posterior, or with observation dropout
  // from the prior; eval mode takes the posterior mean.
  MileOutput forward(const Observation& obs, const Tensor& action);

  // One control step from observations with leading dimension B: updates
  // `state` (zeros before the first step) and returns its action (B, 2).
  Tensor step(const Observation& obs, MileState& state);

  // One control step without an observation: s from the prior's mean (driving
  // in imagination). `state` must have seen a step() before.
  Tensor imagineStep(MileState& state);

  // From the states (B, hidden) and (B, state): `samples` futures of `steps`,
  // each action from the policy and each s from the prior. With
  // policy.reads_embedding or reads_lifted the policy also needs `read`
  // (B, R), the last observation's read (MileOutput::read), held through the
  // imagined steps.
  Imagination imagine(const Tensor& h, const Tensor& s, int steps, int samples,
                      const Tensor& read = {});

  // From the states (B, hidden) and (B, state): one future along `actions`
  // (B, steps, 2), each s the prior's mean: what the model expects those
  // actions to do (eval-bev with a file's actions, `imagine`'s branches).
  Imagination imagineWith(const Tensor& h, const Tensor& s, const Tensor& actions);

  // The policy's action from the latent [h_t, s_t] (or single_frame's x_t),
  // with `read` (MileOutput::read) beside it where the policy reads one; any
  // leading dimensions.
  Tensor act(const Tensor& latent, const Tensor& read);

  // policy.reads_lifted: the lifted head's logits (M, classes, G, G) -> the
  // window ahead (M, MileConfig::liftedReadSize()): softmax, the vehicle,
  // pedestrian and red channels, cropped and max-pooled, detached.
  Tensor liftedRead(const Tensor& lifted_logits) const;

  BevPrediction decodeBev(const Tensor& latent);  // (M, L) -> (M, ...)

  // Parameters per component, the thesis's table order, then "total".
  std::vector<std::pair<std::string, int64_t>> parameterCounts() const;

  const MileConfig& config() const { return config_; }

  ObservationEncoder encoder{nullptr};
  Rssm rssm{nullptr};                 // not with single_frame
  StyleDecoder bev_decoder{nullptr};  // not with no_segmentation
  StyleDecoder image_decoder{nullptr};
  Policy policy{nullptr};
  // Not MILE (loss.lifted > 0): 3x3 conv, LeakyReLU, 1x1 conv from the lifted
  // grid's C_e channels to the BEV classes.
  torch::nn::Sequential lifted_head{nullptr};
  // Not MILE (loss.camera_segmentation > 0): the same shape of head from the
  // image encoder's C_e channels to the camera classes.
  torch::nn::Sequential camera_head{nullptr};
  // Not MILE (loss.obstacle_gap > 0): Linear, LeakyReLU, Linear from what the
  // policy reads to two numbers: MileOutput::obstacle_logit, and the gap
  // (MileOutput::gap) after a sigmoid.
  torch::nn::Sequential gap_head{nullptr};

 private:
  // MileOutput::read from x_t (..., embedding) and the lifted head's logits
  // (..., classes, G, G), undefined where the policy reads neither.
  Tensor policyRead(const Tensor& x, const Tensor& lifted_logits) const;
  // What the policy (and the gap head) reads: the latent, then `read` where
  // the policy reads one.
  Tensor policyInput(const Tensor& latent, const Tensor& read) const;

  MileConfig config_;
};
TORCH_MODULE(MileModel);

// Flattens the leading (B, T) of a sequence's observation into B T frames;
// intrinsics/extrinsics given per sequence (B, N, ...) are repeated over T.
Observation flattenTime(const Observation& obs);
// Step t of a (B, T, ...) tensor that may be undefined (MileOutput::read of a
// policy that reads nothing beside [h_t, s_t]).
inline Tensor stepOf(const Tensor& x, int64_t t) { return x.defined() ? x.select(1, t) : x; }
// Frame t of a (B, T, ...) observation, as step() takes it; geometry given
// once per sequence stays as it is.
Observation frameOf(const Observation& obs, int64_t t);

}  // namespace dt::mile
