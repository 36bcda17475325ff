// Renders a World's cameras with OpenGL 4.5 (headless EGL): one pass per
// camera writes RGB, depth (metres), semantic class and instance id through
// multiple render targets; a shadow pass per rig frame casts the sun.
// The Town mesh is uploaded once; actors and traffic-light lamps are drawn
// instanced from the World's state each frame. Renderers never change a World.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "world/render/gl_context.h"
#include "world/rig.h"
#include "world/weather.h"
#include "world/world.h"

namespace dt {

struct CameraImage {
  std::string camera;
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;        // width*height*3, row 0 at the top
  std::vector<float> depth;        // metres along the optical axis (planar depth)
  std::vector<uint8_t> semantic;   // SemanticClass ids
  std::vector<uint32_t> instance;  // actor id + 1, 0 for the static world
};

struct RenderStats {
  size_t town_triangles = 0;
  size_t drawn_triangles = 0;  // last frame, after culling, all cameras
  int draw_calls = 0;          // last frame, all cameras and passes
};

class Renderer {
 public:
  // Builds and uploads the Town's meshes. The context must be current.
  Renderer(GlContext& ctx, TownPtr town);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Every camera of `rig` mounted on actor `ego` (any actor id of the World;
  // the ego itself is drawn too, as a camera on a real car sees its bonnet).
  // `frame` seeds the rain, so the same frame renders the same pixels.
  std::vector<CameraImage> render(const World& world, int ego, const Rig& rig,
                                  const Weather& weather, uint64_t frame);
  // From an explicit camera-to-world pose (4x4, camera frame as OpenCV's).
  CameraImage renderView(const World& world, const CameraSpec& cam,
                         const Eigen::Matrix4d& cam_to_world, const Weather& weather,
                         uint64_t frame);

  // Benchmark baseline: the same triangles (the whole Town, unculled, plus the
  // actors) into the same targets with a trivial shader and no shadow pass.
  void renderBare(const World& world, const CameraSpec& cam, const Eigen::Matrix4d& cam_to_world);
  // Bench helper: render without reading back (measures GPU work), then finish.
  void renderNoReadback(const World& world, int ego, const Rig& rig, const Weather& weather,
                        uint64_t frame);

  const RenderStats& stats() const { return stats_; }
  const std::string& glRenderer() const;

  struct Impl;  // opaque: GL objects and meshes

 private:
  std::unique_ptr<Impl> impl_;
  RenderStats stats_;
};

// One EGL context per thread and one Renderer per town on it, made on the
// thread's first use and freed when the thread ends: for what renders beside
// an Episode (an environment's cameras, a learned agent's, evaluation videos).
// Each thread renders on its own context, so environments stepped on several
// threads at once (dreamtown.VectorEnv) render side by side, with the same
// pixels as on one. The context is made current on every call.
Renderer& sharedRenderer(const TownPtr& town);

// Camera-to-world pose of a camera mounted on an actor.
Eigen::Matrix4d cameraToWorld(const ActorState& ego, const CameraSpec& cam);

}  // namespace dt
