#include "agents/collect/dagger.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace dt {

namespace {

// Bumper-to-bumper gap from `me` to the nearest vehicle or walker whose box overlaps
// the ego's lane-wide corridor straight ahead (within 40 m); +inf if none.
double gapAhead(const World& world, const ActorState& me) {
  const double c = std::cos(me.yaw), s = std::sin(me.yaw);
  double best = std::numeric_limits<double>::infinity();
  for (const ActorState& a : world.snapshot().actors) {
    if (a.id == me.id || (a.kind != ActorKind::Vehicle && a.kind != ActorKind::Walker)) continue;
    const double dx = a.position[0] - me.position[0], dy = a.position[1] - me.position[1];
    const double x = c * dx + s * dy, y = -s * dx + c * dy;
    // The other box's reach along and across the ego's heading.
    const double rel = a.yaw - me.yaw;
    const double along =
        std::abs(std::cos(rel)) * a.extent[0] + std::abs(std::sin(rel)) * a.extent[1];
    const double across =
        std::abs(std::sin(rel)) * a.extent[0] + std::abs(std::cos(rel)) * a.extent[1];
    if (x <= 0 || x > 40 || std::abs(y) > across + me.extent[1] + 0.3) continue;
    best = std::min(best, x - along - me.extent[0]);
  }
  return best;
}

}  // namespace

DaggerMix::DaggerMix(Agent& expert, Agent& learner, const DaggerOptions& opt, double tick_s)
    : expert_(expert), learner_(learner), opt_(opt), tick_s_(tick_s), rng_(opt.seed ^ 0xda66e7ULL) {
  if (!(opt.share >= 0 && opt.share <= 1))
    throw std::invalid_argument("learner share must be in [0, 1]");
  if (!(opt.min_s > 0 && opt.max_s >= opt.min_s && tick_s > 0))
    throw std::invalid_argument("learner segments: bad length");
  if (!(opt.takeover_gap >= 0)) throw std::invalid_argument("takeover gap must be >= 0");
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
  if (learner_on_ && opt_.takeover_gap > 0) {
    const ActorState me = world.actor(vehicle);
    if (gapAhead(world, me) < opt_.takeover_gap + std::abs(me.speed) * 1.0) {
      learner_on_ = false;  // the expert drives the rest of this segment
      ++takeovers_;
    }
  }
  --left_;
  ++ticks_;
  if (learner_on_) ++learner_ticks_;
  applied_ = learner_on_ ? learned : intended_;
  if (!learner_on_) learner_.drove(applied_);
  return applied_;
}

}  // namespace dt
