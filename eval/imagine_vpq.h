// Vehicles' VPQ for `imagine` (eval/imagine.h): each fork's imagined steps of
// one branch against the true steps of that branch, as one sequence of
// FIERY's Video Panoptic Quality (learning/data/vpq.h, which eval-bev uses).
// The true instances are the label's own (one per actor), pooled to the
// model's grid; a model's are its centre heatmap and offsets where it
// predicts them, else the connected components of its vehicle pixels.
#pragma once

#include <nlohmann/json.hpp>
#include <vector>

#include "agents/world_model.h"
#include "learning/data/vpq.h"
#include "world/bev.h"

namespace dt {

// The vehicles of a label at `size` (which divides kBevSize): a pixel of the
// class map at that size whose class is vehicle belongs to the actor drawn
// last among the vehicle pixels it pools; centres are the centroids.
InstanceMap trueVehicles(const BevLabel& label, const BevInstances& instances, int size);
// A model's vehicles in one imagined class map; `predicted` may be null.
InstanceMap imaginedVehicles(const ClassMap& classes, const WorldModel::Instances* predicted,
                             int size);

// One branch's VPQ over forks, per horizon step: PQ_t of the counts summed
// over forks, with a bootstrap interval over forks.
class BranchVpq {
 public:
  explicit BranchVpq(int horizon) : horizon_(horizon) {}
  // One fork: its imagined and true steps (the shorter sets the length).
  void add(const std::vector<InstanceMap>& imagined, const std::vector<InstanceMap>& truth);
  // Per step {"mean", "n" (forks), "ci95", "instances" (true ones),
  // "imagined" (the model's)}; mean null where no fork had a vehicle either way.
  nlohmann::json toJson() const;

 private:
  int horizon_;
  std::vector<std::vector<VpqAccumulator::Counts>> forks_;
};

}  // namespace dt
