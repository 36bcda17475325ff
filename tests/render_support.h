// Shared by the renderer's tests: one GL context and one Harbor renderer for
// every test (shader compilation and the Town upload are the expensive part),
// small cameras posed by hand, and pixel helpers.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "tests/support.h"
#include "world/render/renderer.h"
#include "world/render/scene.h"
#include "world/render/semantic.h"
#include "world/rig.h"
#include "world/weather.h"
#include "world/world.h"

namespace dt::test {

inline GlContext& gl() {
  static GlContext ctx;
  return ctx;
}

// Constructed after the context, so destroyed before it.
inline Renderer& harborRenderer() {
  GlContext& ctx = gl();
  static Renderer r(ctx, harbor());
  return r;
}

// Open ground south of the town: nothing else there.
inline Vec2 openGround(const Town& t, double x = 0) {
  return {t.minCorner().x() + 60 + x, t.minCorner().y() - 80};
}

inline const Weather& weather(const std::string& name) { return weatherByName(name); }

inline uint8_t cls(SemanticClass c) { return static_cast<uint8_t>(c); }

inline CameraSpec smallCamera(int w, int h, double hfov, const std::string& name = "test") {
  CameraSpec c;
  c.name = name;
  c.hfov_deg = hfov;
  c.sensor_width = c.width = w;
  c.sensor_height = c.height = h;
  return c;
}

// OpenCV camera (x right, y down, z forward) at `eye`, looking along heading
// `yaw` (counter-clockwise from +x), pitched down by `pitch` (rad).
inline Eigen::Matrix4d lookPose(const Eigen::Vector3d& eye, double yaw, double pitch = 0) {
  const Eigen::Vector3d z(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                          -std::sin(pitch));
  const Eigen::Vector3d x(std::sin(yaw), -std::cos(yaw), 0);
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 0) = x;
  T.block<3, 1>(0, 1) = y;
  T.block<3, 1>(0, 2) = z;
  T.block<3, 1>(0, 3) = eye;
  return T;
}

// Continuous pixel coordinates (pixel (c, r) covers [c, c+1) x [r, r+1)) of a
// world point through the exported model, or nullopt behind the camera.
inline std::optional<Eigen::Vector2d> project(const CameraSpec& cam,
                                              const Eigen::Matrix4d& cam_to_world,
                                              const Eigen::Vector3d& p) {
  const Eigen::Vector4d q = cam_to_world.inverse() * p.homogeneous();
  if (q.z() < 0.1) return std::nullopt;
  const Eigen::Vector3d uvw = cam.intrinsics() * q.head<3>();
  return Eigen::Vector2d(uvw.x() / uvw.z(), uvw.y() / uvw.z());
}

inline bool inside(const CameraImage& img, const Eigen::Vector2d& uv) {
  return uv.x() >= 0 && uv.y() >= 0 && uv.x() < img.width && uv.y() < img.height;
}

inline size_t at(const CameraImage& img, int col, int row) {
  return static_cast<size_t>(row) * static_cast<size_t>(img.width) + static_cast<size_t>(col);
}

inline double luminance(const CameraImage& img, size_t i) {
  return 0.2126 * img.rgb[3 * i] + 0.7152 * img.rgb[3 * i + 1] + 0.0722 * img.rgb[3 * i + 2];
}

inline Eigen::Vector3d meanColour(const CameraImage& img) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  const size_t n = img.rgb.size() / 3;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) s[c] += img.rgb[3 * i + static_cast<size_t>(c)];
  return s / static_cast<double>(n);
}

inline std::string fmt(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.2f, %.2f, %.2f)", v.x(), v.y(), v.z());
  return b;
}

// Eight corners of an actor's bounding box in the world frame.
inline std::vector<Eigen::Vector3d> boxCorners(const ActorState& a) {
  std::vector<Eigen::Vector3d> out;
  const double c = std::cos(a.yaw), s = std::sin(a.yaw);
  for (int i = 0; i < 8; ++i) {
    const double x = (i & 1 ? 1 : -1) * a.extent[0], y = (i & 2 ? 1 : -1) * a.extent[1],
                 z = (i & 4 ? 1 : -1) * a.extent[2];
    out.emplace_back(a.position[0] + c * x - s * y, a.position[1] + s * x + c * y,
                     a.position[2] + z);
  }
  return out;
}

inline Eigen::Vector3d centreOf(const ActorState& a) {
  return {a.position[0], a.position[1], a.position[2]};
}

struct PixelBox {
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  void add(double u, double v) {
    u0 = std::min(u0, u);
    v0 = std::min(v0, v);
    u1 = std::max(u1, u);
    v1 = std::max(v1, v);
  }
  bool contains(double u, double v, double margin) const {
    return u >= u0 - margin && u <= u1 + margin && v >= v0 - margin && v <= v1 + margin;
  }
  std::string str() const {
    char b[128];
    std::snprintf(b, sizeof b, "u [%.1f, %.1f] v [%.1f, %.1f]", u0, u1, v0, v1);
    return b;
  }
};

// A camera in Harbor at a vehicle spawn point, 1.7 m up, looking along the lane,
// chosen (once) among the first spawn points as the one that sees farthest down
// a street: the most non-sky pixels more than 60 m away.
struct StreetView {
  size_t spawn = 0;
  CameraSpec cam;
  Eigen::Matrix4d pose;
};

inline Eigen::Matrix4d spawnCameraPose(const Town& t, size_t k) {
  const Pose2& p = t.vehicleSpawns()[k].pose;
  return lookPose(Eigen::Vector3d(p.p.x(), p.p.y(), 1.7), p.yaw);
}

inline const StreetView& streetView() {
  static const StreetView view = [] {
    StreetView v;
    v.cam = smallCamera(320, 200, 90, "street");
    World w(harbor());
    size_t best_far = 0;
    const size_t n = std::min<size_t>(12, harbor()->vehicleSpawns().size());
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Matrix4d pose = spawnCameraPose(*harbor(), k);
      const CameraImage img = harborRenderer().renderView(w, v.cam, pose, weather("ClearNoon"), 0);
      size_t far = 0;
      for (size_t i = 0; i < img.depth.size(); ++i)
        far += img.depth[i] > 60 && img.semantic[i] != cls(SemanticClass::Sky);
      if (far > best_far) {
        best_far = far;
        v.spawn = k;
        v.pose = pose;
      }
    }
    return v;
  }();
  return view;
}

}  // namespace dt::test
