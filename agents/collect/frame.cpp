#include "agents/collect/frame.h"

#include <algorithm>
#include <cmath>

#include "world/render/renderer.h"
#include "world/rig.h"

namespace dt {

void putCameraConstants(const Rig& rig, FieldSink& out) {
  for (const CameraSpec& c : rig.cameras) {
    const Eigen::Matrix3d K = c.intrinsics();
    const Eigen::Matrix4d E = c.extrinsics();
    double k[9], e[16];
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) k[r * 3 + col] = K(r, col);
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col) e[r * 4 + col] = E(r, col);
    out.put("cameras/" + c.name + "/intrinsics", Dtype::F64, {3, 3}, k);
    out.put("cameras/" + c.name + "/extrinsics", Dtype::F64, {4, 4}, e);
  }
}

void putCameras(const std::vector<CameraImage>& images, FieldSink& out) {
  for (const CameraImage& im : images) {
    const std::string base = "cameras/" + im.camera + "/";
    const size_t h = static_cast<size_t>(im.height), w = static_cast<size_t>(im.width);
    if (!im.rgb.empty()) out.put(base + "rgb", Dtype::U8, {h, w, 3}, im.rgb.data());
    if (!im.depth.empty()) {
      std::vector<uint16_t> mm(im.depth.size());
      for (size_t i = 0; i < mm.size(); ++i)
        mm[i] = static_cast<uint16_t>(std::clamp(std::lround(im.depth[i] * 1000.0), 0L, 65535L));
      out.put(base + "depth_mm", Dtype::U16, {h, w}, mm.data());
    }
    if (!im.semantic.empty()) out.put(base + "semantic", Dtype::U8, {h, w}, im.semantic.data());
    if (!im.instance.empty()) out.put(base + "instance", Dtype::U32, {h, w}, im.instance.data());
  }
}

void putBev(const BevFrame& f, FieldSink& out) {
  const size_t B = kBevSize;
  out.put("bev/label", Dtype::U8, {B, B}, f.label.bits.data());
  out.put("bev/centre", Dtype::F32, {B, B}, f.instances.centre.data());
  out.put("bev/offset", Dtype::F32, {B, B, 2}, f.instances.offset.data());
  out.put("bev/flow", Dtype::F32, {B, B, 2}, f.instances.flow.data());
}

void putRouteMap(const std::vector<uint8_t>& route, FieldSink& out) {
  out.put("route_map", Dtype::U8, {kRouteSize, kRouteSize}, route.data());
}

void putEgo(const ActorState& e, FieldSink& out) {
  const double pose[6] = {e.position[0], e.position[1], e.position[2], e.yaw, e.pitch, e.roll};
  out.put("ego/pose", Dtype::F64, {6}, pose);
  const float vel[3] = {static_cast<float>(e.velocity[0]), static_cast<float>(e.velocity[1]),
                        static_cast<float>(e.velocity[2])};
  out.put("ego/velocity", Dtype::F32, {3}, vel);
  const float speed = static_cast<float>(e.speed);
  out.put("ego/speed", Dtype::F32, {}, &speed);
}

void putAction(const std::string& name, const VehicleControl& c, FieldSink& out) {
  const float a[2] = {static_cast<float>(c.acceleration()), static_cast<float>(c.steer)};
  out.put(name, Dtype::F32, {2}, a);
}

void putControl(const std::string& name, const VehicleControl& c, FieldSink& out) {
  const float a[3] = {static_cast<float>(c.throttle), static_cast<float>(c.brake),
                      static_cast<float>(c.steer)};
  out.put(name, Dtype::F32, {3}, a);
}

std::vector<float> actorRows(const Snapshot& snap, int ego_id) {
  std::vector<float> rows;
  rows.reserve(snap.actors.size() * kActorRow);
  for (const ActorState& a : snap.actors) {
    if (a.id == ego_id) continue;
    const float row[kActorRow] = {
        static_cast<float>(a.id),          static_cast<float>(a.kind),
        static_cast<float>(a.position[0]), static_cast<float>(a.position[1]),
        static_cast<float>(a.position[2]), static_cast<float>(a.yaw),
        static_cast<float>(a.extent[0]),   static_cast<float>(a.extent[1]),
        static_cast<float>(a.extent[2]),   static_cast<float>(a.velocity[0]),
        static_cast<float>(a.velocity[1])};
    rows.insert(rows.end(), row, row + kActorRow);
  }
  return rows;
}

std::vector<uint8_t> lightStates(const Snapshot& snap) {
  std::vector<uint8_t> lights;
  lights.reserve(snap.lights.size());
  for (const auto& l : snap.lights) lights.push_back(static_cast<uint8_t>(l.state));
  return lights;
}

std::vector<FieldSpec> observedFields(const Rig* rig, bool privileged, size_t light_heads) {
  std::vector<FieldSpec> f;
  if (rig)
    for (const CameraSpec& c : rig->cameras) {
      const std::string base = "cameras/" + c.name + "/";
      const size_t h = static_cast<size_t>(c.height), w = static_cast<size_t>(c.width);
      if (c.wants("rgb")) f.push_back({base + "rgb", Dtype::U8, {h, w, 3}});
      if (c.wants("depth")) f.push_back({base + "depth_mm", Dtype::U16, {h, w}});
      if (c.wants("semantic")) f.push_back({base + "semantic", Dtype::U8, {h, w}});
      if (c.wants("instance")) f.push_back({base + "instance", Dtype::U32, {h, w}});
      f.push_back({base + "intrinsics", Dtype::F64, {3, 3}});
      f.push_back({base + "extrinsics", Dtype::F64, {4, 4}});
    }
  const size_t B = kBevSize;
  if (privileged) {
    f.push_back({"bev/label", Dtype::U8, {B, B}});
    f.push_back({"bev/centre", Dtype::F32, {B, B}});
    f.push_back({"bev/offset", Dtype::F32, {B, B, 2}});
    f.push_back({"bev/flow", Dtype::F32, {B, B, 2}});
  }
  f.push_back({"route_map", Dtype::U8, {kRouteSize, kRouteSize}});
  if (privileged) {
    f.push_back({"actors", Dtype::F32, {0, kActorRow}, true});
    f.push_back({"lights", Dtype::U8, {light_heads}});
  }
  f.push_back({"ego/pose", Dtype::F64, {6}});
  f.push_back({"ego/velocity", Dtype::F32, {3}});
  f.push_back({"ego/speed", Dtype::F32, {}});
  f.push_back({"command", Dtype::U8, {}});
  return f;
}

}  // namespace dt
