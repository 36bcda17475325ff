// What `imagine` asks of a driving agent's world model (docs/evaluation.md,
// "Imagination against the branches"): from its belief at a model step,
// predict the BEV of the steps ahead if the car takes given actions, without
// observing and without changing that belief; and say which actions it would
// take itself. The simulator forks the episode, drives each action sequence
// and sets the true BEV beside the predicted one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

namespace dt {

// MILE's action: acceleration in [-1, 1] (< 0 brakes), steering in [-1, 1].
struct ModelAction {
  double acceleration = 0, steering = 0;
};

// Ticks of `tick_s` in one step of a model at `hz` (at least one).
inline int ticksPerModelStep(double tick_s, double hz) {
  return std::max(1, static_cast<int>(std::lround(1.0 / (tick_s * hz))));
}

// One class per pixel (bevClassMap's convention, world/bev.h), size x size.
using ClassMap = std::vector<uint8_t>;

class WorldModel {
 public:
  virtual ~WorldModel() = default;
  virtual double modelHz() const = 0;  // its steps per simulated second
  virtual int bevSize() const = 0;     // the side of its class maps
  // Whether the agent's last act() was a model step: `imagine` forks just
  // after one, so that each action of a branch is held for one model step.
  virtual bool stepped() const = 0;
  // The class maps of the next actions.size() model steps if the car takes
  // `actions` (one a step, the first from now); the belief stays as it was.
  virtual std::vector<ClassMap> imagine(const std::vector<ModelAction>& actions) = 0;
  // The vehicles' instances of the last imagine(), one per step, as FIERY
  // predicts them (learning/data/vpq.h): a centre heatmap (size x size, in
  // [0, 1]) and offsets (2 x size x size: rows, then columns; pixels from a
  // pixel to its centre). None for a model without them: `imagine` then
  // takes the connected components of its vehicle pixels as its instances.
  struct Instances {
    std::vector<float> centre, offset;
  };
  virtual std::vector<Instances> imaginedInstances() const { return {}; }
  // The actions the model would take itself over `steps` model steps,
  // rolled out in imagination from its belief (its own plan).
  virtual std::vector<ModelAction> plan(int steps) = 0;
  // Whether plan() is there (a Python model may leave it out: no `own` branch).
  virtual bool plans() const { return true; }
  // A privileged model (the tests' oracle) may drive the simulator: before
  // each fork, `imagine` hands it a function that drives a branch of the
  // episode with `actions` and returns the true class maps at its size.
  using Simulate = std::function<std::vector<ClassMap>(const std::vector<ModelAction>&)>;
  virtual void offerSimulator(const Simulate& /*simulate*/) {}
};

}  // namespace dt
