// The per-tick reward of Roach / MILE (after Toromanoff et al. 2020):
//   r = r_speed + r_position + r_rotation + r_action (+ terminal)
//   r_speed    = 1 - |v - v_des| / 6, v_des = 6 m/s lowered linearly to 0 over
//                the 5 m before a hazard's stop point (a vehicle within 9.5 m, a
//                pedestrian within 9.5 m, a red or yellow light within 18 m, a
//                stop sign not yet stopped at)
//   r_position = -(lateral distance to the route's lane centre) / 2
//   r_rotation = -|heading error| (rad)
//   r_action   = -0.1 when the steering changed by more than 0.01
//   terminal   = -1 when the route ends unfinished; -1 - speed at a collision,
//                a red light or a stop sign run.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "agents/episode.h"
#include "agents/monitors.h"
#include "planners/route_view.h"

namespace dt {

struct RewardParams {
  double v_max = 6.0, speed_scale = 6.0, window = 5.0;
  double vehicle_range = 9.5, pedestrian_range = 9.5, light_range = 18.0;
  double vehicle_stop = 4.5, pedestrian_stop = 4.5,
         line_stop = 1.0;  // m kept to each hazard at v_des = 0
  double jitter = 0.01, jitter_penalty = 0.1;
};

// Distances (m, from the front bumper) to whatever is within range; empty = none.
struct Hazards {
  std::optional<double> vehicle_gap, pedestrian_gap, stop_line;
};
double desiredSpeed(const Hazards& h, const RewardParams& p = {});

struct TickReward {
  double speed = 0, position = 0, rotation = 0, action = 0, terminal = 0;
  double total() const { return speed + position + rotation + action + terminal; }
  template <class A>
  void state(A& a) {
    a(speed, position, rotation, action, terminal);
  }
};
TickReward tickReward(double v, double v_des, double lateral, double heading_error,
                      double steer_change, const RewardParams& p = {});

// Accumulates the reward over an episode. Give it the route's monitor (run
// before it in the sink list) so infractions carry their terminal penalties.
class RewardMonitor : public EpisodeSink {
 public:
  RewardMonitor(const Town& town, const Route& route, const RouteMonitor& monitor,
                RewardParams p = {});
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  void end(const World& world, int ego) override;
  double total() const { return total_; }
  uint64_t ticks() const { return ticks_; }
  double normalized() const { return ticks_ ? total_ / static_cast<double>(ticks_) : 0.0; }
  const TickReward& last() const { return last_; }
  double terminalTotal() const { return terminal_; }  // the terminal penalties paid so far
  std::string sinkName() const override { return "the reward"; }
  void saveState(StateWriter& out) const override { const_cast<RewardMonitor*>(this)->state(out); }
  void loadState(StateReader& in) override { state(in); }
  template <class A>
  void state(A& a) {
    const size_t lines = stopped_at_.size();
    a(stopped_at_, s_, last_steer_, total_, terminal_, seen_infractions_, ticks_, last_);
    if (stopped_at_.size() != lines) throw StateError("the state is of a reward of another route");
  }

 private:
  RouteView view_;
  const RouteMonitor& monitor_;
  RewardParams p_;
  std::vector<char> stopped_at_;  // per stop line: a full stop was made at its stop sign
  double s_ = 0, last_steer_ = 0, total_ = 0, terminal_ = 0;
  size_t seen_infractions_ = 0;
  uint64_t ticks_ = 0;
  TickReward last_;
};

}  // namespace dt
