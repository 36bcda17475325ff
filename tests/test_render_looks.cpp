// The renderer's tests, part 2: what the weather does to the pixels,
// determinism, EGL errors and contexts, rigs, draw calls
// (tests/render_support.h holds the shared context and helpers).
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

#include "agents/driven_scenario.h"
#include "agents/episode.h"
#include "agents/scenario.h"
#include "tests/render_support.h"
#include "tests/support.h"
#include "world/bev.h"
#include "world/render/renderer.h"
#include "world/render/scene.h"
#include "world/render/semantic.h"
#include "world/rig.h"
#include "world/util/input_error.h"
#include "world/weather.h"
#include "world/world.h"

using namespace dt;
using namespace dt::test;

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
  ScenarioSpec spec;
  spec.route_seed = 5;
  spec.vehicles = 12;
  spec.walkers = 12;
  DrivenScenario scene(harbor(), spec);
  for (int i = 0; i < 20; ++i) scene.step();
  const World& w = scene.world();
  const int ego = scene.ego();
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

  // Suns in turn (worlds of several weathers on one renderer, as Envs
  // stepped in turn): the static shadows of a recent sun are kept, and the
  // pixels are those of a renderer that never saw another sun.
  const Weather& sunset = weather("ClearSunset");
  const CameraImage s1 = A.renderView(w, cam, pose, sunset, 1);
  EXPECT_FALSE(s1.rgb == a1.rgb) << "another sun should move the shadows";
  expectSameBuffers(a1, A.renderView(w, cam, pose, clear, 1), "noon after sunset");
  expectSameBuffers(s1, A.renderView(w, cam, pose, sunset, 1), "sunset after noon");
  Renderer C(gl(), harbor());
  expectSameBuffers(s1, C.renderView(w, cam, pose, sunset, 1), "sunset, a new renderer");
}

// A fork of a busy episode, driven as the original, shows the same pictures:
// camera buffers and BEV labels byte for byte.
TEST(RenderLooks, AForkShowsWhatTheOriginalShows) {
  ScenarioSpec spec;
  spec.route_seed = 3;
  spec.vehicles = 40;
  spec.walkers = 60;
  DrivenScenario scene(harbor(), spec, true);
  for (int i = 0; i < 30; ++i) scene.step();
  auto twin = scene.fork();
  const Rig front = loadRig("front");
  const BevRenderer bev(harbor());
  const auto bevOf = [&](DrivenScenario& s) {
    const Snapshot now = s.world().snapshot();
    const ActorState ego = s.world().actor(s.ego());
    s.step();
    const Snapshot next = s.world().snapshot();
    return bev.frame(now, &next, ego, s.routeMap());
  };
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 7; ++i) scene.step(), twin->step();
    const auto a =
        harborRenderer().render(scene.world(), scene.ego(), front, weather("ClearNoon"), 1);
    const auto b =
        harborRenderer().render(twin->world(), twin->ego(), front, weather("ClearNoon"), 1);
    expectSameBuffers(a[0], b[0], "fork, front camera");
    const BevFrame x = bevOf(scene), y = bevOf(*twin);
    EXPECT_TRUE(x.label.bits == y.label.bits) << "BEV label of the fork";
    EXPECT_TRUE(x.instances.id == y.instances.id && x.instances.flow == y.instances.flow)
        << "BEV instances of the fork";
  }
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
  // The same episode's start twice (the ego where its route begins); only
  // one has 30 vehicles and 30 walkers besides.
  ScenarioSpec alone;
  alone.route_seed = 11;
  ScenarioSpec crowded = alone;
  crowded.vehicles = 30;
  crowded.walkers = 30;
  Scenario with(harbor(), crowded), without(harbor(), alone);
  World &busy = with.world(), &empty = without.world();
  const int ego_busy = with.ego(), ego_empty = without.ego();
  ASSERT_EQ(busy.actorIds(ActorKind::Vehicle).size(), 31u);
  ASSERT_EQ(busy.actorIds(ActorKind::Walker).size(), 30u);

  R.render(empty, ego_empty, front, clear, 0);
  const RenderStats lone = R.stats();
  R.render(busy, ego_busy, front, clear, 0);
  const RenderStats full = R.stats();
  EXPECT_LT(full.draw_calls, 20) << "a front-rig frame with 61 actors took " << full.draw_calls
                                 << " draw calls: actors should be instanced";
  // Extra actors add at most one call per new mesh kind (blueprints, walker) and
  // camera, however many of them there are (their shadows join the decals' draws).
  const int mesh_kinds = static_cast<int>(vehicleBlueprints().size()) + 1;
  EXPECT_LE(full.draw_calls - lone.draw_calls, mesh_kinds * static_cast<int>(front.cameras.size()))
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

  // From inside the town, 20 ticks on (surround6 on the car with the most
  // actors within 25 m): every instance id in the images is a real actor,
  // with the semantic class of its kind.
  test::Constant hold({0, 1, 0});
  runEpisode(busy, {ego_busy, &hold}, with.others(), {}, 20, with.controllers());
  const Snapshot now = busy.snapshot();
  int viewer = ego_busy;
  size_t most = 0;
  for (const ActorState& a : now.actors) {
    if (a.kind != ActorKind::Vehicle) continue;
    size_t near = 0;
    for (const ActorState& b : now.actors)
      near += b.id != a.id &&
              std::hypot(b.position[0] - a.position[0], b.position[1] - a.position[1]) < 25.0;
    if (near > most) most = near, viewer = a.id;
  }
  const Rig s6 = loadRig("surround6");
  const auto images = R.render(busy, viewer, s6, clear, 0);
  // Per camera: the actor meshes and lamps, the town's solids, its two flat
  // classes, their two shadow planes and the sky.
  const int per_camera = mesh_kinds + 1 + 1 + 2 + 2 + 1;
  EXPECT_LE(R.stats().draw_calls, per_camera * static_cast<int>(s6.cameras.size()))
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
