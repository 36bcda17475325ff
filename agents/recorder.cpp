#include "agents/recorder.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "agents/monitors.h"
#include "agents/reward.h"
#include "world/bev.h"
#include "world/render/renderer.h"
#include "world/rig.h"

namespace dt {

namespace {

using clk = std::chrono::steady_clock;
double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

// One row per actor: id, kind, x, y, z, yaw, half length, half width, half height, vx, vy.
constexpr size_t kActorRow = 11;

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
  for (const CameraSpec& c : rig_.cameras) {
    const Eigen::Matrix3d K = c.intrinsics();
    const Eigen::Matrix4d E = c.extrinsics();
    double k[9], e[16];
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) k[r * 3 + col] = K(r, col);
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) e[r * 4 + col] = E(r, col);
    out_.constant("cameras/" + c.name + "/intrinsics", Dtype::F64, {3, 3}, k);
    out_.constant("cameras/" + c.name + "/extrinsics", Dtype::F64, {4, 4}, e);
  }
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
  for (size_t c = 0; c < p.images.size(); ++c) {
    const CameraImage& im = p.images[c];
    const std::string base = "cameras/" + im.camera + "/";
    const size_t h = static_cast<size_t>(im.height), w = static_cast<size_t>(im.width);
    if (!im.rgb.empty()) out_.append(base + "rgb", Dtype::U8, {h, w, 3}, im.rgb.data());
    if (!im.depth.empty()) {
      std::vector<uint16_t> mm(im.depth.size());
      for (size_t i = 0; i < mm.size(); ++i)
        mm[i] = static_cast<uint16_t>(std::clamp(std::lround(im.depth[i] * 1000.0), 0L, 65535L));
      out_.append(base + "depth_mm", Dtype::U16, {h, w}, mm.data());
    }
    if (!im.semantic.empty()) out_.append(base + "semantic", Dtype::U8, {h, w}, im.semantic.data());
    if (!im.instance.empty())
      out_.append(base + "instance", Dtype::U32, {h, w}, im.instance.data());
  }
  const size_t B = kBevSize;
  out_.append("bev/label", Dtype::U8, {B, B}, f.label.bits.data());
  out_.append("bev/centre", Dtype::F32, {B, B}, f.instances.centre.data());
  out_.append("bev/offset", Dtype::F32, {B, B, 2}, f.instances.offset.data());
  out_.append("bev/flow", Dtype::F32, {B, B, 2}, f.instances.flow.data());
  out_.append("route_map", Dtype::U8, {kRouteSize, kRouteSize}, f.route.data());
  const ActorState& e = p.ego;
  const double pose[6] = {e.position[0], e.position[1], e.position[2], e.yaw, e.pitch, e.roll};
  out_.append("ego/pose", Dtype::F64, {6}, pose);
  const float vel[3] = {static_cast<float>(e.velocity[0]), static_cast<float>(e.velocity[1]),
                        static_cast<float>(e.velocity[2])};
  out_.append("ego/velocity", Dtype::F32, {3}, vel);
  const float speed = static_cast<float>(e.speed);
  out_.append("ego/speed", Dtype::F32, {}, &speed);
  const float action[2] = {static_cast<float>(p.control.acceleration()),
                           static_cast<float>(p.control.steer)};
  out_.append("expert/action", Dtype::F32, {2}, action);
  const float control[3] = {static_cast<float>(p.control.throttle),
                            static_cast<float>(p.control.brake),
                            static_cast<float>(p.control.steer)};
  out_.append("expert/control", Dtype::F32, {3}, control);
  out_.append("expert/command", Dtype::U8, {}, &p.command);
  out_.append("expert/steer_noise", Dtype::F32, {}, &p.steer_noise);
  const float drove[2] = {static_cast<float>(p.applied.acceleration()),
                          static_cast<float>(p.applied.steer)};
  out_.append("ego/applied_action", Dtype::F32, {2}, drove);
  // Every other actor, as rows indexed per tick by (first, count).
  const uint32_t first = static_cast<uint32_t>(actor_rows_);
  uint32_t count = 0;
  for (const ActorState& a : p.snap.actors) {
    if (a.id == e.id) continue;
    const float row[kActorRow] = {
        static_cast<float>(a.id),          static_cast<float>(a.kind),
        static_cast<float>(a.position[0]), static_cast<float>(a.position[1]),
        static_cast<float>(a.position[2]), static_cast<float>(a.yaw),
        static_cast<float>(a.extent[0]),   static_cast<float>(a.extent[1]),
        static_cast<float>(a.extent[2]),   static_cast<float>(a.velocity[0]),
        static_cast<float>(a.velocity[1])};
    out_.append("actors/rows", Dtype::F32, {kActorRow}, row);
    ++count;
  }
  actor_rows_ += count;
  out_.append("actors/first", Dtype::U32, {}, &first);
  out_.append("actors/count", Dtype::U32, {}, &count);
  if (!p.snap.lights.empty()) {
    std::vector<uint8_t> lights;
    for (const auto& l : p.snap.lights) lights.push_back(static_cast<uint8_t>(l.state));
    out_.append("lights", Dtype::U8, {lights.size()}, lights.data());
  }
  out_.append("infractions", Dtype::U8, {}, &p.infractions);
  out_.append("reward", Dtype::F32, {}, &p.reward);
  write_s_ += since(t0);
  ++frames_;
  pending_.reset();
}

}  // namespace dt
