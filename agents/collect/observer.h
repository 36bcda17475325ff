// What a driver outside the loop sees of its car each tick, as one frame of
// the episode format (agents/collect/frame.h): the rig's cameras, the route map, the
// ego's state and the high-level command, and, privileged, the BEV label, the
// other actors and the lights. The Python environment and Python agents in
// `eval` observe through it, so that a model trained on a collected dataset
// reads them unchanged.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "agents/collect/frame.h"
#include "agents/route_cursor.h"
#include "planners/route.h"
#include "world/rig.h"

namespace dt {

class BevRenderer;

class Observer {
 public:
  // `rig` empty: no cameras. Renders on the calling thread's EGL context
  // (sharedRenderer).
  Observer(const TownPtr& town, const Route& route, std::optional<Rig> rig, bool privileged);
  ~Observer();

  // The fields of the observation of `ego` in `world` now: cameras/NAME/...,
  // route_map, ego/pose|velocity|speed, command (u8, the dataset's
  // expert/command); privileged also bev/label|centre|offset|flow, actors
  // (n x kActorRow rows, f32) and lights. bev/flow needs the next tick: it
  // is all zeros here, as on an episode file's last frame, and comes one
  // tick late from previousFlow().
  void observe(const World& world, int ego, FieldSink& out);
  // The flow of the previous observation (kBevSize^2 x 2, f32), now that the
  // World has ticked: what the episode file holds as that frame's bev/flow.
  // Empty before the first observation or without `privileged`.
  std::vector<float> previousFlow(const World& world) const;
  // Camera calibration, once per episode (cameras/NAME/intrinsics|extrinsics).
  void constants(FieldSink& out) const;

  const std::optional<Rig>& rig() const { return rig_; }
  bool privileged() const { return privileged_; }
  const RouteCursor& cursor() const { return cursor_; }
  double renderSeconds() const { return render_s_; }
  // Forks: the route cursor and the last tick's snapshot (the flow's past).
  template <class A>
  void state(A& a) {
    a(cursor_, last_snap_, last_ego_);
  }

 private:
  TownPtr town_;
  std::optional<Rig> rig_;
  bool privileged_;
  std::unique_ptr<BevRenderer> bev_;
  RouteCursor cursor_;
  std::optional<Snapshot> last_snap_;
  ActorState last_ego_;
  double render_s_ = 0;
};

}  // namespace dt
