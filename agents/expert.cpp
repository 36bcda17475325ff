#include "agents/expert.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "world/util/input_error.h"

namespace dt {

namespace {
constexpr double kSightBeyondHorizon = 30.0;  // m: vehicles this far past the horizon are looked at
constexpr double kRunOn = 15.0;               // m of route a detour follows past its goal
}  // namespace

Expert::Expert(const Town& town, const Route& route, ExpertOptions opt)
    : town_(town), opt_(opt), follower_(town, route, opt.follow) {
  const auto& names = motionPlanners();
  if (std::find(names.begin(), names.end(), opt_.planner) == names.end())
    throw InputError("unknown planner '" + opt_.planner + "'; valid: " + validMotionPlanners());
}

bool Expert::valid(const Pose2& s, const std::vector<Polygon>& obstacles,
                   const std::vector<Polygon>& predicted, double half_len,
                   double half_width) const {
  const Polygon fp = orientedRect(s.p, s.yaw, 2 * half_len, 2 * half_width);
  for (const Vec2& c : fp)
    if (!town_.isDrivable(c)) return false;
  // Search the stretch a detour can span: from behind the car to past the
  // last blocker in sight and the part where the detour rejoins the route.
  const double reach = opt_.horizon + kSightBeyondHorizon + opt_.rejoin_m + kRunOn;
  const auto pr =
      follower_.view().locate(s.p, follower_.progress() + reach / 2 - 5.0, reach / 2 + 5.0);
  if (pr.distance > opt_.corridor) return false;
  for (const Polygon& o : obstacles)
    if (polygonsOverlap(fp, o)) return false;
  for (const Polygon& o : predicted)
    if (polygonsOverlap(fp, o)) return false;
  return true;
}

Polyline Expert::pullOut(const Pose2& from, double radius, double ahead, const Pose2& rejoin,
                         const std::vector<Polygon>& obstacles,
                         const std::vector<Polygon>& predicted, double half_len, double half_width,
                         double lead) const {
  const double k = 1.0 / radius;
  for (double side : {1.0, -1.0})  // out to the left first (the far lane), then the right
    for (double theta = 0.3; theta <= 1.0 + 1e-9; theta += 0.1) {
      const double out = 2 * radius * std::sin(theta);  // length along the heading of the S
      const double straight = std::max(0.0, lead - out);
      const Vec2 o = from.p + straight * unitFromHeading(from.yaw);
      Polyline p = Polyline::arc(o, from.yaw, side * k, theta * radius);
      if (straight > 0.5) {
        Polyline q = Polyline::line(from.p, o);
        q.append(p);
        p = q;
      }
      const Vec2 a = p.points().back();
      p.append(Polyline::arc(a, from.yaw + side * theta, -side * k, theta * radius));
      const Vec2 b = p.points().back();
      // Parallel to the start heading until past the blocker, then back in.
      const double along = std::max(1.0, ahead - straight - out);
      const Vec2 c = b + along * unitFromHeading(from.yaw);
      p.append(Polyline::line(b, c));
      p.append(Polyline::transition({c, from.yaw}, rejoin));
      bool ok = true;
      for (double s = 0; ok && s < p.length(); s += 0.5)
        ok = valid(p.poseAt(s), obstacles, predicted, half_len, half_width);
      if (ok) return p;
    }
  return Polyline();
}

// Standing vehicles near the route are obstacles; moving ones that do not go
// our way (oncoming, crossing) and walkers add their predicted footprints
// when a detour is planned. Also counts how long each vehicle in sight has
// stood (so one seen standing from afar is known to block by the time the
// ego reaches it).
Expert::Surroundings Expert::look(const World& world, int vehicle, const ActorState& me,
                                  const Pose2& pose) {
  const RouteView& view = follower_.view();
  const double s = follower_.progress();
  Surroundings out;
  std::map<int, int> still;
  const Snapshot snap = world.snapshot();
  for (const ActorState& a : snap.actors) {
    if (a.id == vehicle) continue;
    const Vec2 q(a.position[0], a.position[1]);
    const double dist = (q - pose.p).norm();
    if (a.kind == ActorKind::Vehicle && dist < 100 && std::abs(a.speed) <= opt_.standing_speed)
      still[a.id] = standing_ticks_.count(a.id) ? standing_ticks_.at(a.id) + 1 : 1;
    if (dist > opt_.horizon + kSightBeyondHorizon) continue;
    const auto qa = view.locate(q, s + opt_.horizon / 2, opt_.horizon / 2 + kSightBeyondHorizon);
    const Vec2 vel(a.velocity[0], a.velocity[1]);
    if (a.kind == ActorKind::Walker) {
      for (double t = 0; t <= 3.0; t += 0.5)
        out.predicted.push_back(
            orientedRect(q + t * vel, 0, 1.2 + 2 * opt_.clearance, 1.2 + 2 * opt_.clearance));
      continue;
    }
    if (a.kind != ActorKind::Vehicle) continue;
    const bool stands = std::abs(a.speed) <= opt_.standing_speed;
    if (qa.s > s && std::abs(qa.d) < a.extent[1] + me.extent[1] + 0.3)
      out.on_path.push_back({qa.s, a.id, stands});
    if (stands) {
      if (qa.s < s - 10) out.passed.push_back(a.id);
      if (qa.s < s - 10 || qa.s > s + opt_.horizon + 20) continue;
      out.obstacles.push_back(orientedRect(q, a.yaw, 2 * a.extent[0] + 2 * opt_.clearance,
                                           2 * a.extent[1] + 2 * opt_.clearance));
      out.tight.push_back(orientedRect(q, a.yaw, 2 * a.extent[0] + 2 * opt_.pull_out_clearance,
                                       2 * a.extent[1] + 2 * opt_.pull_out_clearance));
      out.standing.push_back(a.id);
    } else {
      const double along = std::cos(wrapAngle(a.yaw - view.path().poseAt(qa.s).yaw));
      // In our lane and going our way: a leader or a follower, the speed plan's.
      if (along > 0.5 && std::abs(qa.d) < a.extent[1] + me.extent[1] + 0.3) continue;
      for (double t = 0; t <= 6.0; t += 0.5)
        out.predicted.push_back(orientedRect(q + t * vel, a.yaw,
                                             2 * a.extent[0] + 2 * opt_.clearance,
                                             2 * a.extent[1] + 2 * opt_.clearance));
    }
  }
  standing_ticks_ = std::move(still);
  std::sort(out.on_path.begin(), out.on_path.end(),
            [](const OnPath& a, const OnPath& b) { return a.s < b.s; });
  return out;
}

bool Expert::nearJunction(double at) const {
  for (const auto& en : follower_.view().junctionEntries())
    if (at < en.s_exit && en.s_entry - at < 20.0) return true;
  return false;
}

// What blocks the route: a standing vehicle ahead that has stood a while and
// is not queueing (for a light, a sign, a junction, or behind moving
// traffic), or one standing right behind such a blocker; then the nearest
// such blocker and the row of blockers right in front of it.
Expert::Blockage Expert::findBlockage(const std::vector<OnPath>& on_path, double tick_s) const {
  std::vector<char> blocked(on_path.size(), 0);
  for (size_t k = on_path.size(); k-- > 0;) {  // far end first
    const OnPath& o = on_path[k];
    const auto st = standing_ticks_.find(o.id);
    if (!o.standing || st == standing_ticks_.end() || st->second * tick_s < opt_.standing_time_s)
      continue;
    const bool leader_close = k + 1 < on_path.size() && on_path[k + 1].s - o.s < 12.0;
    blocked[k] = leader_close ? blocked[k + 1] : !nearJunction(o.s);
  }
  Blockage b;
  for (size_t k = 0; k < on_path.size(); ++k) {
    if (!blocked[k]) continue;
    b.s = b.end = on_path[k].s;
    b.chain.push_back(on_path[k].id);
    for (size_t n = k + 1;
         n < on_path.size() && blocked[n] && on_path[n].s - b.end < opt_.chain_gap; ++n) {
      b.end = on_path[n].s;
      b.chain.push_back(on_path[n].id);
    }
    break;
  }
  return b;
}

// Where to wait behind a vehicle standing ahead mid-block (not queueing at a
// junction), well back: if it turns out to block, there is room to pull out
// round it. Only behind the head of a queue, and never so that we would wait
// inside a junction (that blocks the box). -1: nowhere.
double Expert::holdPoint(const std::vector<OnPath>& on_path) const {
  if (on_path.empty() || !on_path[0].standing || nearJunction(on_path[0].s) ||
      (on_path.size() >= 2 && on_path[1].s - on_path[0].s <= 12.0))
    return -1.0;
  const double at = on_path[0].s - opt_.pull_out_gap;
  for (const auto& en : follower_.view().junctionEntries())
    if (at > en.s_entry - 2.0 && at < en.s_exit + 2.0) return -1.0;
  return on_path[0].s;
}

// Keeps the detour while every state left on it is still valid and what it
// goes round still stands; one round a single blocker ends once that is 10 m
// behind, one round a row goes on past the next.
void Expert::keepDetourWhileValid(const Surroundings& around, const Pose2& pose,
                                  const ActorState& me) {
  if (detour_.empty()) return;
  const auto dp = detour_.project(pose.p);
  bool ok = dp.s < detour_.length() - 1.5;
  auto in = [](const std::vector<int>& v, int id) {
    return std::find(v.begin(), v.end(), id) != v.end();
  };
  for (int id : avoided_)
    ok = ok && (in(around.standing, id) ||
                (chain_.size() > 1 && in(chain_, id) && in(around.passed, id)));
  const std::vector<Polygon> none;
  for (double a = dp.s; ok && a < detour_.length(); a += 1.0)
    ok = valid(detour_.poseAt(a), pulling_out_ ? around.tight : around.obstacles, none,
               me.extent[0], me.extent[1]);
  if (!ok) detour_ = Polyline();
}

// A detour from here to past the blockage: an OMPL plan; where it finds none,
// a lane change; stopped close behind the blocker, a pull-out at nearly full
// lock. None: wait `retry_ticks` before trying again.
void Expert::planDetour(const Surroundings& around, const Blockage& block, const Pose2& pose,
                        const ActorState& me) {
  const RouteView& view = follower_.view();
  const double s = follower_.progress();
  // Rejoin the lane well past the blocker: pure pursuit cuts the inside of
  // the turn back in, which is the blocker's side.
  const double goal_s = std::min(view.length() - 1.0, block.end + opt_.rejoin_m);
  MotionRequest req;
  req.start = pose;
  req.goal = view.path().poseAt(goal_s);
  const Vec2 lo = pose.p.cwiseMin(req.goal.p) - Vec2(opt_.corridor + 5, opt_.corridor + 5);
  const Vec2 hi = pose.p.cwiseMax(req.goal.p) + Vec2(opt_.corridor + 5, opt_.corridor + 5);
  req.lo = lo;
  req.hi = hi;
  req.max_checks = opt_.max_checks;
  req.time_budget_s = opt_.time_budget_s;
  const double hl = me.extent[0], hw = me.extent[1];
  req.valid = [this, &around, hl, hw](const Pose2& st) {
    return valid(st, around.obstacles, around.predicted, hl, hw);
  };
  const auto& bp = vehicleBlueprints()[static_cast<size_t>(me.blueprint)];
  req.turning_radius = bp.wheelbase / std::tan(opt_.comfort_lock);
  req.seed = 1 + plans_++;
  MotionPlan plan = planMotion(opt_.planner, req);
  // The tracker drives forwards only: a plan that backs up is no plan.
  for (size_t k = 1; plan.solved && k < plan.path.size(); ++k) {
    const Vec2 step = plan.path[k].p - plan.path[k - 1].p;
    if (step.norm() > 1e-6 && step.dot(unitFromHeading(plan.path[k - 1].yaw)) < 0)
      plan.solved = false;
  }
  plan_times_.push_back(plan.plan_time_s);
  std::vector<Vec2> pts;
  pulling_out_ = false;
  if (plan.solved)
    for (const Pose2& p : plan.path) pts.push_back(p.p);
  // No plan: change lanes, ending the curve out short of the blocker's rear.
  const double rear = block.s - s - 2 * me.extent[0] - opt_.lane_change_margin;
  for (size_t r = 0; pts.empty() && r < opt_.lane_change_radii.size(); ++r)
    pts = pullOut(pose, opt_.lane_change_radii[r], block.end - s + 6.0, view.path().poseAt(goal_s),
                  around.obstacles, around.predicted, me.extent[0], me.extent[1], rear)
              .points();
  if (pts.empty() && std::abs(me.speed) < 1.0 && block.s - s < opt_.pull_out_gap + 2.0) {
    // Stopped close behind it, where every forward curve at a comfortable
    // lock runs into it: pull out at nearly full lock (an S-curve out to
    // the side, then parallel to the heading past the blocker, then back to
    // the route), keeping pull_out_clearance to standing vehicles.
    pts = pullOut(pose, bp.wheelbase / std::tan(0.9 * bp.max_steer), block.end - s + 6.0,
                  view.path().poseAt(goal_s), around.tight, around.predicted, me.extent[0],
                  me.extent[1])
              .points();
    pulling_out_ = !pts.empty();
  }
  if (!pts.empty()) {
    // Join the route again after the goal so pure pursuit looks ahead smoothly.
    for (double a = goal_s + 1.0; a < std::min(view.length(), goal_s + kRunOn); a += 1.0)
      pts.push_back(view.path().pointAt(a));
    detour_ = Polyline(pts);
    avoided_ = around.standing;
    chain_ = block.chain;
  }
  if (detour_.empty()) wait_ = opt_.retry_ticks;  // no way round now: wait, try again later
}

void Expert::saveState(StateWriter& w) const {
  follower_.saveState(w);
  w(detour_, avoided_, chain_, pulling_out_, plan_times_, plans_, wait_, standing_ticks_);
}

void Expert::loadState(StateReader& r) {
  follower_.loadState(r);
  r(detour_, avoided_, chain_, pulling_out_, plan_times_, plans_, wait_, standing_ticks_);
  // As act() left it: the follower drives the detour, if there is one.
  if (detour_.empty())
    follower_.setDetour(nullptr, {});
  else
    follower_.setDetour(&detour_, avoided_);
}

VehicleControl Expert::act(const World& world, int vehicle) {
  const ActorState me = world.actor(vehicle);
  const Pose2 pose{Vec2(me.position[0], me.position[1]), me.yaw};
  const Surroundings around = look(world, vehicle, me, pose);
  const Blockage block = findBlockage(around.on_path, world.config().tick_s);
  const double hold_s = holdPoint(around.on_path);
  keepDetourWhileValid(around, pose, me);
  if (wait_ > 0) --wait_;
  if (detour_.empty() && block.s > 0 && block.s - follower_.progress() < opt_.horizon && wait_ == 0)
    planDetour(around, block, pose, me);
  if (detour_.empty()) {
    // No way round yet: wait well behind the blocker, leaving room to pull out.
    follower_.setDetour(nullptr, {});
    follower_.setStopAt(hold_s > 0 ? std::optional<double>(hold_s - opt_.pull_out_gap)
                                   : std::nullopt);
  } else {
    follower_.setStopAt(std::nullopt);
    follower_.setDetour(&detour_, avoided_);
  }
  return follower_.act(world, vehicle);
}

}  // namespace dt
