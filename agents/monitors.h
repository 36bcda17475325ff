// Leaderboard 1.0 monitors as Episode sinks: route progress and completion,
// collisions (pedestrian, vehicle, static), red lights and stop signs run,
// driving outside the route's lanes, and the route-ending rules (deviation
// > 30 m, blocked < 0.1 m/s for 180 s, timeout 0.8 s per metre + 5 s). The
// result is the RouteLog that `dreamtown score` reads.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "agents/dataset/route_log.h"
#include "agents/episode.h"
#include "planners/route.h"
#include "planners/route_view.h"

namespace dt {

// The end reason of an episode that the loop's own limit ended before any
// monitor rule did (a suite's max_seconds, collect's --max-ticks, an Env's).
inline constexpr const char* kTickLimitReason = "tick limit";

struct MonitorRules {
  double deviation_m = 30.0;
  double blocked_speed = 0.1, blocked_s = 180.0;
  double timeout_s_per_m = 0.8, timeout_extra_s = 5.0;
  double collision_debounce_s = 2.0;  // the same body touched again within this is one collision
  double stop_sign_stop_speed = 0.1, stop_sign_zone_m = 4.0;
};

class RouteMonitor : public EpisodeSink {
 public:
  RouteMonitor(const Town& town, const Route& route, MonitorRules rules = {});
  void begin(const World& world, int ego) override;
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  bool wantsStop() const override { return ended_; }

  // The vehicles standing in the route's lanes (Scenario::parkedIds): a
  // collision with one of them is logged `with` "parked car", not "vehicle".
  void markParked(std::vector<int> ids) { parked_ = std::move(ids); }

  const RouteLog& log() const { return log_; }  // as `score` reads it
  // Enough ticks for the timeout rule to end the route (and 10 more), so
  // that a loop run to this many ticks ends by the monitor's rules.
  uint64_t tickLimit(double tick_s) const;
  double progress() const { return best_s_; }
  const std::string& endReason() const { return reason_; }  // empty while running
  // Why the episode ended: the rule that ended it, else kTickLimitReason.
  std::string outcome() const { return reason_.empty() ? kTickLimitReason : reason_; }
  std::string sinkName() const override { return "the route monitor"; }
  void saveState(StateWriter& out) const override { const_cast<RouteMonitor*>(this)->state(out); }
  void loadState(StateReader& in) override { state(in); }
  template <class A>
  void state(A& a) {
    const size_t lines = lines_.size();
    a(lines_, log_, best_s_, s_, slow_since_, ended_, reason_, last_p_, touches_, parked_);
    if (lines_.size() != lines) throw StateError("the state is of a monitor of another route");
  }

 private:
  void addInfraction(const std::string& type, double t, const std::string& with = "");

  const Town& town_;
  MonitorRules rules_;
  RouteView view_;
  struct LineState {
    bool passed = false, stopped = false;
    template <class A>
    void state(A& a) {
      a(passed, stopped);
    }
  };
  std::vector<LineState> lines_;
  RouteLog log_;
  double best_s_ = 0, s_ = 0, slow_since_ = 0;
  bool ended_ = false;
  std::string reason_;
  Vec2 last_p_{0, 0};
  struct Touch {
    BodyRef body;
    double t = 0;
    template <class A>
    void state(A& a) {
      a(body, t);
    }
  };
  std::vector<Touch> touches_;
  std::vector<int> parked_;
};

// How fast the ego drove (not scored; a diagnostic beside the leaderboard's
// monitors): mean and top speed over the episode's ticks, and the time spent
// more than 10 % above the speed limit of the lane it was on.
struct SpeedStats {
  double mean_mps = 0, max_mps = 0, over_limit_s = 0;
};

class SpeedMonitor : public EpisodeSink {
 public:
  explicit SpeedMonitor(const Town& town) : town_(town) {}
  void begin(const World&, int) override {}
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  SpeedStats stats() const;
  std::string sinkName() const override { return "the speed monitor"; }
  void saveState(StateWriter& out) const override { const_cast<SpeedMonitor*>(this)->state(out); }
  void loadState(StateReader& in) override { state(in); }
  template <class A>
  void state(A& a) {
    a(sum_, max_, over_s_, ticks_);
  }

 private:
  const Town& town_;
  double sum_ = 0, max_ = 0, over_s_ = 0;
  uint64_t ticks_ = 0;
};

}  // namespace dt
