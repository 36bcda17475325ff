// Future instance prediction quality (FIERY's Video Panoptic Quality), on
// plain arrays: torch-free, so it is tested without a model.
//
// Instances come from a class map, a centre heatmap and offsets, as FIERY
// builds them: centres are the local maxima (in a `nms` x `nms` window) of
// the heatmap above `threshold` on foreground pixels; every foreground pixel
// joins the centre nearest to where its offset points. Identities over time
// link each frame's centres to the previous frame's (nearest first, within
// `link_px`): FIERY warps centres with a predicted flow, which MILE's decoder
// does not have, and our BEV labels store no track ids, so ground truth and
// prediction are linked the same way.
//
// A true positive at step t is a predicted instance with IoU > 0.5 against a
// ground-truth instance whose previous true positive (if any) had the same
// predicted id; a match that switches identity counts as one false positive
// and one false negative. PQ_t = sum of TP IoUs / (TP + FP / 2 + FN / 2),
// each summed over every sequence; VPQ is the mean of PQ_t over the steps
// (FIERY's sum over t, divided by the number of steps).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace dt {

struct InstanceFrame {
  int size = 0;               // S: the maps are S x S, row-major
  std::vector<uint8_t> mask;  // 1 = foreground (e.g. decoded class == vehicle)
  std::vector<float> centre;  // heatmap in [0, 1]
  std::vector<float> offset;  // (2, S, S): row, col pixels from a pixel to its centre
};

struct InstanceMap {
  std::vector<int> id;                         // per pixel: 0 none, else 1..centres.size()
  std::vector<std::array<double, 2>> centres;  // (row, col) of instance id - 1
};

struct VpqOptions {
  double threshold = 0.1;  // centre heatmap
  int nms = 5;             // window side, pixels
  double link_px = 5;      // a centre moves at most this far between steps
  double iou = 0.5;        // a true positive's IoU
};

InstanceMap extractInstances(const InstanceFrame& f, const VpqOptions& o = {});
// The 8-connected components of a mask (S x S) as instances, each centred
// on its centroid: the instances of a model that predicts classes only.
InstanceMap componentInstances(const std::vector<uint8_t>& mask, int size);

class VpqAccumulator {
 public:
  explicit VpqAccumulator(int steps, const VpqOptions& o = {});
  // One sequence: `steps` predicted and ground-truth frames, in time order.
  void add(const std::vector<InstanceFrame>& pred, const std::vector<InstanceFrame>& gt);
  // The same with the instances already made (`imagine`: the label's own, or
  // a model's connected components): ids 1..centres.size() per pixel.
  void add(const std::vector<InstanceMap>& pred, const std::vector<InstanceMap>& gt);
  std::vector<double> pq() const;  // per step
  double vpq() const;              // mean over the steps
  struct Counts {
    double iou_sum = 0, tp = 0, fp = 0, fn = 0;
  };
  const std::vector<Counts>& counts() const { return counts_; }

 private:
  VpqOptions o_;
  std::vector<Counts> counts_;
};

}  // namespace dt
