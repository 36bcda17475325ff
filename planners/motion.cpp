#include "planners/motion.h"

#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/ReedsSheppStateSpace.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <atomic>
#include <chrono>

#include "world/util/input_error.h"

namespace dt {

namespace ob = ompl::base;
namespace og = ompl::geometric;
namespace oc = ompl::control;

namespace {

// Uniform SE(2) sampling from a generator seeded per plan: OMPL's global seed
// can be set only before its first generator exists, so without this two
// plans in one process would not repeat.
class SeededSE2Sampler : public ob::StateSampler {
 public:
  SeededSE2Sampler(const ob::StateSpace* space, std::uint_fast32_t seed) : ob::StateSampler(space) {
    rng_.setLocalSeed(seed);
    b_ = space->as<ob::SE2StateSpace>()->getBounds();
  }
  void sampleUniform(ob::State* s) override {
    auto* se = s->as<ob::SE2StateSpace::StateType>();
    // Draws in separate statements: the order of a call's arguments is
    // unspecified (GCC and clang differ). y first, as GCC always drew it.
    const double y = rng_.uniformReal(b_.low[1], b_.high[1]);
    const double x = rng_.uniformReal(b_.low[0], b_.high[0]);
    se->setXY(x, y);
    se->setYaw(rng_.uniformReal(-kPi, kPi));
  }
  void sampleUniformNear(ob::State* s, const ob::State* near, double d) override {
    auto* se = s->as<ob::SE2StateSpace::StateType>();
    const auto* n = near->as<ob::SE2StateSpace::StateType>();
    const double dy = rng_.uniformReal(-d, d), dx = rng_.uniformReal(-d, d);  // y first
    se->setXY(std::clamp(n->getX() + dx, b_.low[0], b_.high[0]),
              std::clamp(n->getY() + dy, b_.low[1], b_.high[1]));
    se->setYaw(wrapAngle(n->getYaw() + rng_.uniformReal(-d, d)));
  }
  void sampleGaussian(ob::State* s, const ob::State* mean, double sd) override {
    auto* se = s->as<ob::SE2StateSpace::StateType>();
    const auto* m = mean->as<ob::SE2StateSpace::StateType>();
    const double y = rng_.gaussian(m->getY(), sd), x = rng_.gaussian(m->getX(), sd);  // y first
    se->setXY(std::clamp(x, b_.low[0], b_.high[0]), std::clamp(y, b_.low[1], b_.high[1]));
    se->setYaw(wrapAngle(rng_.gaussian(m->getYaw(), sd)));
  }

 private:
  ob::RealVectorBounds b_{2};
};

// Uniform controls within the control space's bounds, seeded per plan.
class SeededControlSampler : public oc::ControlSampler {
 public:
  SeededControlSampler(const oc::ControlSpace* space, std::uint_fast32_t seed)
      : oc::ControlSampler(space) {
    rng_.setLocalSeed(seed);
  }
  void sample(oc::Control* c) override {
    const auto& b = space_->as<oc::RealVectorControlSpace>()->getBounds();
    double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
    for (size_t i = 0; i < b.low.size(); ++i) u[i] = rng_.uniformReal(b.low[i], b.high[i]);
  }
};

// A planner whose own generator (goal bias, control durations) is seeded per
// plan as well, for the planners that expose it to subclasses.
template <class Planner, class SI>
std::shared_ptr<Planner> seededPlanner(const SI& si, std::uint_fast32_t seed) {
  struct Seeded : Planner {
    Seeded(const SI& si, std::uint_fast32_t seed) : Planner(si) { this->rng_.setLocalSeed(seed); }
  };
  return std::make_shared<Seeded>(si, seed);
}

}  // namespace

const std::vector<std::string>& motionPlanners() {
  static const std::vector<std::string> p{"rrtconnect", "rrtstar", "bitstar", "prmstar", "sst"};
  return p;
}

std::string validMotionPlanners() {
  std::string s;
  for (const auto& p : motionPlanners()) s += (s.empty() ? "" : ", ") + p;
  return s;
}

namespace {

ob::RealVectorBounds boundsOf(const MotionRequest& req) {
  ob::RealVectorBounds b(2);
  b.setLow(0, req.lo.x());
  b.setLow(1, req.lo.y());
  b.setHigh(0, req.hi.x());
  b.setHigh(1, req.hi.y());
  return b;
}

// The work a plan has done: state validity checks, counted by the checker
// (atomic: prmstar checks from two threads).
using Checks = std::atomic<long>;

// Stops once req.max_checks validity checks are spent (when set) or at the
// wall-clock budget, whichever comes first. The planners look at it between
// iterations, and each iteration's checks depend only on the request and the
// seed, so a plan that stops on its checks repeats on any machine at any load.
ob::PlannerTerminationCondition budgetOf(const MotionRequest& req, const Checks& checks) {
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(req.time_budget_s);
  const long limit = req.max_checks;
  return ob::PlannerTerminationCondition([&checks, limit, deadline] {
    return (limit > 0 && checks.load() >= limit) || std::chrono::steady_clock::now() >= deadline;
  });
}

ob::StateValidityCheckerFn validityOf(const MotionRequest& req, const ob::SpaceInformationPtr& si,
                                      Checks& checks) {
  auto valid = req.valid;
  // The checker is stored in `si`: holding `si` itself would be a cycle of
  // shared pointers that never frees the planner's space (LeakSanitizer).
  const ob::SpaceInformation* space = si.get();
  return [valid, space, &checks](const ob::State* s) {
    ++checks;
    if (!space->satisfiesBounds(s)) return false;
    const auto* se = s->as<ob::SE2StateSpace::StateType>();
    return valid(Pose2{Vec2(se->getX(), se->getY()), se->getYaw()});
  };
}

// A solution path as poses every ~0.5 m.
void takePath(og::PathGeometric& p, MotionPlan& plan) {
  p.interpolate(std::max<unsigned>(2, static_cast<unsigned>(std::ceil(p.length() / 0.5)) + 1));
  for (size_t i = 0; i < p.getStateCount(); ++i) {
    const auto* se = p.getState(i)->as<ob::SE2StateSpace::StateType>();
    plan.path.push_back({Vec2(se->getX(), se->getY()), se->getYaw()});
  }
  plan.length = p.length();
}

// OMPL 1.5's SST deletes its witnesses without freeing their state and
// control (Motion has no destructor), 32 bytes a witness for every plan;
// this frees them first.
struct SstFreeingWitnesses : oc::SST {
  using oc::SST::SST;
  ~SstFreeingWitnesses() override { freeWitnesses(); }
  void clear() override {
    freeWitnesses();
    oc::SST::clear();
  }
  void freeWitnesses() {
    if (!witnesses_) return;
    std::vector<Motion*> ws;
    witnesses_->list(ws);
    for (Motion* w : ws) {
      if (w->state_) si_->freeState(w->state_);
      if (w->control_) siC_->freeControl(w->control_);
      w->state_ = nullptr;
      w->control_ = nullptr;
    }
  }
};

// SST in control space: a kinematic bicycle (wheelbase from the turning
// radius at full lock) driven forwards at 1-5 m/s with steering within its
// lock, each control held for 0.2-1 s. Forward only by construction.
MotionPlan planSst(const MotionRequest& req) {
  auto space = std::make_shared<ob::SE2StateSpace>();
  space->setBounds(boundsOf(req));
  auto cspace = std::make_shared<oc::RealVectorControlSpace>(space, 2);
  const double lock = 0.45, wheelbase = req.turning_radius * std::tan(lock);
  ob::RealVectorBounds cb(2);
  cb.setLow(0, 1.0);
  cb.setHigh(0, 5.0);
  cb.setLow(1, -lock);
  cb.setHigh(1, lock);
  cspace->setBounds(cb);
  oc::SimpleSetup ss(cspace);
  const auto si = ss.getSpaceInformation();
  Checks checks{0};
  ss.setStateValidityChecker(validityOf(req, si, checks));
  ss.setStatePropagator(
      [wheelbase](const ob::State* from, const oc::Control* c, double dt, ob::State* to) {
        const auto* s = from->as<ob::SE2StateSpace::StateType>();
        const double* u = c->as<oc::RealVectorControlSpace::ControlType>()->values;
        double x = s->getX(), y = s->getY(), yaw = s->getYaw();
        const int steps = std::max(1, static_cast<int>(std::ceil(dt / 0.05)));
        const double h = dt / steps;
        for (int i = 0; i < steps; ++i) {
          x += u[0] * std::cos(yaw) * h;
          y += u[0] * std::sin(yaw) * h;
          yaw += u[0] / wheelbase * std::tan(u[1]) * h;
        }
        auto* t = to->as<ob::SE2StateSpace::StateType>();
        t->setXY(x, y);
        t->setYaw(wrapAngle(yaw));
      });
  si->setPropagationStepSize(0.1);
  si->setMinMaxControlDuration(2, 10);
  ob::ScopedState<ob::SE2StateSpace> start(space), goal(space);
  start->setXY(req.start.p.x(), req.start.p.y());
  start->setYaw(wrapAngle(req.start.yaw));
  goal->setXY(req.goal.p.x(), req.goal.p.y());
  goal->setYaw(wrapAngle(req.goal.yaw));
  // A control planner reaches a region, not a point: 1.5 m (and the heading
  // through SE(2)'s distance, which weighs yaw like metres).
  ss.setStartAndGoalStates(start, goal, std::max(req.goal_tolerance, 1.5));
  const auto seed = static_cast<std::uint_fast32_t>(req.seed);
  auto sst = seededPlanner<SstFreeingWitnesses>(si, seed + 2);
  ss.setPlanner(sst);
  // Seeded state and control sampling: the same request plans the same path.
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* sp) { return std::make_shared<SeededSE2Sampler>(sp, seed); });
  cspace->setControlSamplerAllocator([seed](const oc::ControlSpace* cs) {
    return std::make_shared<SeededControlSampler>(cs, seed + 1);
  });
  MotionPlan plan;
  plan.planner = "sst";
  const auto t0 = std::chrono::steady_clock::now();
  const ob::PlannerStatus status = ss.solve(budgetOf(req, checks));
  plan.checks = checks.load();
  plan.solved = status == ob::PlannerStatus::EXACT_SOLUTION;
  if (plan.solved) {
    og::PathGeometric p = ss.getSolutionPath().asGeometric();
    takePath(p, plan);
  }
  plan.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace

MotionPlan planMotion(const std::string& planner, const MotionRequest& req) {
  if (std::find(motionPlanners().begin(), motionPlanners().end(), planner) ==
      motionPlanners().end())
    throw InputError("unknown planner '" + planner + "'; valid: " + validMotionPlanners());
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  if (planner == "sst") return planSst(req);
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  auto space = std::make_shared<ob::ReedsSheppStateSpace>(req.turning_radius);
  space->setBounds(boundsOf(req));
  og::SimpleSetup ss(space);
  const auto si = ss.getSpaceInformation();
  Checks checks{0};
  ss.setStateValidityChecker(validityOf(req, si, checks));
  // Check motions every ~0.25 m of the workspace.
  const double extent = (req.hi - req.lo).norm();
  si->setStateValidityCheckingResolution(std::clamp(0.25 / std::max(extent, 1.0), 1e-4, 0.05));
  ob::ScopedState<> start(space), goal(space);
  start[0] = req.start.p.x();
  start[1] = req.start.p.y();
  // OMPL's SO(2) bounds are [-pi, pi): a heading of exactly pi (any vehicle
  // driving west) would make the start invalid.
  start[2] = wrapAngle(req.start.yaw);
  goal[0] = req.goal.p.x();
  goal[1] = req.goal.p.y();
  goal[2] = wrapAngle(req.goal.yaw);
  ss.setStartAndGoalStates(start, goal, req.goal_tolerance);
  auto objective = std::make_shared<ob::PathLengthOptimizationObjective>(si);
  // Optimising planners stop once within 20 % of the Reeds-Shepp distance,
  // instead of spending their whole budget (RRT* otherwise never stops early).
  objective->setCostThreshold(ob::Cost(1.2 * space->distance(start.get(), goal.get())));
  ss.setOptimizationObjective(objective);
  const auto seed = static_cast<std::uint_fast32_t>(req.seed);
  if (planner == "rrtconnect") ss.setPlanner(seededPlanner<og::RRTConnect>(si, seed + 2));
  if (planner == "rrtstar") ss.setPlanner(seededPlanner<og::RRTstar>(si, seed + 2));
  if (planner == "bitstar") ss.setPlanner(std::make_shared<og::BITstar>(si));
  if (planner == "prmstar") ss.setPlanner(std::make_shared<og::PRMstar>(si));
  space->setStateSamplerAllocator(
      [seed](const ob::StateSpace* sp) { return std::make_shared<SeededSE2Sampler>(sp, seed); });
  MotionPlan plan;
  plan.planner = planner;
  const auto t0 = std::chrono::steady_clock::now();
  // A goal inside an obstacle cannot be reached, and OMPL's planners would
  // wait (asleep) for a valid goal sample until the clock ran out.
  if (!si->isValid(goal.get())) {
    plan.checks = checks.load();
    plan.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return plan;
  }
  const ob::PlannerStatus status = ss.solve(budgetOf(req, checks));
  plan.checks = checks.load();
  plan.solved = status == ob::PlannerStatus::EXACT_SOLUTION;
  if (plan.solved) {
    // Greedy shortcutting (deterministic, unlike OMPL's randomised simplifier):
    // from each kept state jump to the farthest one a valid motion reaches.
    const og::PathGeometric& raw = ss.getSolutionPath();
    og::PathGeometric p(si);
    size_t i = 0;
    const size_t n = raw.getStateCount();
    p.append(raw.getState(0));
    while (i + 1 < n) {
      size_t j = n - 1;
      while (j > i + 1 && !si->checkMotion(raw.getState(i), raw.getState(j))) --j;
      p.append(raw.getState(j));
      i = j;
    }
    takePath(p, plan);
  }
  plan.plan_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return plan;
}

}  // namespace dt
