// The renderer's tests, part 1: geometry against the exported camera model and
// against Bullet, and what the lights show. One GL context and one Harbor
// renderer are shared by every test (tests/render_support.h); the cameras are
// small where a full rig is not the point. Part 2: test_render_looks.cpp.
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

#include "tests/render_support.h"
#include "tests/support.h"
#include "world/render/renderer.h"
#include "world/render/scene.h"
#include "world/render/semantic.h"
#include "world/rig.h"
#include "world/towns/town_catalog.h"
#include "world/weather.h"
#include "world/world.h"

using namespace dt;
using namespace dt::test;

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
  // The named towns have more than 4 heads; the imported four-way junction 4.
  const std::vector<std::pair<std::string, int>> towns = {
      {"Harbor", 5},
      {"Metro", 5},
      {std::string(DT_SOURCE_DIR) + "/tests/data/opendrive/junction4.xodr", 4}};
  for (const auto& [name, min_heads] : towns) {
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
                name.c_str(), far_seen, n, near_seen);
    ASSERT_GE(n, min_heads) << name;
    EXPECT_GE(far_seen, 0.9 * n) << name;
  }
}
