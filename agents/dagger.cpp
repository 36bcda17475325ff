#include "agents/dagger.h"

#include <cmath>
#include <stdexcept>

namespace dt {

DaggerMix::DaggerMix(Agent& expert, Agent& learner, const DaggerOptions& opt, double tick_s)
    : expert_(expert), learner_(learner), opt_(opt), tick_s_(tick_s), rng_(opt.seed ^ 0xda66e7ULL) {
  if (!(opt.share >= 0 && opt.share <= 1))
    throw std::invalid_argument("learner share must be in [0, 1]");
  if (!(opt.min_s > 0 && opt.max_s >= opt.min_s && tick_s > 0))
    throw std::invalid_argument("learner segments: bad length");
}

VehicleControl DaggerMix::act(const World& world, int vehicle) {
  intended_ = expert_.act(world, vehicle);
  const VehicleControl learned = learner_.act(world, vehicle);
  if (left_ == 0) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    learner_on_ = u(rng_) < opt_.share;
    const double len_s = opt_.min_s + (opt_.max_s - opt_.min_s) * u(rng_);
    left_ = std::max(1, static_cast<int>(std::lround(len_s / tick_s_)));
  }
  --left_;
  ++ticks_;
  if (learner_on_) ++learner_ticks_;
  applied_ = learner_on_ ? learned : intended_;
  if (!learner_on_) learner_.drove(applied_);
  return applied_;
}

}  // namespace dt
