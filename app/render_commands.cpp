// `dreamtown render` and `dreamtown bench render`: the cameras and the BEV label
// of an episode's ego, in the scene every other command drives (a Scenario
// with its traffic and walkers, the ego's expert on its route, stepped
// through the one Episode loop).
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "agents/driven_scenario.h"
#include "app/commands.h"
#include "world/bev.h"
#include "world/render/gl_context.h"
#include "world/render/outputs.h"
#include "world/render/renderer.h"
#include "world/rig.h"
#include "world/towns/town_catalog.h"
#include "world/util/io.h"
#include "world/weather.h"

namespace dt::app {

using nlohmann::json;

namespace {

ScenarioSpec sceneSpec(const std::string& weather, uint64_t seed, int vehicles, int walkers) {
  ScenarioSpec s;
  s.weather = weather;
  s.route_seed = seed;
  s.vehicles = vehicles;
  s.walkers = walkers;
  s.shrink_route = true;
  return s;
}

}  // namespace

int renderCommand(const RenderArgs& a) {
  namespace fs = std::filesystem;
  const uint64_t seed = parseSeed(a.seed);
  TownPtr town = makeTown(a.town);
  const Weather weather = weatherByName(a.weather);
  const Rig rig = loadRig(a.rig);
  if (a.out.empty()) throw InputError("render: --out DIR is required");
  if (a.ticks < 0) throw InputError("render: --ticks must be >= 0");
  fs::create_directories(a.out);
  DrivenScenario scene(town, sceneSpec(a.weather, seed, a.vehicles, a.walkers));
  for (int i = 0; i < a.ticks; ++i) scene.step();
  World& w = scene.world();
  const int ego = scene.ego();
  const Snapshot now = w.snapshot();
  const ActorState ego_state = w.actor(ego);
  const std::vector<Vec2> route = scene.routeMap();
  GlContext ctx;
  Renderer renderer(ctx, town);
  auto t0 = std::chrono::steady_clock::now();
  const auto images = renderer.render(w, ego, rig, w.config().weather, w.tickIndex());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  scene.step();  // the label's flow needs the next tick
  const Snapshot next = w.snapshot();
  BevRenderer bev(town);
  const BevFrame frame = bev.frame(now, &next, ego_state, route);
  for (const auto& img : images) writeCameraImages(a.out, img);
  writeBevPng((fs::path(a.out) / "bev.png").string(), frame.label);
  writeRoutePng((fs::path(a.out) / "route.png").string(), frame.route);
  char title[256];
  std::snprintf(title, sizeof title, "%s  %s  rig %s  tick %llu  seed %llu  (%s)",
                town->name().c_str(), weather.name.c_str(), rig.name.c_str(),
                static_cast<unsigned long long>(now.tick), static_cast<unsigned long long>(seed),
                renderer.glRenderer().c_str());
  writeContactSheet((fs::path(a.out) / "sheet.png").string(), images, frame, title);
  json cams = json::array();
  for (const auto& c : rig.cameras) cams.push_back(cameraJson(c));
  json j = {{"town", town->name()},
            {"weather", a.weather},
            {"rig", rig.name},
            {"seed", seed},
            {"tick", now.tick},
            {"time_s", now.time},
            {"ego",
             {{"id", ego},
              {"position", ego_state.position},
              {"yaw", ego_state.yaw},
              {"speed", ego_state.speed}}},
            {"renderer", renderer.glRenderer()},
            {"render_ms", ms},
            {"cameras", cams}};
  writeJson((fs::path(a.out) / "frame.json").string(), j);
  std::printf(
      "rendered %zu camera(s) of rig %s in %s / %s at tick %llu (%.1f ms, first frame includes "
      "shader compile)\n",
      images.size(), rig.name.c_str(), town->name().c_str(), a.weather.c_str(),
      static_cast<unsigned long long>(now.tick), ms);
  std::printf(
      "wrote %s/{<camera>_rgb,_depth,_semantic,_instance}.png, bev.png, route.png, sheet.png, "
      "frame.json\n",
      a.out.c_str());
  return 0;
}

int benchRender(const BenchRenderArgs& a) {
  using clock = std::chrono::steady_clock;
  TownPtr town = makeTown(a.town);
  weatherByName(a.weather);  // InputError lists the weathers
  const Rig rig = loadRig(a.rig);
  DrivenScenario scene(town, sceneSpec(a.weather, 1, 30, 30));
  for (int i = 0; i < 20; ++i) scene.step();
  World& w = scene.world();
  const Weather& weather = w.config().weather;
  const int ego = scene.ego();
  GlContext ctx;
  Renderer r(ctx, town);
  BevRenderer bev(town);
  // Warm up: shader variants compile on first use.
  r.render(w, ego, rig, weather, 0);
  for (const auto& c : rig.cameras) r.renderBare(w, c, cameraToWorld(w.actor(ego), c));
  double full_s = 0, bare_s = 0, draw_s = 0, labels_s = 0;
  size_t triangles = 0, drawn = 0;
  int calls = 0;
  for (int i = 0; i < a.frames; ++i) {
    scene.step();
    const ActorState e = w.actor(ego);
    auto t0 = clock::now();
    auto imgs = r.render(w, ego, rig, weather, w.tickIndex());
    auto t1 = clock::now();
    drawn = r.stats().drawn_triangles;
    calls = r.stats().draw_calls;
    r.renderNoReadback(w, ego, rig, weather, w.tickIndex());
    auto t2 = clock::now();
    for (const auto& c : rig.cameras) r.renderBare(w, c, cameraToWorld(e, c));
    auto t3 = clock::now();
    triangles = r.stats().drawn_triangles;
    const Snapshot s = w.snapshot();
    auto t4 = clock::now();
    const BevFrame f = bev.frame(s, nullptr, e, {});
    auto t5 = clock::now();
    full_s += std::chrono::duration<double>(t1 - t0).count();
    draw_s += std::chrono::duration<double>(t2 - t1).count();
    bare_s += std::chrono::duration<double>(t3 - t2).count();
    labels_s += std::chrono::duration<double>(t5 - t4).count();
    (void)imgs;
    (void)f;
  }
  const auto& c0 = rig.cameras.front();
  json j = {{"rig", rig.name},
            {"cameras", rig.cameras.size()},
            {"width", c0.width},
            {"height", c0.height},
            {"town", town->name()},
            {"weather", a.weather},
            {"frames", a.frames},
            {"triangles", triangles},
            {"drawn_triangles", drawn},
            {"draw_calls", calls},
            {"rig_frames_per_s", a.frames / full_s},
            {"render_only_frames_per_s", a.frames / draw_s},
            {"baseline_frames_per_s", a.frames / bare_s},
            {"ratio", bare_s / full_s},
            {"ratio_render_only", bare_s / draw_s},
            {"labels_ms_per_tick", 1000 * labels_s / a.frames},
            {"renderer", r.glRenderer()}};
  std::printf("bench render: rig %s (%zu x %dx%d) in %s, %s, %d frames\n", rig.name.c_str(),
              rig.cameras.size(), c0.width, c0.height, town->name().c_str(), r.glRenderer().c_str(),
              a.frames);
  std::printf("  rig frames/s, all outputs read back   %7.1f\n",
              j["rig_frames_per_s"].get<double>());
  std::printf(
      "  rig frames/s, drawn, not read back    %7.1f  (%zu triangles after culling, %d draw "
      "calls)\n",
      j["render_only_frames_per_s"].get<double>(), drawn, calls);
  std::printf("  bare draw of all %zu triangles      %7.1f frames/s\n", triangles,
              j["baseline_frames_per_s"].get<double>());
  std::printf("  ratio                                 %7.3f  (render only: %.3f)\n",
              j["ratio"].get<double>(), j["ratio_render_only"].get<double>());
  std::printf("  BEV label + instances + route         %7.3f ms per tick\n",
              j["labels_ms_per_tick"].get<double>());
  if (!a.json.empty()) writeJson(a.json, j);
  return 0;
}

}  // namespace dt::app
