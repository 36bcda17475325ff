#include "agents/collect/recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "agents/collect/frame.h"
#include "agents/monitors.h"
#include "agents/reward.h"
#include "world/bev.h"
#include "world/render/renderer.h"
#include "world/rig.h"

namespace dt {

namespace {

using clk = std::chrono::steady_clock;
double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

// Each field becomes the next frame of its dataset in the file.
struct FileFields : FieldSink {
  explicit FileFields(EpisodeWriter& w) : out(w) {}
  void put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
           const void* data) override {
    out.append(name, type, shape, data);
  }
  EpisodeWriter& out;
};

// The per-episode constants (camera calibration) are written once.
struct ConstantFields : FieldSink {
  explicit ConstantFields(EpisodeWriter& w) : out(w) {}
  void put(const std::string& name, Dtype type, const std::vector<size_t>& shape,
           const void* data) override {
    out.constant(name, type, shape, data);
  }
  EpisodeWriter& out;
};

}  // namespace

struct Recorder::Pending {
  Snapshot snap;
  ActorState ego;
  std::vector<CameraImage> images;
  VehicleControl control, applied;
  uint8_t command = 0;
  float steer_noise = 0;
  uint8_t infractions = 0;
  float reward = 0;
};

Recorder::Recorder(EpisodeWriter& out, Renderer& renderer, BevRenderer& bev, const Rig& rig,
                   const Route& route, const RouteMonitor& monitor, const RewardMonitor& reward)
    : out_(out),
      renderer_(renderer),
      bev_(bev),
      rig_(rig),
      monitor_(monitor),
      reward_(reward),
      route_(route, bev.town()) {}

Recorder::~Recorder() = default;

void Recorder::begin(const World& /*world*/, int /*ego*/) {
  ConstantFields constants(out_);
  putCameraConstants(rig_, constants);
}

void Recorder::tick(const World& world, int ego, const VehicleControl& applied) {
  auto p = std::make_unique<Pending>();
  p->snap = world.snapshot();
  p->ego = world.actor(ego);
  p->control = noise_ ? noise_->intended() : applied;
  p->applied = applied;
  p->steer_noise = noise_ ? static_cast<float>(noise_->steerOffset()) : 0.0f;
  auto t0 = clk::now();
  p->images = renderer_.render(world, ego, rig_, world.config().weather, world.tickIndex());
  render_s_ += since(t0);
  // The high-level command of the nearest waypoint ahead.
  route_.update(Vec2(p->ego.position[0], p->ego.position[1]));
  if (!route_.empty()) p->command = static_cast<uint8_t>(route_.command());
  const size_t n = monitor_.log().infractions.size();
  p->infractions = static_cast<uint8_t>(std::min<size_t>(255, n - infractions_seen_));
  infractions_seen_ = n;
  p->reward = static_cast<float>(reward_.last().total());
  flush(&p->snap);
  pending_ = std::move(p);
}

void Recorder::end(const World& /*world*/, int /*ego*/) { flush(nullptr); }
void Recorder::finish() { flush(nullptr); }

void Recorder::flush(const Snapshot* next) {
  if (!pending_) return;
  const Pending& p = *pending_;
  auto t0 = clk::now();
  const std::vector<Vec2> route_pts = route_.mapPoints();
  const BevFrame f = bev_.frame(p.snap, next, p.ego, route_pts);
  label_s_ += since(t0);
  t0 = clk::now();
  FileFields out(out_);
  putCameras(p.images, out);
  putBev(f, out);
  putRouteMap(f.route, out);
  putEgo(p.ego, out);
  putAction("expert/action", p.control, out);
  putControl("expert/control", p.control, out);
  out.put("expert/command", Dtype::U8, {}, &p.command);
  out.put("expert/steer_noise", Dtype::F32, {}, &p.steer_noise);
  putAction("ego/applied_action", p.applied, out);
  // Every other actor, as rows indexed per tick by (first, count).
  const std::vector<float> rows = actorRows(p.snap, p.ego.id);
  const uint32_t first = static_cast<uint32_t>(actor_rows_);
  const uint32_t count = static_cast<uint32_t>(rows.size() / kActorRow);
  for (uint32_t k = 0; k < count; ++k)
    out.put("actors/rows", Dtype::F32, {kActorRow}, rows.data() + k * kActorRow);
  actor_rows_ += count;
  out.put("actors/first", Dtype::U32, {}, &first);
  out.put("actors/count", Dtype::U32, {}, &count);
  if (!p.snap.lights.empty()) {
    const std::vector<uint8_t> lights = lightStates(p.snap);
    out.put("lights", Dtype::U8, {lights.size()}, lights.data());
  }
  out_.append("infractions", Dtype::U8, {}, &p.infractions);
  out_.append("reward", Dtype::F32, {}, &p.reward);
  write_s_ += since(t0);
  ++frames_;
  pending_.reset();
}

}  // namespace dt
