#include "agents/collect/steer_noise.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace dt {

SteerNoise::SteerNoise(Agent& inner, const SteerNoiseOptions& opt, double tick_s)
    : inner_(inner), opt_(opt), tick_s_(tick_s), rng_(opt.seed ^ 0x5eed5eedULL) {
  if (!(opt.share >= 0 && opt.share <= 0.9))
    throw std::invalid_argument("steering noise share must be in [0, 0.9]");
  if (!(opt.min_s > 0 && opt.max_s >= opt.min_s && tick_s > 0))
    throw std::invalid_argument("steering noise: bad impulse length");
}

VehicleControl SteerNoise::act(const World& world, int vehicle) {
  intended_ = inner_.act(world, vehicle);
  ++ticks_;
  if (length_ == 0 && opt_.share > 0 && world.actor(vehicle).speed >= opt_.min_speed) {
    // Impulses of mean length L ticks start with probability p per free tick,
    // so that the expected busy share L p / (1 + L p) is `share`.
    const double mean_len = 0.5 * (opt_.min_s + opt_.max_s) / tick_s_;
    const double p = opt_.share / ((1.0 - opt_.share) * mean_len);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (u(rng_) < p) {
      const double len_s = opt_.min_s + (opt_.max_s - opt_.min_s) * u(rng_);
      length_ = std::max(2, static_cast<int>(std::lround(len_s / tick_s_)));
      at_ = 0;
      // Separate statements: the operands of * are unsequenced (GCC and
      // clang differ). The magnitude first, as GCC drew it.
      const double magnitude = opt_.min_peak + (opt_.max_peak - opt_.min_peak) * u(rng_);
      peak_ = magnitude * (u(rng_) < 0.5 ? -1.0 : 1.0);
    }
  }
  offset_ = 0;
  if (length_ > 0) {
    // A triangle: up to the peak at the middle of the impulse, back to 0.
    const double x = (at_ + 0.5) / length_;
    offset_ = peak_ * (1.0 - std::abs(2.0 * x - 1.0));
    ++perturbed_;
    if (++at_ == length_) length_ = 0;
  }
  VehicleControl c = intended_;
  c.steer = std::clamp(c.steer + offset_, -1.0, 1.0);
  return c;
}

}  // namespace dt
