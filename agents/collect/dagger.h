// DAgger-style collection (Ross et al. 2011, "A reduction of imitation
// learning and structured prediction to no-regret online learning"): a
// learned driver drives part of the time, in segments, while the expert
// computes its control every tick and the dataset records the expert's. The
// learner's own failure states (creeping at a green light, drifting off its
// lane) then come with the expert's correction, which a dataset of the
// expert's driving never holds.
#pragma once

#include <cstdint>
#include <random>

#include "agents/agent.h"

namespace dt {

struct DaggerOptions {
  double share = 0.5;  // expected share of ticks the learner drives, in [0, 1]
  double min_s = 2.0;  // segment length, uniform in [min_s, max_s]
  double max_s = 6.0;
  uint64_t seed = 0;
  // The expert takes over (for the rest of the segment) when the learner is
  // driving and a vehicle or walker in its path ahead is nearer than this
  // gap plus a second at the ego's speed, bumper to bumper; 0 = never. A
  // forward-only car that has crept into a parked car cannot get out, so
  // without it a DAgger round fills with frames pressed against one (whose
  // every label is "wait"); a takeover at 4 m leaves the expert room to
  // pull out (agents/expert.h).
  double takeover_gap = 0.0;
};

// Drives with `learner` or `expert` in segments; each segment's driver is
// the learner with probability `share`. Both act every tick (the expert's
// planner and the learner's recurrent state follow the whole episode, and
// the learner is told the expert's control when the expert drove:
// Agent::drove); intended() is the expert's control of the tick.
// Deterministic for a seed. With takeover_gap, a learner segment ends early
// where the learner is about to run into something.
class DaggerMix : public Demonstration {
 public:
  DaggerMix(Agent& expert, Agent& learner, const DaggerOptions& opt, double tick_s);
  std::string name() const override { return expert_.name(); }
  VehicleControl act(const World& world, int vehicle) override;
  void keepView() override { learner_.keepView(); }
  const AgentView* belief() const override { return learner_.belief(); }

  const VehicleControl& intended() const override { return intended_; }
  double steerOffset() const override { return applied_.steer - intended_.steer; }
  bool learnerDriving() const { return learner_on_; }
  uint64_t ticks() const { return ticks_; }
  uint64_t learnerTicks() const { return learner_ticks_; }
  uint64_t takeovers() const { return takeovers_; }

 private:
  Agent &expert_, &learner_;
  DaggerOptions opt_;
  double tick_s_;
  std::mt19937_64 rng_;
  VehicleControl intended_, applied_;
  bool learner_on_ = false;
  int left_ = 0;  // ticks left in the segment
  uint64_t ticks_ = 0, learner_ticks_ = 0, takeovers_ = 0;
};

}  // namespace dt
