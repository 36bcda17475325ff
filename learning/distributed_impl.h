// The torch side of learning/distributed.h, for learning/'s sources.
#pragma once

#include <torch/torch.h>

#include "learning/distributed.h"

namespace dt::mile {

struct DataParallel::Impl {
  virtual ~Impl() = default;
  // Every rank's tensors summed in place, then divided by the ranks: the
  // gradients of the given parameters, packed into buckets of about
  // `bucket_bytes`, each bucket's allreduce in flight while the next is packed.
  // A parameter without a gradient counts as zeros (ranks must agree on the layout).
  virtual void averageGradients(const std::vector<torch::Tensor>& params,
                                size_t bucket_bytes = size_t(25) << 20) = 0;
  // `t` (any shape, float) averaged over the ranks, in place.
  virtual void average(torch::Tensor& t) = 0;
  // Rank 0's values of the tensors, into every rank's, in place.
  virtual void broadcast(std::vector<torch::Tensor> tensors) = 0;
  virtual void barrier() = 0;
  // Summed over the ranks, differentiably: the backward sums the gradients
  // over the ranks too (the sync batch norm's statistics).
  virtual torch::Tensor sumAcrossRanks(const torch::Tensor& t) = 0;
};

}  // namespace dt::mile
