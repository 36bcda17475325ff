// Steering noise for expert demonstrations (Codevilla et al. 2018, "End-to-end
// driving via conditional imitation learning"): the vehicle drives with short
// triangular steering impulses added to the expert's control, while the
// dataset records the expert's own control. The drift they cause, and the
// expert's correction of it, are the states a learned driver reaches when it
// errs and that a noise-free expert never visits.
#pragma once

#include <cstdint>
#include <random>

#include "agents/agent.h"

namespace dt {

struct SteerNoiseOptions {
  double share = 0.0;  // expected share of ticks inside an impulse, in [0, 0.9]
  double min_s = 0.5;  // impulse length, uniform in [min_s, max_s]
  double max_s = 1.5;
  double min_peak = 0.2;  // peak |steering offset| (control units), uniform, random sign
  double max_peak = 0.5;
  double min_speed = 2.0;  // m/s: no impulse starts slower than this
  uint64_t seed = 0;
};

// Wraps an agent: act() returns the wrapped agent's control with the current
// impulse added to its steering; intended() is the wrapped agent's control
// of the same tick. Deterministic for a seed.
class SteerNoise : public Demonstration {
 public:
  SteerNoise(Agent& inner, const SteerNoiseOptions& opt, double tick_s);
  std::string name() const override { return inner_.name(); }
  VehicleControl act(const World& world, int vehicle) override;
  void keepView() override { inner_.keepView(); }
  const AgentView* belief() const override { return inner_.belief(); }

  const VehicleControl& intended() const override { return intended_; }
  double steerOffset() const override { return offset_; }  // the steering added this tick
  uint64_t ticks() const { return ticks_; }
  uint64_t perturbedTicks() const { return perturbed_; }
  const SteerNoiseOptions& options() const { return opt_; }
  // Forks: the wrapped agent's state, then the impulse and the random stream.
  void saveState(StateWriter& out) const override {
    inner_.saveState(out);
    out(rng_, intended_, offset_, length_, at_, peak_, ticks_, perturbed_);
  }
  void loadState(StateReader& in) override {
    inner_.loadState(in);
    in(rng_, intended_, offset_, length_, at_, peak_, ticks_, perturbed_);
  }

 private:
  Agent& inner_;
  SteerNoiseOptions opt_;
  double tick_s_;
  std::mt19937_64 rng_;
  VehicleControl intended_;
  double offset_ = 0;
  int length_ = 0, at_ = 0;  // the impulse in ticks; at_ = ticks into it
  double peak_ = 0;
  uint64_t ticks_ = 0, perturbed_ = 0;
};

}  // namespace dt
