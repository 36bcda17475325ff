#include <gtest/gtest.h>

#include "planners/motion.h"
#include "world/util/input_error.h"

using namespace dt;

namespace {

// A 60 m two-lane road (y in [-3.5, 3.5]) with a parked car in the right lane
// at x = 30; the vehicle (4.6 x 1.9 m) must keep its footprint on the road and
// 0.3 m off the parked car.
MotionRequest detour(bool blocked = false) {
  MotionRequest r;
  r.start = {Vec2(2, -1.75), 0};
  r.goal = {Vec2(55, -1.75), 0};
  r.lo = Vec2(0, -4);
  r.hi = Vec2(60, 4);
  const Polygon parked = orientedRect(Vec2(30, -1.75), 0, 4.6 + 0.6, blocked ? 7.5 : 1.9 + 0.6);
  r.valid = [parked](const Pose2& s) {
    const Polygon fp = orientedRect(s.p, s.yaw, 4.6, 1.9);
    for (const Vec2& c : fp)
      if (std::abs(c.y()) > 3.5) return false;
    return !polygonsOverlap(fp, parked);
  };
  r.turning_radius = 5.5;
  // Wall-clock budget: 0.5 s left BIT* unsolved once under a loaded ctest
  // (a training beside it); the planners that finish early still do.
  r.time_budget_s = 2.0;
  return r;
}

}  // namespace

TEST(Motion, EveryPlannerDetoursAroundAParkedCar) {
  for (const std::string& name : motionPlanners()) {
    const MotionRequest req = detour();
    const MotionPlan plan = planMotion(name, req);
    ASSERT_TRUE(plan.solved) << name;
    ASSERT_GE(plan.path.size(), 10u) << name;
    EXPECT_LT((plan.path.front().p - req.start.p).norm(), 1e-6) << name;
    // A control-space planner reaches the goal region (1.5 m), not the point.
    EXPECT_LT((plan.path.back().p - req.goal.p).norm(), name == "sst" ? 1.6 : 1.0) << name;
    double y_at_car = -10;
    for (const Pose2& s : plan.path) {
      ASSERT_TRUE(req.valid(s)) << name << " passes through an invalid state at "
                                << s.p.transpose();
      if (std::abs(s.p.x() - 30) < 1.0) y_at_car = std::max(y_at_car, s.p.y());
    }
    EXPECT_GT(y_at_car, 0.0) << name << " did not pass on the left";
    EXPECT_LT(plan.length, 75.0) << name;
    EXPECT_LT(plan.plan_time_s, req.time_budget_s + 0.25) << name;  // stops within its budget
  }
}

TEST(Motion, HeadingsOfPlusOrMinusPiArePlannable) {
  // The same detour mirrored: driving west, the heading is pi (or a hair more
  // after a float round trip), which lies outside OMPL's [-pi, pi) bounds.
  for (double yaw : {kPi, kPi + 1e-6, -kPi}) {
    MotionRequest r = detour();
    r.start = {Vec2(58, 1.75), yaw};
    r.goal = {Vec2(5, 1.75), yaw};
    const Polygon parked = orientedRect(Vec2(30, 1.75), 0, 5.2, 2.5);
    r.valid = [parked](const Pose2& s) {
      const Polygon fp = orientedRect(s.p, s.yaw, 4.6, 1.9);
      for (const Vec2& c : fp)
        if (std::abs(c.y()) > 3.5) return false;
      return !polygonsOverlap(fp, parked);
    };
    EXPECT_TRUE(planMotion("rrtconnect", r).solved) << "yaw " << yaw;
  }
}

TEST(Motion, ABlockedRoadIsRefusedWithinTheBudget) {
  MotionRequest req = detour(true);
  req.time_budget_s = 0.1;
  const MotionPlan plan = planMotion("rrtconnect", req);
  EXPECT_FALSE(plan.solved);
  EXPECT_TRUE(plan.path.empty());
  EXPECT_LT(plan.plan_time_s, 0.3);
}

TEST(Motion, APlanStopsOnItsChecksNotTheClock) {
  MotionRequest req = detour(true);
  req.max_checks = 2000;
  req.time_budget_s = 30.0;  // a cap it must not reach
  const MotionPlan plan = planMotion("rrtconnect", req);
  EXPECT_FALSE(plan.solved);
  EXPECT_GE(plan.checks, 2000);
  EXPECT_LT(plan.checks, 2600);  // one iteration's checks past the limit at most
  EXPECT_LT(plan.plan_time_s, 5.0);
}

TEST(Motion, AChecksBudgetRepeatsEvenWhereTheClockWouldNot) {
  // sst (and the optimising planners) refine until their budget ends: on the
  // clock, how far they get depends on the machine; on checks it does not.
  for (const std::string name : {"sst", "rrtstar", "rrtconnect"}) {
    MotionRequest req = detour();
    req.max_checks = 4000;
    req.time_budget_s = 30.0;
    const MotionPlan a = planMotion(name, req), b = planMotion(name, req);
    EXPECT_EQ(a.solved, b.solved) << name;
    EXPECT_EQ(a.checks, b.checks) << name;
    ASSERT_EQ(a.path.size(), b.path.size()) << name;
    for (size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i].p, b.path[i].p) << name;
  }
}

TEST(Motion, AGoalInsideAnObstacleIsRefusedAtOnce) {
  for (const std::string name : {"rrtconnect", "rrtstar", "bitstar", "prmstar"}) {
    MotionRequest req = detour();
    req.goal = {Vec2(30, -1.75), 0};  // on the parked car
    req.time_budget_s = 5.0;
    const MotionPlan plan = planMotion(name, req);
    EXPECT_FALSE(plan.solved) << name;
    EXPECT_LT(plan.plan_time_s, 1.0) << name;  // not asleep until the cap
  }
}

TEST(Motion, SameSeedSamePath) {
  const MotionPlan a = planMotion("rrtconnect", detour()), b = planMotion("rrtconnect", detour());
  ASSERT_TRUE(a.solved && b.solved);
  ASSERT_EQ(a.path.size(), b.path.size());
  for (size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i].p, b.path[i].p);
}

TEST(Motion, UnknownPlannerNamesTheValidOnes) {
  try {
    planMotion("astar", detour());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("valid: rrtconnect, rrtstar, bitstar, prmstar"),
              std::string::npos);
  }
}
