// A learned agent's decoded BEV against the ground truth, closed loop: after
// every tick, the agent's belief (AgentView) and the label of the same
// moment, both as one class per pixel at the decoder's size, feed per-class
// intersections and unions (summed over the episode, as eval-bev does
// offline). Steps the agent imagined are also counted on their own.
#pragma once

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/episode.h"
#include "world/town.h"

namespace dt {

struct BevIou {
  std::vector<double> inter, uni;  // per class of bevScoredClasses() (world/bev.h)
  std::vector<double> inter_imagined, uni_imagined;  // ticks whose belief was imagined
  uint64_t ticks = 0, imagined_ticks = 0;
  BevIou();
  void add(const BevIou& o);
  std::vector<double> iou(bool imagined_only = false) const;  // 0 where the union is empty
};

class BevIouSink : public EpisodeSink {
 public:
  BevIouSink(const TownPtr& town, Agent& agent);  // asks the agent to keepView()
  ~BevIouSink() override;
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  const BevIou& result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dt
