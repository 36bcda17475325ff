#include "agents/expert.h"

#include <algorithm>
#include <cmath>

#include "world/town_catalog.h"

namespace dt {

Expert::Expert(const Town& town, const Route& route, ExpertOptions opt)
    : town_(town), opt_(opt), follower_(town, route, opt.follow) {
  const auto& names = motionPlanners();
  if (std::find(names.begin(), names.end(), opt_.planner) == names.end())
    throw InputError("unknown planner '" + opt_.planner + "'; valid: " + validMotionPlanners());
}

bool Expert::valid(const Pose2& s, const std::vector<Polygon>& obstacles, double half_len,
                   double half_width) const {
  const Polygon fp = orientedRect(s.p, s.yaw, 2 * half_len, 2 * half_width);
  for (const Vec2& c : fp)
    if (!town_.isDrivable(c)) return false;
  // Search the stretch a detour can span: from behind the car to past the
  // horizon and the part where the detour rejoins the route.
  const auto pr = follower_.view().locate(s.p, follower_.progress() + opt_.horizon / 2,
                                          opt_.horizon / 2 + 40.0);
  if (pr.distance > opt_.corridor) return false;
  for (const Polygon& o : obstacles)
    if (polygonsOverlap(fp, o)) return false;
  return true;
}

VehicleControl Expert::act(const World& world, int vehicle) {
  const ActorState me = world.actor(vehicle);
  const Pose2 pose{Vec2(me.position[0], me.position[1]), me.yaw};
  const RouteView& view = follower_.view();
  const double s = follower_.progress();
  // Standing vehicles near the route ahead are obstacles to go round.
  std::vector<Polygon> obstacles;
  std::vector<int> standing;
  double block_s = -1;
  for (const ActorState& a : world.snapshot().actors) {
    if (a.id == vehicle || a.kind != ActorKind::Vehicle || std::abs(a.speed) > opt_.standing_speed)
      continue;
    const Vec2 q(a.position[0], a.position[1]);
    if ((q - pose.p).norm() > opt_.horizon + 15) continue;
    const auto qa = view.locate(q, s + opt_.horizon / 2, opt_.horizon / 2 + 15);
    if (qa.s < s - 10 || qa.s > s + opt_.horizon) continue;
    obstacles.push_back(orientedRect(q, a.yaw, 2 * a.extent[0] + 2 * opt_.clearance,
                                     2 * a.extent[1] + 2 * opt_.clearance));
    standing.push_back(a.id);
    if (qa.s > s && std::abs(qa.d) < a.extent[1] + me.extent[1] + 0.3 &&
        (block_s < 0 || qa.s < block_s))
      block_s = qa.s;
  }
  // Keep a detour while every state left on it is still valid.
  if (!detour_.empty()) {
    const auto dp = detour_.project(pose.p);
    bool ok = dp.s < detour_.length() - 1.5;
    for (double a = dp.s; ok && a < detour_.length(); a += 1.0)
      ok = valid(detour_.poseAt(a), obstacles, me.extent[0], me.extent[1]);
    if (!ok) detour_ = Polyline();
  }
  // Blocked ahead and no detour: plan one from here to past the obstacle.
  if (wait_ > 0) --wait_;
  if (detour_.empty() && block_s > 0 && block_s - s < opt_.horizon && wait_ == 0) {
    const double goal_s = std::min(view.length() - 1.0, block_s + 12.0);
    MotionRequest req;
    req.start = pose;
    req.goal = view.path().poseAt(goal_s);
    const Vec2 lo = pose.p.cwiseMin(req.goal.p) - Vec2(opt_.corridor + 5, opt_.corridor + 5);
    const Vec2 hi = pose.p.cwiseMax(req.goal.p) + Vec2(opt_.corridor + 5, opt_.corridor + 5);
    req.lo = lo;
    req.hi = hi;
    req.turning_radius =
        vehicleBlueprints()[static_cast<size_t>(me.blueprint)].wheelbase / std::tan(0.45);
    req.time_budget_s = opt_.time_budget_s;
    req.seed = 1 + plans_++;
    const double hl = me.extent[0], hw = me.extent[1];
    req.valid = [this, &obstacles, hl, hw](const Pose2& st) {
      return valid(st, obstacles, hl, hw);
    };
    const MotionPlan plan = planMotion(opt_.planner, req);
    plan_times_.push_back(plan.plan_time_s);
    if (!plan.solved)
      wait_ = opt_.retry_ticks;  // no way round now: wait behind it, try again later
    if (plan.solved) {
      std::vector<Vec2> pts;
      for (const Pose2& p : plan.path) pts.push_back(p.p);
      // Join the route again after the goal so pure pursuit looks ahead smoothly.
      for (double a = goal_s + 1.0; a < std::min(view.length(), goal_s + 15.0); a += 1.0)
        pts.push_back(view.path().pointAt(a));
      detour_ = Polyline(pts);
      avoided_ = standing;
    }
  }
  if (detour_.empty()) {
    follower_.setDetour(nullptr, {});  // no way round: the speed plan stops behind it
  } else {
    follower_.setDetour(&detour_, avoided_);
  }
  return follower_.act(world, vehicle);
}

}  // namespace dt
