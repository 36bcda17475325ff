// The renderer's tests: geometry against the exported camera model and against
// Bullet, what the lights and the weather do to the pixels, determinism, rigs.
// One GL context and one Harbor renderer are shared by every test (shader
// compilation and the Town upload are the expensive part); the cameras are
// small where a full rig is not the point.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bench/sim_bench.h"
#include "tests/support.h"
#include "world/render/renderer.h"
#include "world/render/scene.h"
#include "world/render/semantic.h"
#include "world/rig.h"
#include "world/town_catalog.h"
#include "world/weather.h"
#include "world/world.h"

using namespace dt;
using dt::test::harbor;

namespace {

GlContext& gl() {
  static GlContext ctx;
  return ctx;
}

// Constructed after the context, so destroyed before it.
Renderer& harborRenderer() {
  GlContext& ctx = gl();
  static Renderer r(ctx, harbor());
  return r;
}

// Open ground south of the town: nothing else there.
Vec2 openGround(const Town& t, double x = 0) {
  return {t.minCorner().x() + 60 + x, t.minCorner().y() - 80};
}

const Weather& weather(const std::string& name) { return weatherByName(name); }

uint8_t cls(SemanticClass c) { return static_cast<uint8_t>(c); }

CameraSpec smallCamera(int w, int h, double hfov, const std::string& name = "test") {
  CameraSpec c;
  c.name = name;
  c.hfov_deg = hfov;
  c.sensor_width = c.width = w;
  c.sensor_height = c.height = h;
  return c;
}

// OpenCV camera (x right, y down, z forward) at `eye`, looking along heading
// `yaw` (counter-clockwise from +x), pitched down by `pitch` (rad).
Eigen::Matrix4d lookPose(const Eigen::Vector3d& eye, double yaw, double pitch = 0) {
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
std::optional<Eigen::Vector2d> project(const CameraSpec& cam, const Eigen::Matrix4d& cam_to_world,
                                       const Eigen::Vector3d& p) {
  const Eigen::Vector4d q = cam_to_world.inverse() * p.homogeneous();
  if (q.z() < 0.1) return std::nullopt;
  const Eigen::Vector3d uvw = cam.intrinsics() * q.head<3>();
  return Eigen::Vector2d(uvw.x() / uvw.z(), uvw.y() / uvw.z());
}

bool inside(const CameraImage& img, const Eigen::Vector2d& uv) {
  return uv.x() >= 0 && uv.y() >= 0 && uv.x() < img.width && uv.y() < img.height;
}

size_t at(const CameraImage& img, int col, int row) {
  return static_cast<size_t>(row) * static_cast<size_t>(img.width) + static_cast<size_t>(col);
}

double luminance(const CameraImage& img, size_t i) {
  return 0.2126 * img.rgb[3 * i] + 0.7152 * img.rgb[3 * i + 1] + 0.0722 * img.rgb[3 * i + 2];
}

Eigen::Vector3d meanColour(const CameraImage& img) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  const size_t n = img.rgb.size() / 3;
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) s[c] += img.rgb[3 * i + static_cast<size_t>(c)];
  return s / static_cast<double>(n);
}

std::string fmt(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.2f, %.2f, %.2f)", v.x(), v.y(), v.z());
  return b;
}

// Eight corners of an actor's bounding box in the world frame.
std::vector<Eigen::Vector3d> boxCorners(const ActorState& a) {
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

Eigen::Vector3d centreOf(const ActorState& a) {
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

Eigen::Matrix4d spawnCameraPose(const Town& t, size_t k) {
  const Pose2& p = t.vehicleSpawns()[k].pose;
  return lookPose(Eigen::Vector3d(p.p.x(), p.p.y(), 1.7), p.yaw);
}

const StreetView& streetView() {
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

}  // namespace

// ---------------------------------------------------------------------------
// 1. Projection: what the exported model predicts is where the pixels are.

namespace {

// The van as the exported model of `cam` at `pose` predicts it: class and
// instance at its projected centre, its silhouette where its mesh projects.
void checkVanView(const World& w, int van, const CameraSpec& cam, const Eigen::Matrix4d& pose) {
  SCOPED_TRACE("camera " + cam.name);
  const ActorState a = w.actor(van);
  const CameraImage img = harborRenderer().renderView(w, cam, pose, weather("ClearNoon"), 0);
  ASSERT_EQ(img.width, cam.width);
  ASSERT_EQ(img.height, cam.height);
  ASSERT_EQ(img.semantic.size(), static_cast<size_t>(cam.width * cam.height));

  const auto c = project(cam, pose, centreOf(a));
  ASSERT_TRUE(c && inside(img, *c)) << "the van's centre should project into the image";
  const int col = static_cast<int>(c->x()), row = static_cast<int>(c->y());
  for (int dr = -1; dr <= 1; ++dr)
    for (int dc = -1; dc <= 1; ++dc) {
      const size_t i = at(img, col + dc, row + dr);
      EXPECT_EQ(img.semantic[i], cls(SemanticClass::Vehicle))
          << "pixel (" << col + dc << ", " << row + dr << ") near the projected centre (" << c->x()
          << ", " << c->y() << ")";
      EXPECT_EQ(img.instance[i], static_cast<uint32_t>(van + 1))
          << "instance id at (" << col + dc << ", " << row + dr << ")";
    }

  // Every Vehicle pixel lies inside the projected box (plus a 3 px margin for
  // lamps and wheels that stand a few cm proud of it); the box is well filled.
  PixelBox box, mask;
  for (const auto& q : boxCorners(a)) {
    const auto uv = project(cam, pose, q);
    ASSERT_TRUE(uv.has_value());
    box.add(uv->x(), uv->y());
  }
  // Depth of the box's corners along the optical axis bounds the van's depth.
  double zmin = 1e9, zmax = -1e9;
  for (const auto& q : boxCorners(a)) {
    const double z = (pose.inverse() * q.homogeneous()).z();
    zmin = std::min(zmin, z);
    zmax = std::max(zmax, z);
  }
  int outside = 0, inside_n = 0, wrong_id = 0, bad_depth = 0;
  for (int r = 0; r < img.height; ++r)
    for (int cc = 0; cc < img.width; ++cc) {
      const size_t i = at(img, cc, r);
      const bool veh = img.semantic[i] == cls(SemanticClass::Vehicle);
      if ((img.instance[i] != 0) != veh) ++wrong_id;
      if (!veh) continue;
      mask.add(cc + 0.5, r + 0.5);
      bad_depth += img.depth[i] < zmin - 0.05 || img.depth[i] > zmax + 0.05;
      if (box.contains(cc + 0.5, r + 0.5, 3.0))
        ++inside_n;
      else
        ++outside;
    }
  EXPECT_EQ(outside, 0) << "Vehicle pixels outside the projected box " << box.str()
                        << "; the Vehicle mask spans " << mask.str();
  EXPECT_EQ(wrong_id, 0) << "pixels whose instance id and Vehicle class disagree";
  EXPECT_EQ(bad_depth, 0) << "Vehicle pixels with a depth outside the box's [" << zmin << ", "
                          << zmax << "] m";
  EXPECT_GT(inside_n, 500) << "the van should cover a good part of its box";
  EXPECT_GT(mask.u1 - mask.u0, 0.9 * (box.u1 - box.u0))
      << "mask " << mask.str() << " vs projected box " << box.str();
  EXPECT_GT(mask.v1 - mask.v0, 0.8 * (box.v1 - box.v0))
      << "mask " << mask.str() << " vs projected box " << box.str();
  EXPECT_NEAR(mask.u0, box.u0, 3.0) << "left edge; mask " << mask.str() << " box " << box.str();
  EXPECT_NEAR(mask.u1, box.u1, 3.0) << "right edge; mask " << mask.str() << " box " << box.str();
  // Tighter: the silhouette's extent is that of the van's mesh placed at the
  // actor's pose (the wheels, inset from the box, are its lowest points).
  PixelBox mesh;
  Eigen::Affine3d model = Eigen::Affine3d::Identity();
  model.translate(Eigen::Vector3d(a.position[0], a.position[1], a.position[2] - a.extent[2]));
  model.rotate(Eigen::AngleAxisd(a.yaw, Eigen::Vector3d::UnitZ()));
  model.rotate(Eigen::AngleAxisd(a.pitch, Eigen::Vector3d::UnitY()));
  model.rotate(Eigen::AngleAxisd(a.roll, Eigen::Vector3d::UnitX()));
  for (const Vertex& vx : buildVehicleMesh(a.blueprint).vertices) {
    const auto uv = project(cam, pose, model * Eigen::Vector3d(vx.pos[0], vx.pos[1], vx.pos[2]));
    ASSERT_TRUE(uv.has_value());
    mesh.add(uv->x(), uv->y());
  }
  // mask holds the centres of the outermost covered pixels, mesh the exact
  // silhouette edges; a pixel is covered when its centre is inside, so each
  // centre lies 0 to 1 px inside its edge (a flip or a one-pixel shift breaks this).
  const std::string both = "; mask " + mask.str() + ", mesh " + mesh.str();
  auto gap = [](double inward) { return inward > -0.1 && inward < 1.1; };
  EXPECT_TRUE(gap(mask.u0 - mesh.u0)) << "left edge" << both;
  EXPECT_TRUE(gap(mesh.u1 - mask.u1)) << "right edge" << both;
  EXPECT_TRUE(gap(mask.v0 - mesh.v0)) << "top edge" << both;
  EXPECT_TRUE(gap(mesh.v1 - mask.v1)) << "bottom edge" << both;
}

}  // namespace

TEST(Render, ProjectionOfAVehicleMatchesTheExportedCameraModel) {
  World w(harbor());
  const Vec2 p = openGround(w.town());
  const int van = w.spawnVehicle("van", {p, 0.4});
  for (int i = 0; i < 20; ++i) w.tick();
  const ActorState a = w.actor(van);

  // 14 m behind it and 1 m to the side, 1.5 m up, looking horizontally along +x.
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  pose.block<3, 3>(0, 0) << 0, 0, 1,  // camera x (right) = world -y
      -1, 0, 0,                       // camera y (down)  = world -z
      0, -1, 0;                       // camera z (ahead) = world +x
  pose.block<3, 1>(0, 3) = Eigen::Vector3d(a.position[0] - 14, a.position[1] + 1.0, 1.5);
  const Eigen::Vector3d eye = pose.block<3, 1>(0, 3);
  EXPECT_TRUE(pose.isApprox(lookPose(eye, 0.0))) << "hand-built pose vs lookPose";
  checkVanView(w, van, smallCamera(320, 200, 60, "centred"), pose);
  // A window cropped off-centre from a larger sensor (as the front rig is):
  // the principal point is then far from the image centre.
  CameraSpec cropped = smallCamera(320, 200, 70, "cropped");
  cropped.sensor_width = 400;
  cropped.sensor_height = 300;
  cropped.crop_left = 30;
  cropped.crop_top = 70;
  EXPECT_TRUE(cropped.intrinsics().col(2).isApprox(Eigen::Vector3d(170, 80, 1)));
  checkVanView(w, van, cropped, pose);
}

TEST(Render, Surround6SeesAVehicleOnTheLeftOnlyFromItsLeftCameras) {
  World w(harbor());
  const double yaw = 0.2;
  const Vec2 p = openGround(w.town(), 40);
  const int ego = w.spawnVehicle("sedan", {p, yaw});
  const int target = w.spawnVehicle("van", {p + leftNormal(yaw) * 10.0, yaw});
  for (int i = 0; i < 20; ++i) w.tick();
  const ActorState e = w.actor(ego), t = w.actor(target);
  const Rig rig = loadRig("surround6");
  const auto images = harborRenderer().render(w, ego, rig, weather("ClearNoon"), 0);
  ASSERT_EQ(images.size(), 6u);

  int seen_by = 0;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    const CameraSpec& cam = rig.cameras[k];
    const CameraImage& img = images[k];
    ASSERT_EQ(img.camera, cam.name);
    const Eigen::Matrix4d pose = cameraToWorld(e, cam);
    int target_pixels = 0;
    for (uint32_t id : img.instance) target_pixels += id == static_cast<uint32_t>(target + 1);
    const bool faces_left = cam.yaw_deg > 0 && cam.yaw_deg < 180;
    if (!faces_left) {
      EXPECT_EQ(target_pixels, 0) << "camera " << cam.name << " (yaw " << cam.yaw_deg
                                  << ") faces away from the van but sees it";
      continue;
    }
    const auto c = project(cam, pose, centreOf(t));
    if (!c || !inside(img, *c)) continue;
    ++seen_by;
    std::printf("[ surround6 ] %s sees the van's centre at (%.1f, %.1f), %d px of it\n",
                cam.name.c_str(), c->x(), c->y(), target_pixels);
    const int col = static_cast<int>(c->x()), row = static_cast<int>(c->y());
    // A pixel in from the image border (the centre may project near an edge).
    const size_t i = at(img, std::clamp(col, 1, img.width - 2), row);
    EXPECT_EQ(img.semantic[i], cls(SemanticClass::Vehicle))
        << "camera " << cam.name << " at the projected centre (" << c->x() << ", " << c->y() << ")";
    EXPECT_EQ(img.instance[i], static_cast<uint32_t>(target + 1))
        << "camera " << cam.name << " at the projected centre (" << c->x() << ", " << c->y() << ")";
    EXPECT_GT(target_pixels, 200) << "camera " << cam.name;
  }
  EXPECT_GE(seen_by, 1) << "no left-facing camera contains the projected centre of the van";
}

// ---------------------------------------------------------------------------
// 2. Depth against Bullet's geometry.

TEST(Render, DepthMatchesBulletRayCasts) {
  World w(harbor());
  const StreetView& v = streetView();
  const CameraImage img = harborRenderer().renderView(w, v.cam, v.pose, weather("ClearNoon"), 0);
  const Eigen::Matrix3d Kinv = v.cam.intrinsics().inverse();
  const Eigen::Matrix3d R = v.pose.block<3, 3>(0, 0);
  const Eigen::Vector3d eye = v.pose.block<3, 1>(0, 3), axis = R.col(2);
  int samples = 0, good = 0;
  double worst = 0;
  std::string worst_at;
  std::map<int, int> per_class;
  for (int r = 2; r < img.height; r += 7)
    for (int c = 3; c < img.width; c += 9) {
      const size_t i = at(img, c, r);
      const uint8_t s = img.semantic[i];
      if (s != cls(SemanticClass::Road) && s != cls(SemanticClass::Sidewalk) &&
          s != cls(SemanticClass::Building))
        continue;
      if (img.depth[i] > 150) continue;
      const Eigen::Vector3d dir = (R * (Kinv * Eigen::Vector3d(c + 0.5, r + 0.5, 1))).normalized();
      const Eigen::Vector3d to = eye + dir * 200.0;
      const auto hit = w.rayCast({eye.x(), eye.y(), eye.z()}, {to.x(), to.y(), to.z()});
      ++samples;
      ++per_class[s];
      const double expected = hit ? hit->distance * dir.dot(axis) : 1e9;
      const double err = std::abs(img.depth[i] - expected) / expected;
      if (err <= 0.01) ++good;
      if (err > worst) {
        worst = err;
        std::ostringstream os;
        os << "pixel (" << c << ", " << r << ") class " << int(s) << ": rendered " << img.depth[i]
           << " m, Bullet " << (hit ? expected : -1.0) << " m";
        if (hit) {
          os << " (hit " << actorKindName(hit->body.kind) << " " << hit->body.id;
          if (hit->body.kind == ActorKind::Prop)
            os << ", a " << propKindName(w.town().props()[static_cast<size_t>(hit->body.id)].kind);
          os << ")";
        }
        worst_at = os.str();
      }
    }
  std::ostringstream classes;
  for (const auto& [k, n] : per_class) classes << " class " << k << ": " << n;
  ASSERT_GE(samples, 40) << "too few Road/Sidewalk/Building samples in the view of spawn "
                         << v.spawn << ";" << classes.str();
  EXPECT_GE(per_class[cls(SemanticClass::Road)], 5) << classes.str();
  EXPECT_GE(per_class[cls(SemanticClass::Building)], 5) << classes.str();
  EXPECT_GE(good, 0.9 * samples) << good << " of " << samples << " samples within 1 %; worst "
                                 << worst * 100 << " % at " << worst_at;
  std::printf("[ depth ] spawn %zu: %d of %d samples within 1 %% (%s); worst %.3f %% at %s\n",
              v.spawn, good, samples, classes.str().c_str(), worst * 100, worst_at.c_str());
}

// ---------------------------------------------------------------------------
// 3. Traffic-light state reaches the camera.

TEST(Render, TrafficLightStateShowsOnTheLamps) {
  World w(harbor());
  const Town& town = w.town();
  ASSERT_FALSE(town.lights().empty());
  const CameraSpec cam = smallCamera(320, 200, 30, "lights");
  Renderer& R = harborRenderer();

  auto lampCentre = [&](const TrafficLightHead& h, int colour) {
    const Vec2 f = h.p + unitFromHeading(h.yaw) * 0.25;
    return Eigen::Vector3d(f.x(), f.y(), 4.7 - 0.4 * colour);
  };
  auto cameraFor = [&](const TrafficLightHead& h) {
    const Vec2 e = h.p + unitFromHeading(h.yaw) * 12.0;
    return lookPose(Eigen::Vector3d(e.x(), e.y(), 4.0), h.yaw + kPi);
  };
  // The first head whose three lamps the camera really sees (no tree or pole in the way).
  int head = -1;
  for (size_t i = 0; i < town.lights().size() && i < 40 && head < 0; ++i) {
    const auto& h = town.lights()[i];
    const Eigen::Matrix4d pose = cameraFor(h);
    const CameraImage img = R.renderView(w, cam, pose, weather("ClearNoon"), 0);
    bool all = true;
    for (int colour = 0; colour < 3 && all; ++colour) {
      const auto uv = project(cam, pose, lampCentre(h, colour));
      all = uv && inside(img, *uv) &&
            img.semantic[at(img, static_cast<int>(uv->x()), static_cast<int>(uv->y()))] ==
                cls(SemanticClass::TrafficLight);
    }
    if (all) head = static_cast<int>(i);
  }
  ASSERT_GE(head, 0) << "no traffic-light head among the first 40 is visible from 12 m in front";
  const auto& h = town.lights()[static_cast<size_t>(head)];
  const Eigen::Matrix4d pose = cameraFor(h);
  w.setLightTiming(h.junction, {2.0, 1.0, 1.0});

  // Mean colour over the 3x3 pixels around a lamp's projected centre.
  auto lampColour = [&](const CameraImage& img, int colour) {
    const auto uv = project(cam, pose, lampCentre(h, colour));
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    const int c = static_cast<int>(uv->x()), r = static_cast<int>(uv->y());
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const size_t i = at(img, c + dc, r + dr);
        EXPECT_EQ(img.semantic[i], cls(SemanticClass::TrafficLight))
            << "lamp " << colour << " of head " << head << " at (" << c + dc << ", " << r + dr
            << ")";
        for (int k = 0; k < 3; ++k) s[k] += img.rgb[3 * i + static_cast<size_t>(k)];
      }
    return Eigen::Vector3d(s / 9.0);
  };
  auto tickUntil = [&](LightState want) {
    for (int i = 0; i < 200 && w.lightState(h.junction, h.group) != want; ++i) w.tick();
    return w.lightState(h.junction, h.group) == want;
  };

  ASSERT_TRUE(tickUntil(LightState::Red));
  CameraImage img = R.renderView(w, cam, pose, weather("ClearNoon"), 0);
  Eigen::Vector3d red = lampColour(img, 0), green = lampColour(img, 2);
  std::printf("[ lights ] head %d, red phase: red lamp %s, green lamp %s\n", head, fmt(red).c_str(),
              fmt(green).c_str());
  EXPECT_TRUE(red.x() > 200 && red.y() < 90 && red.z() < 90)
      << "red phase: the red lamp should be bright red, got " << fmt(red);
  EXPECT_LT(green.maxCoeff(), 100)
      << "red phase: the green lamp should be dark, got " << fmt(green);

  ASSERT_TRUE(tickUntil(LightState::Green));
  img = R.renderView(w, cam, pose, weather("ClearNoon"), 0);
  red = lampColour(img, 0);
  green = lampColour(img, 2);
  std::printf("[ lights ] head %d, green phase: red lamp %s, green lamp %s\n", head,
              fmt(red).c_str(), fmt(green).c_str());
  EXPECT_TRUE(green.y() > 200 && green.x() < 120 && green.z() < 160)
      << "green phase: the green lamp should be bright green, got " << fmt(green);
  EXPECT_LT(red.maxCoeff(), 100) << "green phase: the red lamp should be dark, got " << fmt(red);
}

// A car waiting at a signalised stop line sees the light that holds it with
// the front rig: the near head stands above the camera's crop there, so every
// arm has a larger head across the junction, in view and not hidden.
TEST(Render, FromEveryStopLineTheFrontCameraSeesItsLight) {
  const CameraSpec front = loadRig("front").cameras.front();
  for (const char* name : {"Harbor", "Metro"}) {
    const TownPtr town = makeTown(name);
    World w(town);
    Renderer R(gl(), town);
    const std::vector<LampPlacement> placements = lampPlacements(*town);
    int n = 0, far_seen = 0, near_seen = 0;
    for (const TrafficLightHead& h : town->lights()) {
      const int head = n;
      const double travel = h.yaw + kPi;
      const Vec2 mid = (h.stop_line_a + h.stop_line_b) * 0.5;
      ActorState car;  // a sedan's box, its nose 0.5 m before the line
      car.extent = {2.3, 0.95, 0.75};
      const Vec2 c = mid - unitFromHeading(travel) * 2.8;
      car.position = {c.x(), c.y(), 0.75};
      car.yaw = travel;
      const Eigen::Matrix4d pose = cameraToWorld(car, front);
      const CameraImage img = R.renderView(w, front, pose, weather("ClearNoon"), 0);
      // The three lamps of head h at one mounting (scale 1 near, kFarHeadScale far).
      auto seen = [&](double k) {
        int lamps = 0;
        for (const LampPlacement& L : placements) {
          if (L.head != head || L.scale != static_cast<float>(k)) continue;
          const auto uv = project(front, pose, Eigen::Vector3d(L.p[0], L.p[1], L.p[2]));
          if (!uv || !inside(img, *uv) ||
              img.semantic[at(img, static_cast<int>(uv->x()), static_cast<int>(uv->y()))] !=
                  cls(SemanticClass::TrafficLight))
            return false;
          ++lamps;
        }
        return lamps == 3;
      };
      ++n;
      EXPECT_TRUE(h.has_far) << name << ": a head without a far-side one";
      far_seen += h.has_far && seen(kFarHeadScale);
      near_seen += seen(1.0);
    }
    std::printf("[ lights ] %s: from the stop line, %d of %d far-side heads in view, %d near\n",
                name, far_seen, n, near_seen);
    ASSERT_GT(n, 4) << name;
    EXPECT_GE(far_seen, 0.9 * n) << name;
  }
}

// ---------------------------------------------------------------------------
// 4. Weather moves the image statistics the expected way.

namespace {

struct Stats {
  Eigen::Vector3d mean;
  double far_lum_sd = 0, road_lum = 0;
  size_t far_n = 0, road_n = 0;
};

Stats statsOf(const CameraImage& img) {
  Stats s;
  s.mean = meanColour(img);
  double sum = 0, sum2 = 0, road = 0;
  for (size_t i = 0; i < img.depth.size(); ++i) {
    const double y = luminance(img, i);
    if (img.depth[i] > 60 && img.semantic[i] != cls(SemanticClass::Sky)) {
      sum += y;
      sum2 += y * y;
      ++s.far_n;
    }
    if (img.semantic[i] == cls(SemanticClass::Road)) {
      road += y;
      ++s.road_n;
    }
  }
  if (s.far_n > 1) {
    const double m = sum / static_cast<double>(s.far_n);
    s.far_lum_sd = std::sqrt(std::max(0.0, sum2 / static_cast<double>(s.far_n) - m * m));
  }
  if (s.road_n > 0) s.road_lum = road / static_cast<double>(s.road_n);
  return s;
}

}  // namespace

TEST(Render, WeatherChangesImageStatisticsInTheExpectedDirection) {
  World w(harbor());
  const StreetView& v = streetView();
  std::map<std::string, Stats> st;
  std::map<std::string, CameraImage> images;
  for (const Weather& wx : weatherPresets()) {
    images[wx.name] = harborRenderer().renderView(w, v.cam, v.pose, wx, 3);
    st[wx.name] = statsOf(images[wx.name]);
  }
  ASSERT_EQ(st.size(), 8u) << "eight distinct preset names";
  const Stats &noon = st["ClearNoon"], &sunset = st["ClearSunset"], &rain = st["HardRainNoon"],
              &wet = st["WetNoon"];
  ASSERT_GT(noon.far_n, 500u) << "the street view should have pixels more than 60 m away";
  ASSERT_GT(noon.road_n, 2000u) << "the street view should show the road";

  const double warm_noon = noon.mean.x() / noon.mean.z(),
               warm_sunset = sunset.mean.x() / sunset.mean.z();
  EXPECT_GT(warm_sunset, warm_noon) << "ClearSunset should be warmer (mean R / mean B) than "
                                       "ClearNoon: means "
                                    << fmt(sunset.mean) << " vs " << fmt(noon.mean);
  EXPECT_LT(rain.far_lum_sd, noon.far_lum_sd)
      << "HardRainNoon should have less contrast beyond 60 m: luminance sd " << rain.far_lum_sd
      << " (" << rain.far_n << " px) vs ClearNoon " << noon.far_lum_sd << " (" << noon.far_n
      << " px)";
  EXPECT_LT(wet.road_lum, noon.road_lum) << "WetNoon should darken the road: mean Road luminance "
                                         << wet.road_lum << " vs ClearNoon " << noon.road_lum;
  std::printf(
      "[ weather ] R/B noon %.3f sunset %.3f; far sd noon %.2f rain %.2f; road lum noon %.2f wet "
      "%.2f (ClearSunset %.2f, WetSunset %.2f)\n",
      warm_noon, warm_sunset, noon.far_lum_sd, rain.far_lum_sd, noon.road_lum, wet.road_lum,
      sunset.road_lum, st["WetSunset"].road_lum);

  // Every preset looks different from every other, train from test included.
  // The closest pair is ClearSunset / WetSunset (about 1 grey level apart):
  // under the low sun the wet road's darker albedo is largely made up for by
  // its reflection of the bright horizon, and the road is all that changes.
  const double kMargin = 0.5;  // grey levels, Euclidean over the mean RGB
  double closest = 1e9;
  std::string closest_pair;
  std::set<std::string> train, test;
  for (const Weather& a : weatherPresets()) {
    (a.split == "train" ? train : test).insert(a.name);
    EXPECT_TRUE(a.split == "train" || a.split == "test") << a.name << ": split " << a.split;
    for (const Weather& b : weatherPresets()) {
      if (a.name >= b.name) continue;
      const double d = (st[a.name].mean - st[b.name].mean).norm();
      if (d < closest) {
        closest = d;
        closest_pair = a.name + " / " + b.name;
      }
      EXPECT_GT(d, kMargin) << a.name << " " << fmt(st[a.name].mean) << " and " << b.name << " "
                            << fmt(st[b.name].mean) << " render nearly the same image";
    }
  }
  std::printf("[ weather ] closest pair of presets: %s, %.2f grey levels apart\n",
              closest_pair.c_str(), closest);
  EXPECT_EQ(train, (std::set<std::string>{"ClearNoon", "WetNoon", "HardRainNoon", "ClearSunset"}));
  EXPECT_EQ(test,
            (std::set<std::string>{"SoftRainSunset", "WetSunset", "CloudyNoon", "MidRainSunset"}));
  // The two splits' mean images differ too (the test weathers are not the train ones re-used).
  Eigen::Vector3d mtrain = Eigen::Vector3d::Zero(), mtest = Eigen::Vector3d::Zero();
  for (const auto& n : train) mtrain += st[n].mean / 4.0;
  for (const auto& n : test) mtest += st[n].mean / 4.0;
  EXPECT_GT((mtrain - mtest).norm(), 1.0) << fmt(mtrain) << " vs " << fmt(mtest);
}

// ---------------------------------------------------------------------------
// 5. Determinism.

namespace {

void expectSameBuffers(const CameraImage& a, const CameraImage& b, const std::string& what) {
  EXPECT_TRUE(a.rgb == b.rgb) << what << ": rgb differs";
  EXPECT_TRUE(a.depth == b.depth) << what << ": depth differs";
  EXPECT_TRUE(a.semantic == b.semantic) << what << ": semantic differs";
  EXPECT_TRUE(a.instance == b.instance) << what << ": instance differs";
}

}  // namespace

TEST(Render, SameStateRendersIdenticalBuffers) {
  World w(harbor());
  auto pop = populate(w, 12, 12, 5);
  for (int i = 0; i < 20; ++i) {
    driveSimple(w, pop, 5);
    w.tick();
  }
  const int ego = pop.vehicles[0];
  const CameraSpec cam = smallCamera(320, 200, 90);
  const Eigen::Matrix4d pose = cameraToWorld(w.actor(ego), cam);
  Renderer& A = harborRenderer();
  const Weather& clear = weather("ClearNoon");
  const Weather& rain = weather("HardRainNoon");

  const CameraImage a1 = A.renderView(w, cam, pose, clear, 1);
  const CameraImage a2 = A.renderView(w, cam, pose, clear, 1);
  ASSERT_EQ(a1.rgb.size(), 320u * 200u * 3);
  ASSERT_EQ(a1.depth.size(), 320u * 200u);
  expectSameBuffers(a1, a2, "same renderer, twice");
  const CameraImage r1 = A.renderView(w, cam, pose, rain, 7);
  const CameraImage r2 = A.renderView(w, cam, pose, rain, 7);
  expectSameBuffers(r1, r2, "rain, same frame");
  const CameraImage r3 = A.renderView(w, cam, pose, rain, 8);
  EXPECT_FALSE(r1.rgb == r3.rgb) << "another frame number should move the rain";
  EXPECT_TRUE(r1.depth == r3.depth) << "rain must not touch depth";
  EXPECT_TRUE(r1.semantic == r3.semantic) << "rain must not touch semantic";
  EXPECT_TRUE(r1.instance == r3.instance) << "rain must not touch instance";
  size_t changed = 0;
  for (size_t i = 0; i < r1.rgb.size(); ++i) changed += r1.rgb[i] != r3.rgb[i];
  EXPECT_GT(changed, 100u) << "rain moved only " << changed << " bytes between frames";

  // The front rig through render(), twice and from a second renderer.
  const Rig front = loadRig("front");
  const auto f1 = A.render(w, ego, front, clear, 2);
  const auto f2 = A.render(w, ego, front, clear, 2);
  ASSERT_EQ(f1.size(), 1u);
  expectSameBuffers(f1[0], f2[0], "front rig, twice");

  Renderer B(gl(), harbor());
  expectSameBuffers(a1, B.renderView(w, cam, pose, clear, 1), "second renderer");
  expectSameBuffers(r1, B.renderView(w, cam, pose, rain, 7), "second renderer, rain");
  expectSameBuffers(f1[0], B.render(w, ego, front, clear, 2)[0], "second renderer, front rig");
}

// ---------------------------------------------------------------------------
// 6. A missing EGL device is a clear error.

TEST(Render, MissingEglDeviceThrowsAClearError) {
  gl();  // the shared context exists; asking for another device must not disturb it
  try {
    GlContext bad(99);
    FAIL() << "GlContext(99) should throw: there is no EGL device 99 (got " << bad.platform()
           << ")";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("EGL"), std::string::npos) << "message should mention EGL: " << msg;
    std::printf("[ egl ] GlContext(99): %s\n", msg.c_str());
  }
  // The shared renderer still works afterwards.
  World w(harbor());
  const CameraSpec cam = smallCamera(32, 20, 90);
  const CameraImage img =
      harborRenderer().renderView(w, cam, streetView().pose, weather("ClearNoon"), 0);
  EXPECT_GT(meanColour(img).norm(), 10.0);
}

TEST(Render, ASecondContextComingAndGoingLeavesTheFirstWorking) {
  // Contexts of one process share the EGL display: the one that goes first
  // must not terminate it under the other (collect --learner holds two).
  harborRenderer();
  {
    GlContext other;
    Renderer r(other, harbor());
    World w(harbor());
    EXPECT_GT(meanColour(r.renderView(w, smallCamera(32, 20, 90), streetView().pose,
                                      weather("ClearNoon"), 0))
                  .norm(),
              10.0);
  }
  World w(harbor());
  const CameraImage img = harborRenderer().renderView(w, smallCamera(32, 20, 90), streetView().pose,
                                                      weather("ClearNoon"), 0);
  EXPECT_GT(meanColour(img).norm(), 10.0);
}

// ---------------------------------------------------------------------------
// 7. Rig geometry and rig files.

namespace {

void expectRigid(const CameraSpec& c) {
  const Eigen::Matrix4d T = c.extrinsics();
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  EXPECT_TRUE((R.transpose() * R).isIdentity(1e-12)) << c.name << ": rotation not orthonormal";
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12) << c.name;
  EXPECT_TRUE(T.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) << c.name;
  const Eigen::Vector3d t = T.block<3, 1>(0, 3);
  EXPECT_TRUE(t.isApprox(Eigen::Vector3d(c.x, c.y, c.z))) << c.name;
  const double yaw = c.yaw_deg * kPi / 180, pitch = c.pitch_deg * kPi / 180;
  // Optical axis along the mount yaw (pitch > 0 looks down), x to the right, y down.
  const Eigen::Vector3d z(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch),
                          -std::sin(pitch));
  EXPECT_TRUE(R.col(2).isApprox(z, 1e-12)) << c.name << ": optical axis " << R.col(2).transpose();
  EXPECT_TRUE(R.col(0).isApprox(Eigen::Vector3d(std::sin(yaw), -std::cos(yaw), 0), 1e-12))
      << c.name << ": image x should point to the mount's right";
  EXPECT_LT(R.col(1).z(), 0) << c.name << ": image y should point down";
}

std::filesystem::path tempDir() {
  const auto d = std::filesystem::temp_directory_path() /
                 ("dreamtown_render_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}

std::string writeFile(const std::string& name, const std::string& text) {
  const auto p = tempDir() / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string inputErrorOf(const std::string& spec) {
  try {
    loadRig(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

}  // namespace

TEST(Render, RigGeometryAndRigFiles) {
  const Rig front = loadRig("front");
  ASSERT_EQ(front.cameras.size(), 1u);
  const CameraSpec& f = front.cameras[0];
  EXPECT_EQ(f.width, 832);
  EXPECT_EQ(f.height, 320);
  const Eigen::Matrix3d K = f.intrinsics();
  EXPECT_NEAR(K(0, 0), 960.0 / (2 * std::tan(50.0 * kPi / 180)), 1e-9);
  EXPECT_NEAR(K(1, 1), K(0, 0), 1e-12);
  EXPECT_NEAR(K(0, 2), 416.0, 1e-12);
  EXPECT_NEAR(K(1, 2), 162.0, 1e-12);
  EXPECT_EQ(K(0, 1), 0.0);
  EXPECT_TRUE(K.row(2).isApprox(Eigen::RowVector3d(0, 0, 1)));
  expectRigid(f);

  const Rig s = loadRig("surround6");
  ASSERT_EQ(s.cameras.size(), 6u);
  std::vector<double> yaws;
  std::set<std::string> names;
  for (const auto& c : s.cameras) {
    EXPECT_EQ(c.width, 480) << c.name;
    EXPECT_EQ(c.height, 224) << c.name;
    EXPECT_NEAR(c.hfov_deg, 70.0, 1e-12) << c.name;
    expectRigid(c);
    yaws.push_back(std::fmod(c.yaw_deg + 360.0, 360.0));
    names.insert(c.name);
  }
  EXPECT_EQ(names.size(), 6u) << "camera names must be unique";
  std::sort(yaws.begin(), yaws.end());
  for (size_t i = 0; i < yaws.size(); ++i) {
    const double next = i + 1 < yaws.size() ? yaws[i + 1] : yaws[0] + 360.0;
    const double gap = next - yaws[i];
    EXPECT_LT(gap, s.cameras[0].hfov_deg)
        << "cameras at " << yaws[i] << " and " << next << " deg leave a blind gap";
    EXPECT_NEAR(gap, 60.0, 1e-9);
  }

  // A rig file.
  const std::string good = writeFile("good.yaml", R"(name: test_rig
cameras:
  - name: cam_a
    position: [1.2, -0.3, 1.6]
    yaw: 30
    pitch: 5
    fov: 80
    width: 64
    height: 48
    outputs: [rgb, depth]
  - name: cam_b
    position: [0, 0, 2]
    fov: 60
    width: 40
    height: 30
)");
  const Rig r = loadRig(good);
  EXPECT_EQ(r.name, "test_rig");
  ASSERT_EQ(r.cameras.size(), 2u);
  const CameraSpec& a = r.cameras[0];
  EXPECT_EQ(a.name, "cam_a");
  EXPECT_DOUBLE_EQ(a.x, 1.2);
  EXPECT_DOUBLE_EQ(a.y, -0.3);
  EXPECT_DOUBLE_EQ(a.z, 1.6);
  EXPECT_DOUBLE_EQ(a.yaw_deg, 30);
  EXPECT_DOUBLE_EQ(a.pitch_deg, 5);
  EXPECT_DOUBLE_EQ(a.hfov_deg, 80);
  EXPECT_EQ(a.width, 64);
  EXPECT_EQ(a.height, 48);
  EXPECT_TRUE(a.wants("rgb") && a.wants("depth"));
  EXPECT_FALSE(a.wants("semantic") || a.wants("instance"));
  EXPECT_EQ(r.cameras[1].outputs.size(), 4u) << "outputs default to all four";
  expectRigid(a);
  EXPECT_NEAR(a.intrinsics()(0, 2), 32.0, 1e-12);
  EXPECT_NEAR(a.intrinsics()(1, 2), 24.0, 1e-12);

  // It renders, with only the outputs it asks for.
  World w(harbor());
  const int ego = w.spawnVehicle("sedan", harbor()->vehicleSpawns()[0].pose);
  for (int i = 0; i < 5; ++i) w.tick();
  const auto imgs = harborRenderer().render(w, ego, r, weather("ClearNoon"), 0);
  ASSERT_EQ(imgs.size(), 2u);
  EXPECT_EQ(imgs[0].width, 64);
  EXPECT_EQ(imgs[0].height, 48);
  EXPECT_EQ(imgs[0].rgb.size(), 64u * 48u * 3);
  EXPECT_EQ(imgs[0].depth.size(), 64u * 48u);
  EXPECT_TRUE(imgs[0].semantic.empty() && imgs[0].instance.empty())
      << "cam_a asked for rgb and depth only";
  EXPECT_EQ(imgs[1].semantic.size(), 40u * 30u);

  // Bad files name the problem.
  const std::string no_fov = writeFile("no_fov.yaml", R"(cameras:
  - name: cam
    position: [0, 0, 1.5]
    width: 64
    height: 48
)");
  std::string msg = inputErrorOf(no_fov);
  EXPECT_NE(msg.find("fov"), std::string::npos) << msg;
  EXPECT_NE(msg.find(no_fov), std::string::npos) << "should name the file: " << msg;
  const std::string bad_out = writeFile("bad_output.yaml", R"(cameras:
  - name: cam
    position: [0, 0, 1.5]
    fov: 90
    width: 64
    height: 48
    outputs: [rgb, normals]
)");
  msg = inputErrorOf(bad_out);
  EXPECT_NE(msg.find("unknown output"), std::string::npos) << msg;
  EXPECT_NE(msg.find("normals"), std::string::npos) << msg;
  msg = inputErrorOf("nope");
  EXPECT_NE(msg.find("nope"), std::string::npos) << msg;
  EXPECT_NE(msg.find("front"), std::string::npos) << msg;
  EXPECT_NE(msg.find("surround6"), std::string::npos) << msg;
  std::filesystem::remove_all(tempDir());
}

// ---------------------------------------------------------------------------
// 8. Actors are drawn batched, every one of them.

TEST(Render, EveryActorIsDrawnInAHandfulOfDrawCalls) {
  const Rig front = loadRig("front");
  Renderer& R = harborRenderer();
  const Weather& clear = weather("ClearNoon");
  // Ego on open ground in both worlds; only one also has 30 vehicles and 30 walkers.
  World busy(harbor()), empty(harbor());
  const Pose2 ego_pose{openGround(*harbor()), kPi / 2};  // looking north, at the town
  const int ego_busy = busy.spawnVehicle("sedan", ego_pose);
  const int ego_empty = empty.spawnVehicle("sedan", ego_pose);
  auto pop = populate(busy, 30, 30, 11);
  for (int i = 0; i < 20; ++i) {
    driveSimple(busy, pop, 11);
    busy.tick();
    empty.tick();
  }
  ASSERT_EQ(busy.actorIds(ActorKind::Vehicle).size(), 31u);
  ASSERT_EQ(busy.actorIds(ActorKind::Walker).size(), 30u);

  R.render(empty, ego_empty, front, clear, 0);
  const RenderStats lone = R.stats();
  R.render(busy, ego_busy, front, clear, 0);
  const RenderStats full = R.stats();
  EXPECT_LT(full.draw_calls, 20) << "a front-rig frame with 61 actors took " << full.draw_calls
                                 << " draw calls: actors should be instanced";
  // Extra actors add at most one call per new mesh kind (blueprints, walker) and
  // pass (the sun's shadow, then each camera), however many of them there are.
  const int mesh_kinds = static_cast<int>(vehicleBlueprints().size()) + 1;
  EXPECT_LE(full.draw_calls - lone.draw_calls,
            mesh_kinds * (1 + static_cast<int>(front.cameras.size())))
      << full.draw_calls << " draw calls with 61 actors, " << lone.draw_calls << " with the ego";
  // Actors are not culled: each camera draws every actor's triangles.
  size_t actor_tris = 0;
  for (const ActorState& a : busy.snapshot().actors) {
    if (a.id == ego_busy) continue;
    actor_tris += a.kind == ActorKind::Vehicle ? buildVehicleMesh(a.blueprint).triangles()
                                               : buildWalkerMesh().triangles();
  }
  EXPECT_EQ(full.drawn_triangles - lone.drawn_triangles, actor_tris * front.cameras.size())
      << "drawn triangles: " << full.drawn_triangles << " with actors, " << lone.drawn_triangles
      << " without";

  // From inside the town (surround6 on one of the cars): every instance id in
  // the images is a real actor, with the semantic class of its kind.
  const Rig s6 = loadRig("surround6");
  const auto images = R.render(busy, pop.vehicles[0], s6, clear, 0);
  EXPECT_LT(R.stats().draw_calls, 10 * static_cast<int>(s6.cameras.size()) + 10)
      << "surround6: " << R.stats().draw_calls << " draw calls";
  std::map<uint32_t, ActorKind> kinds;
  for (const ActorState& a : busy.snapshot().actors)
    kinds[static_cast<uint32_t>(a.id + 1)] = a.kind;
  std::set<uint32_t> seen;
  int mismatched = 0, unknown = 0;
  for (const auto& img : images)
    for (size_t i = 0; i < img.instance.size(); ++i) {
      const uint32_t id = img.instance[i];
      if (id == 0) continue;
      seen.insert(id);
      const auto it = kinds.find(id);
      if (it == kinds.end()) {
        ++unknown;
        continue;
      }
      const uint8_t want = it->second == ActorKind::Vehicle ? cls(SemanticClass::Vehicle)
                                                            : cls(SemanticClass::Pedestrian);
      mismatched += img.semantic[i] != want;
    }
  EXPECT_EQ(unknown, 0) << "pixels with an instance id that is no actor";
  EXPECT_EQ(mismatched, 0) << "actor pixels whose semantic class is not their kind's";
  EXPECT_GE(seen.size(), 3u) << "surround6 inside the town should see several actors";
  std::printf(
      "[ actors ] front rig: %d draw calls (%d without actors); surround6 sees %zu actors\n",
      full.draw_calls, lone.draw_calls, seen.size());
}
