// The sink that turns an episode into a dataset file (world/episode_file.h):
// the rig's cameras, the BEV label, the route map, the ego's state and
// action, every actor and light, and the route monitor's infractions and the
// reward, every tick.
#pragma once

#include <cstdint>
#include <memory>

#include "agents/episode.h"
#include "agents/route_cursor.h"
#include "planners/route.h"
#include "world/episode_file.h"

namespace dt {

class Renderer;
class BevRenderer;
struct Rig;
class RouteMonitor;
class RewardMonitor;

// Writes every tick of an episode: the rig's cameras (RGB, depth in mm,
// semantic, instance), the BEV label (8 bit-packed classes) and instance
// centre / offset / flow, the route map, the ego's pose, speed and velocity,
// the expert's action (acceleration, steering), raw control and high-level
// command, the action the vehicle drove with (the expert's, but under
// steering noise or a DAgger learner), every actor's box, class and velocity, the light states, and
// the tick's new infractions and reward. Flow needs the next tick, so each frame is written one
// tick late and the last one in end().
class Recorder : public EpisodeSink {
 public:
  Recorder(EpisodeWriter& out, Renderer& renderer, BevRenderer& bev, const Rig& rig,
           const Route& route, const RouteMonitor& monitor, const RewardMonitor& reward);
  ~Recorder() override;
  void begin(const World& world, int ego) override;
  void tick(const World& world, int ego, const VehicleControl& applied) override;
  void end(const World& world, int ego) override;
  void finish();  // writes the last frame (what end() does, without a World)
  // With steering noise or a learner driving (agents/collect/steer_noise.h,
  // agents/collect/dagger.h), the applied control is not the expert's: the frames
  // then record the expert's own control as its action and the applied
  // steering minus the expert's as expert/steer_noise.
  void setDemonstration(const Demonstration* d) { noise_ = d; }
  // A branch's recorder (agents/collect/branches.h) starts its own file
  // where another recorder stands: the route cursor and the infractions
  // counted so far (not the frame it has yet to write, nor its file).
  void saveProgress(StateWriter& out) const { out(route_, infractions_seen_); }
  void loadProgress(StateReader& in) { in(route_, infractions_seen_); }
  uint64_t frames() const { return frames_; }
  double renderSeconds() const { return render_s_; }
  double labelSeconds() const { return label_s_; }
  double writeSeconds() const { return write_s_; }

 private:
  struct Pending;
  void flush(const Snapshot* next);
  EpisodeWriter& out_;
  Renderer& renderer_;
  BevRenderer& bev_;
  const Rig& rig_;
  const RouteMonitor& monitor_;
  const RewardMonitor& reward_;
  RouteCursor route_;
  size_t infractions_seen_ = 0;
  const Demonstration* noise_ = nullptr;
  std::unique_ptr<Pending> pending_;
  uint64_t frames_ = 0, actor_rows_ = 0;
  double render_s_ = 0, label_s_ = 0, write_s_ = 0;
};

}  // namespace dt
