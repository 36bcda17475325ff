#include "agents/collect/observer.h"

#include <chrono>

#include "world/bev.h"
#include "world/render/renderer.h"

namespace dt {

Observer::Observer(const TownPtr& town, const Route& route, std::optional<Rig> rig, bool privileged)
    : town_(town),
      rig_(std::move(rig)),
      privileged_(privileged),
      bev_(std::make_unique<BevRenderer>(town)),
      cursor_(route, *town) {}

Observer::~Observer() = default;

void Observer::constants(FieldSink& out) const {
  if (rig_) putCameraConstants(*rig_, out);
}

void Observer::observe(const World& world, int ego, FieldSink& out) {
  const ActorState e = world.actor(ego);
  if (rig_) {
    const auto t0 = std::chrono::steady_clock::now();
    // The frame index seeds the rain as in the Recorder, so that the same
    // tick renders the same pixels as in a collected episode.
    // The calling thread's renderer: an Observer may be stepped on another
    // thread than the one that made it (VectorEnv's workers).
    putCameras(
        sharedRenderer(town_).render(world, ego, *rig_, world.config().weather, world.tickIndex()),
        out);
    render_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  cursor_.update(Vec2(e.position[0], e.position[1]));
  const uint8_t command = cursor_.empty() ? 0 : static_cast<uint8_t>(cursor_.command());
  const std::vector<Vec2> route_pts = cursor_.mapPoints();
  if (privileged_) {
    Snapshot snap = world.snapshot();
    const BevFrame f = bev_->frame(snap, nullptr, e, route_pts);
    putBev(f, out);
    putRouteMap(f.route, out);
    const std::vector<float> rows = actorRows(snap, ego);
    out.put("actors", Dtype::F32, {rows.size() / kActorRow, kActorRow}, rows.data());
    const std::vector<uint8_t> lights = lightStates(snap);
    out.put("lights", Dtype::U8, {lights.size()}, lights.data());
    last_snap_ = std::move(snap);
    last_ego_ = e;
  } else {
    putRouteMap(renderRouteMap(route_pts, poseOf(e)), out);
  }
  putEgo(e, out);
  out.put("command", Dtype::U8, {}, &command);
}

std::vector<float> Observer::previousFlow(const World& world) const {
  if (!privileged_ || !last_snap_) return {};
  const Snapshot next = world.snapshot();
  return bev_->instances(*last_snap_, &next, last_ego_).flow;
}

}  // namespace dt
