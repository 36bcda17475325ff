// Every MILE loss, in one place, with the thesis's weights from MileConfig.loss:
//   action           L1 (Laplace) of (acceleration, steering), weight loss.action;
//                    frames with an obstacle ahead weigh loss.action_obstacle_weight
//                    times as much (1 = MILE; not MILE otherwise)
//   bev_segmentation top-k weighted cross-entropy, weight loss.segmentation
//   bev_centre       L2 of the instance centre heatmap, weight loss.instance * loss.centre
//   bev_offset       L1 of the offsets inside instances, weight loss.instance * loss.offset
//   kl               KL(posterior || prior) with KL balancing, weight loss.kl
//   image            L1 of camera 0's reconstruction, weight loss.image (0: not built)
//   depth            KL of each feature cell's depth histogram to the lifting's
//                    depth distribution, weight loss.depth (0: not built; not MILE)
//   bev_lifted       the segmentation loss of the lifted grid's own head, labels
//                    max-pooled to the grid, weight loss.lifted (0: not built; not MILE)
//   camera_segmentation weighted cross-entropy of the image encoder's class
//                    logits, upsampled to the image, against the cameras' semantic
//                    classes, weight loss.camera_segmentation (0: not built; not MILE)
//   obstacle_ahead   binary cross-entropy of the gap head's logit that a vehicle
//                    or walker is in the lane ahead (obstacleAheadFrames), and
//   obstacle_gap     L1 of its distance to the nearest one (obstacleAheadGap)
//                    over the frames with one; each weight loss.obstacle_gap
//                    (0: not built; not MILE)
// Each term is returned unweighted with its weight; total = sum of weight * value.
//
// BEV labels are bit-packed (bit k = class k, classes overlap, world/bev.h);
// the segmentation loss is a softmax over one class per pixel: the highest set
// bit (so red light > ... > pedestrian > vehicle > lane marking > road >
// background), the order in which MILE paints its labels.
//
// Internal to learning/: includes libtorch (see mile_modules.h).
#pragma once

#include <string>
#include <vector>

#include "learning/model/mile_model.h"

namespace dt::mile {

// Targets at the label's resolution (bev.size), leading dimensions (B, T).
struct Targets {
  Tensor action;         // (B, T, 2)
  Tensor bev;            // (B, T, S, S) int64 class per pixel (bevClassFromBits)
  Tensor centre;         // (B, T, 1, S, S) in [0, 1]
  Tensor offset;         // (B, T, 2, S, S) label pixels
  Tensor instance_mask;  // (B, T, 1, S, S) 1 inside an instance, else 0
  Tensor image;          // (B, T, 3, H, W) camera 0 in [0, 1]; only for the image loss
  Tensor depth;          // (B, T, N, H, W) metres along the optical axis; only for loss.depth
  Tensor semantic;       // (B, T, N, H, W) int64 camera class; only for loss.camera_segmentation
};

struct LossTerm {
  std::string name;
  double weight = 0;
  Tensor value;  // scalar, unweighted
};

struct Losses {
  std::vector<LossTerm> terms;
  Tensor total;
  // The share of the batch's frames with an obstacle ahead (scalar; defined
  // only when loss.action_obstacle_weight != 1).
  Tensor obstacle_frames;
  const LossTerm* find(const std::string& name) const;
};

// All terms the configuration builds (no_segmentation drops the BEV terms;
// single_frame and no_kl the KL). Targets larger than the decoder's output are
// downsampled to it (downsampleTargets).
Losses mileLosses(const MileConfig& c, const MileOutput& out, const Targets& targets);

// uint8 bit-packed labels (any shape) -> int64 class of the highest set bit.
Tensor bevClassFromBits(const Tensor& bits);

// Labels of S x S pixels to (S / factor) x (S / factor): class = the highest
// in each block (max pool, the same rule as bevClassFromBits), centre = the
// block's peak, mask = any pixel of an instance, offset = the mean over the
// block's instance pixels, in the coarse pixels.
Targets downsampleTargets(const Targets& t, int factor);
// The class map alone, (B, T, S, S) int64 -> (B, T, S / factor, S / factor),
// by the same rule (for a head that reads no instance labels).
Tensor downsampleBev(const Tensor& bev, int factor);

// The parts. Reductions: mean over every leading dimension.
// L1 summed over the action's 2 components.
Tensor actionLoss(const Tensor& pred, const Tensor& target);
// The same with a weight per frame (B, T): sum(w L1) / sum(w).
Tensor actionLoss(const Tensor& pred, const Tensor& target, const Tensor& frame_weight);

// Frames whose label has a vehicle or pedestrian in the ego's lane ahead:
// a pixel of either class between kObstacleAheadFrom and kObstacleAheadTo
// metres ahead of the ego's centre and within kObstacleHalfWidth of its heading
// line. `bev` (B, T, S, S) int64 classes in the label frame of `c.bev`; (B, T)
// float, 1 or 0. The corridor is straight: on a bend it looks past the lane.
constexpr double kObstacleAheadFrom = 3.0, kObstacleAheadTo = 25.6, kObstacleHalfWidth = 2.0;
Tensor obstacleAheadFrames(const MileConfig& c, const Tensor& bev);
// The same corridor's nearest obstacle: the distance from the ego's centre to
// the nearest pixel row of the corridor with a vehicle or pedestrian pixel,
// over kObstacleAheadTo; 1 where the corridor is empty. (B, T) float in [0, 1].
Tensor obstacleAheadGap(const MileConfig& c, const Tensor& bev);
// logits (M, C, H, W), target (M, H, W): per pixel w[y] * -log softmax_y, then
// the mean of each frame's top `top_k` fraction of pixels (at least one).
Tensor topKCrossEntropy(const Tensor& logits, const Tensor& target,
                        const std::vector<double>& class_weights, double top_k);
// Squared error summed over channels, mean over pixels.
Tensor centreLoss(const Tensor& pred, const Tensor& target);
// Absolute error summed over channels, mean over the pixels where mask is 1
// (0 when there are none).
Tensor offsetLoss(const Tensor& pred, const Tensor& target, const Tensor& mask);
// Elementwise KL(q || p) of diagonal Gaussians.
Tensor gaussianKl(const Gaussian& q, const Gaussian& p);
// DreamerV2's balancing: alpha KL(sg(q) || p) + (1 - alpha) KL(q || sg(p)),
// summed over the state, mean over (B, T). Its value is KL(q || p); alpha
// splits the gradient between the prior (alpha) and the posterior.
Tensor balancedKl(const Gaussian& posterior, const Gaussian& prior, double alpha);
// Mean absolute error.
Tensor imageLoss(const Tensor& pred, const Tensor& target);
// logits (M, D, Hf, Wf) over the depth bins centred at min + k * step, depth
// (M, H, W) in metres: each pixel counts for its nearest bin in the feature
// cell (floor(y Hf / H), floor(x Wf / W)) it falls in; pixels outside every
// bin (sky, beyond the last bin, depth 0) count for none. KL(histogram ||
// softmax) averaged over the cells where at least a quarter of the pixels
// are in a bin (0 when there are none).
Tensor depthLoss(const Tensor& logits, const Tensor& depth, double min, double step);

// logits (M, K, Hf, Wf) at the encoder's resolution, classes (M, H, W) int64:
// the logits upsampled bilinearly to H x W, cross-entropy weighted per class
// (one weight per logit channel), the weighted mean over pixels.
Tensor cameraSegmentationLoss(const Tensor& logits, const Tensor& classes,
                              const std::vector<double>& class_weights);

}  // namespace dt::mile
