// A privileged driver that follows a planned route: IDM speed planning with
// leaders, walkers in its path, traffic lights (stops on red, and on yellow
// when it can), stop signs (a full stop, then on) and curvature; pure pursuit
// and a PI speed loop for control. The expert adds OMPL local planning on top
// of this; traffic vehicles use it as it is.
#pragma once

#include <optional>
#include <vector>

#include "agents/agent.h"
#include "planners/route.h"
#include "planners/route_view.h"
#include "planners/speed.h"
#include "planners/tracker.h"

namespace dt {

class JunctionArbiter;

struct FollowerOptions {
  SpeedParams speed;
  TrackerParams tracker;
  double max_speed = 1e9;    // m/s cap on top of the lanes' limits
  double perception = 45.0;  // m ahead along the route
  double corridor = 1.9;     // m either side of the route centre line
  bool obey_lights = true;   // false: a reckless driver that runs red lights and stop signs
  JunctionArbiter* arbiter =
      nullptr;  // junction right of way (junction_arbiter.h), shared by drivers
};

class RouteFollower : public Agent {
 public:
  RouteFollower(const Town& town, const Route& route, FollowerOptions opt = {});
  std::string name() const override { return "route_follower"; }
  VehicleControl act(const World& world, int vehicle) override;

  double progress() const { return s_; }  // m along the route path
  double pathLength() const { return view_.length(); }
  bool finished() const { return s_ >= view_.length() - 2.0; }
  const SpeedInputs& lastInputs() const { return last_; }
  double lastAcceleration() const { return last_acc_; }
  const RouteView& view() const { return view_; }

  // For drivers built on this one (the expert): steer along `detour` instead of
  // the route while it is set, and ignore these actors as leaders (the ones the
  // detour goes round).
  void setDetour(const Polyline* detour, std::vector<int> ignore) {
    detour_ = detour;
    ignore_ = std::move(ignore);
  }
  // Stop with the front bumper at this arc length of the path (unset: no such stop).
  void setStopAt(std::optional<double> s) { stop_at_ = s; }
  // A detour is its owner's (setDetour's pointer): the owner puts it back
  // after loading. Everything else is here.
  void saveState(StateWriter& out) const override { const_cast<RouteFollower*>(this)->state(out); }
  void loadState(StateReader& in) override { state(in); }
  template <class A>
  void state(A& a) {
    const size_t lines = cleared_.size();
    a(cleared_, entry_, granted_, unused_, tracker_, ignore_, stop_at_, s_, last_, last_acc_);
    if (cleared_.size() != lines || entry_ > view_.junctionEntries().size())
      throw StateError("the state is of a driver on another route");
  }

 private:
  FollowerOptions opt_;
  RouteView view_;
  std::vector<char> cleared_;  // per stop line: passed on green, or stopped at the sign
  size_t entry_ = 0;           // next junction entry not yet driven through
  bool granted_ = false;       // right of way for it
  int unused_ = 0;             // ticks standing before the junction with the grant
  Tracker tracker_;
  const Polyline* detour_ = nullptr;
  std::vector<int> ignore_;
  std::optional<double> stop_at_;
  double s_ = 0;
  SpeedInputs last_;
  double last_acc_ = 0;
};

}  // namespace dt
