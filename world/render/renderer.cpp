#include "world/render/renderer.h"

#include <epoxy/gl.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "world/render/camera_math.h"
#include "world/render/gl_resources.h"
#include "world/render/look.h"
#include "world/render/renderer_impl.h"
#include "world/render/scene.h"
#include "world/render/shaders.h"
#include "world/render/shadows.h"

namespace dt {

using namespace gl;

namespace {

using Mat4f = Eigen::Matrix4f;
// Tiles farther than this are not drawn (fog has mostly hidden them): llvmpipe
// runs vertex work on one thread, and distant tiles are all vertices.
constexpr float kDrawDistance = 220.0f;
constexpr float kDetailDistance = 90.0f;  // poles, lamp posts, signs: a few pixels beyond this

constexpr unsigned kindBit(TileKind k) { return 1u << static_cast<unsigned>(k); }
// Tiles that cast the sun's shadow (and are drawn with the solid shader), and
// the flat ones that receive it: at road level, and the sidewalks' tops.
constexpr unsigned kCasters = kindBit(TileKind::Solid) | kindBit(TileKind::Detail);
constexpr unsigned kRoadLevel = kindBit(TileKind::Flat) | kindBit(TileKind::Ground);
constexpr unsigned kSidewalks = kindBit(TileKind::Sidewalk);
constexpr unsigned kFlats = kRoadLevel | kSidewalks;
// Stencil values of the pixels whose visible surface receives shadows on the
// plane of ShadowPlane p: p + 1 (0: anything else). A decal darkens a pixel of
// its plane once and zeroes it, so overlapping shadows do not darken twice.
constexpr GLint stencilOf(ShadowPlane p) { return static_cast<GLint>(p) + 1; }

// Squared distance in the ground plane from the eye to a tile's box (0 inside).
float groundDistance2(const Eigen::Vector3f& eye, const Tile& t) {
  float d = 0;
  for (int a = 0; a < 2; ++a) {
    const float c = std::clamp(eye[a], t.lo[a], t.hi[a]) - eye[a];
    d += c * c;
  }
  return d;
}

// Draws to the colour target only (the id target kept), or to both again.
void drawToColourOnly(GLuint fbo, bool only) {
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0,
                          only ? GLenum{GL_NONE} : GLenum{GL_COLOR_ATTACHMENT1}};
  glNamedFramebufferDrawBuffers(fbo, 2, bufs);
}

// The shadow decals' positions, one buffer so that each plane's are one
// multi-draw: the static scene's (set when the sun moves) followed by the
// actors' (set every frame) in room kept after them.
struct ShadowBuffer {
  GLuint vao = 0, vbo = 0;
  size_t statics = 0, room = 0;  // vertices
  void create() {
    glCreateVertexArrays(1, &vao);
    glCreateBuffers(1, &vbo);
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, sizeof(Eigen::Vector3f));
    glEnableVertexArrayAttrib(vao, 0);
    glVertexArrayAttribFormat(vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(vao, 0, 0);
  }
  void allocate(const std::vector<Eigen::Vector3f>& fixed, size_t actor_room) {
    statics = fixed.size();
    room = actor_room;
    glNamedBufferData(vbo, static_cast<GLsizeiptr>((statics + room) * sizeof(Eigen::Vector3f)),
                      nullptr, GL_DYNAMIC_DRAW);
    if (statics > 0)
      glNamedBufferSubData(vbo, 0, static_cast<GLsizeiptr>(statics * sizeof(Eigen::Vector3f)),
                           fixed.data());
  }
  // The actors' vertices after the static ones (growing the room if needed).
  void setActors(const std::vector<Eigen::Vector3f>& fixed, const std::vector<Eigen::Vector3f>& v) {
    if (v.size() > room) allocate(fixed, 2 * v.size());
    if (!v.empty())
      glNamedBufferSubData(vbo, static_cast<GLintptr>(statics * sizeof(Eigen::Vector3f)),
                           static_cast<GLsizeiptr>(v.size() * sizeof(Eigen::Vector3f)), v.data());
  }
  void release() {
    glDeleteVertexArrays(1, &vao);
    glDeleteBuffers(1, &vbo);
  }
};

Eigen::Vector4f paint(int id) {
  static const float colours[][3] = {
      {0.75f, 0.1f, 0.1f},  {0.1f, 0.25f, 0.6f},  {0.85f, 0.85f, 0.85f}, {0.12f, 0.12f, 0.13f},
      {0.55f, 0.57f, 0.6f}, {0.1f, 0.45f, 0.25f}, {0.85f, 0.65f, 0.1f},  {0.35f, 0.2f, 0.45f}};
  const auto& c = colours[(static_cast<unsigned>(id) * 2654435761u >> 16) % 8];
  return {c[0], c[1], c[2], 0.0f};
}

}  // namespace

Eigen::Matrix4d cameraToWorld(const ActorState& ego, const CameraSpec& cam) {
  Eigen::Matrix4d body = Eigen::Matrix4d::Identity();
  body.block<3, 3>(0, 0) = (Eigen::AngleAxisd(ego.yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(ego.pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(ego.roll, Eigen::Vector3d::UnitX()))
                               .toRotationMatrix();
  // The ego frame's origin is the vehicle's bounding-box centre projected to the ground.
  body.block<3, 1>(0, 3) =
      Eigen::Vector3d(ego.position[0], ego.position[1], ego.position[2] - ego.extent[2]);
  return body * cam.extrinsics();
}

struct Renderer::Impl {
  GlContext* ctx = nullptr;
  TownPtr town;
  Mesh town_mesh;
  GpuMesh town_gpu, lamp_gpu, walker_gpu;
  std::vector<GpuMesh> vehicle_gpu;
  std::vector<LampPlacement> lamps;
  // Scene programs: solids (and actors), flat surfaces dry, flat surfaces wet.
  GLuint solid_prog = 0, flat_dry_prog = 0, flat_wet_prog = 0, sky_prog = 0, rain_prog = 0,
         bare_prog = 0, decal_prog = 0;
  GLuint empty_vao = 0;
  std::map<std::tuple<int, int, int>, Targets> targets;  // (width, height, slot)
  // Shadows: the static scene's for the sun they were built for, the actors'
  // each frame (both planes; actor_first / actor_count per plane).
  std::vector<std::vector<CasterBox>> vehicle_casters;
  std::vector<CasterBox> walker_casters;
  ShadowMesh static_shadows;
  Eigen::Vector3f static_sun{0, 0, 0};
  ShadowBuffer shadow_gpu;
  GLint actor_first[2] = {0, 0};
  GLsizei actor_count[2] = {0, 0};

  // Camera k of a rig frame draws into targets of its own, so that its
  // readback can run while the next camera is drawn.
  Targets& targetFor(int w, int h, int slot) {
    auto it = targets.find({w, h, slot});
    if (it == targets.end()) {
      Targets t;
      t.create(w, h);
      it = targets.emplace(std::make_tuple(w, h, slot), t).first;
    }
    return it->second;
  }

  // Actor instances from the World's state; lamp instances from its lights;
  // the actors' shadows for a sun in direction *sun (none without one).
  void updateInstances(const World& world, const Eigen::Vector3f* sun) {
    std::vector<std::vector<Instance>> per_bp(vehicle_gpu.size());
    std::vector<Instance> walkers;
    std::vector<Eigen::Vector3f> shadow[2], corners;
    for (const ActorState& a : world.snapshot().actors) {
      Eigen::Affine3f m = Eigen::Affine3f::Identity();
      m.translate(Eigen::Vector3f(static_cast<float>(a.position[0]),
                                  static_cast<float>(a.position[1]),
                                  static_cast<float>(a.position[2] - a.extent[2])));
      m.rotate(Eigen::AngleAxisf(static_cast<float>(a.yaw), Eigen::Vector3f::UnitZ()));
      m.rotate(Eigen::AngleAxisf(static_cast<float>(a.pitch), Eigen::Vector3f::UnitY()));
      m.rotate(Eigen::AngleAxisf(static_cast<float>(a.roll), Eigen::Vector3f::UnitX()));
      const uint32_t id = static_cast<uint32_t>(a.id + 1);
      // One polygon per actor and plane: the hull of all its boxes' shadows.
      if (sun) {
        corners.clear();
        for (const CasterBox& b : a.kind == ActorKind::Vehicle
                                      ? vehicle_casters[static_cast<size_t>(a.blueprint)]
                                      : walker_casters) {
          const auto c = boxCorners(b, m.matrix());
          corners.insert(corners.end(), c.begin(), c.end());
        }
        for (ShadowPlane p : {ShadowPlane::Road, ShadowPlane::Sidewalk})
          appendHullShadow(corners, *sun, shadowPlaneZ(p), shadow[static_cast<int>(p)]);
      }
      const float lit = sun ? sunShare(a) : 1.0f;
      if (a.kind == ActorKind::Vehicle)
        per_bp[static_cast<size_t>(a.blueprint)].push_back(
            makeInstance(m.matrix(), paint(a.id), id, lit));
      else
        walkers.push_back(makeInstance(m.matrix(), paint(a.id + 3) * 0.9f, id, lit));
    }
    for (size_t b = 0; b < vehicle_gpu.size(); ++b) vehicle_gpu[b].setInstances(per_bp[b]);
    walker_gpu.setInstances(walkers);
    walker_count = static_cast<GLsizei>(walkers.size());
    vehicle_counts.assign(per_bp.size(), 0);
    for (size_t b = 0; b < per_bp.size(); ++b)
      vehicle_counts[b] = static_cast<GLsizei>(per_bp[b].size());
    std::vector<Instance> li;
    const Eigen::Vector3f lamp_colours[3] = {
        {1.0f, 0.12f, 0.08f}, {1.0f, 0.75f, 0.1f}, {0.15f, 1.0f, 0.35f}};
    for (const auto& L : lamps) {
      const auto& head = town->lights()[static_cast<size_t>(L.head)];
      const LightState s = world.lightState(head.junction, head.group);
      const int on = s == LightState::Red ? 0 : (s == LightState::Yellow ? 1 : 2);
      Eigen::Affine3f m = Eigen::Affine3f::Identity();
      m.translate(Eigen::Vector3f(L.p[0], L.p[1], L.p[2]));
      m.rotate(Eigen::AngleAxisf(L.yaw, Eigen::Vector3f::UnitZ()));
      m.scale(0.16f * L.scale);
      const bool lit = on == L.colour;
      Eigen::Vector4f tint;
      tint << lamp_colours[L.colour] * (lit ? 1.0f : 0.18f), lit ? 1.0f : 0.0f;
      li.push_back(makeInstance(m.matrix(), tint, 0));
    }
    lamp_gpu.setInstances(li);
    lamp_count = static_cast<GLsizei>(li.size());
    if (!sun) return;
    actor_count[0] = static_cast<GLsizei>(shadow[0].size());
    actor_count[1] = static_cast<GLsizei>(shadow[1].size());
    actor_first[0] = static_cast<GLint>(static_shadows.vertices.size());
    actor_first[1] = actor_first[0] + actor_count[0];
    shadow[0].insert(shadow[0].end(), shadow[1].begin(), shadow[1].end());
    shadow_gpu.setActors(static_shadows.vertices, shadow[0]);
  }

  // The static scene's shadows for the sun of the frame: rebuilt when the sun
  // moves (another weather), unless it is one of the last few suns. Worlds
  // of different weathers rendered in turn on one renderer (several Envs,
  // VectorEnv's workers) would otherwise rebuild them every frame.
  void prepareStaticShadows(const Eigen::Vector3f& sun) {
    if (sun == static_sun) return;
    auto hit = std::find_if(recent_suns.begin(), recent_suns.end(),
                            [&](const SunShadows& r) { return r.sun == sun; });
    SunShadows current{static_sun, std::move(static_shadows), std::move(shadow_index)};
    if (hit != recent_suns.end()) {
      static_shadows = std::move(hit->mesh);
      shadow_index = std::move(hit->index);
      recent_suns.erase(hit);
    } else {
      static_shadows = buildStaticShadows(town_mesh.casters, sun);
      shadow_index = ShadowIndex(static_shadows);
    }
    if (static_sun != Eigen::Vector3f::Zero())
      recent_suns.insert(recent_suns.begin(), std::move(current));
    if (recent_suns.size() > kRecentSuns) recent_suns.pop_back();
    shadow_gpu.allocate(static_shadows.vertices, std::max<size_t>(shadow_gpu.room, 4096));
    static_sun = sun;
  }
  ShadowIndex shadow_index;
  struct SunShadows {
    Eigen::Vector3f sun;
    ShadowMesh mesh;
    ShadowIndex index;
  };
  static constexpr size_t kRecentSuns = 8;
  std::vector<SunShadows> recent_suns;  // the last suns but the current one, latest first

  // An actor's share of the sun: the fraction of five ground points (its
  // footprint's centre and corners) outside the static scene's shadow.
  float sunShare(const ActorState& a) const {
    const ShadowPlane plane =
        a.position[2] - a.extent[2] > 0.5 * kKerbHeight ? ShadowPlane::Sidewalk : ShadowPlane::Road;
    const double c = std::cos(a.yaw), s = std::sin(a.yaw);
    static constexpr int kFootprint[5][2] = {{0, 0}, {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
    int lit = 0;
    for (const auto& [u, v] : kFootprint) {
      const double x = u * a.extent[0], y = v * a.extent[1];
      lit += !shadow_index.shaded(plane, static_cast<float>(a.position[0] + c * x - s * y),
                                  static_cast<float>(a.position[1] + s * x + c * y));
    }
    return static_cast<float>(lit) / 5.0f;
  }

  // Darkens the flat surfaces in the sun's shadow: each plane's decals (the
  // static ones culled by tile) where the stencil holds that plane.
  void drawShadowDecals(const Mat4f& viewproj, const Eigen::Vector3f& eye, int& calls) {
    const auto planes = frustumPlanes(viewproj);
    for (ShadowPlane p : {ShadowPlane::Road, ShadowPlane::Sidewalk}) {
      glStencilFunc(GL_EQUAL, stencilOf(p), 0xff);
      const TileKind kind = p == ShadowPlane::Road ? TileKind::Flat : TileKind::Sidewalk;
      std::vector<GLint> first;
      std::vector<GLsizei> count;
      for (const Tile& t : static_shadows.tiles) {
        if (t.kind != kind || !boxVisible(planes, t.lo, t.hi) ||
            groundDistance2(eye, t) > kDrawDistance * kDrawDistance)
          continue;
        first.push_back(static_cast<GLint>(t.first));
        count.push_back(static_cast<GLsizei>(t.count));
      }
      const int i = static_cast<int>(p);
      if (actor_count[i] > 0) {
        first.push_back(actor_first[i]);
        count.push_back(actor_count[i]);
      }
      if (!first.empty()) {
        glBindVertexArray(shadow_gpu.vao);
        glMultiDrawArrays(GL_TRIANGLES, first.data(), count.data(),
                          static_cast<GLsizei>(first.size()));
        ++calls;
      }
    }
  }
  GLsizei walker_count = 0, lamp_count = 0;
  std::vector<GLsizei> vehicle_counts;

  void setStaticInstance() {
    // Non-instanced town: identity model, no tint, instance id 0 via generic attributes.
    glVertexAttrib4f(5, 1, 0, 0, 0);
    glVertexAttrib4f(6, 0, 1, 0, 0);
    glVertexAttrib4f(7, 0, 0, 1, 0);
    glVertexAttrib4f(8, 0, 0, 0, 1);
    glVertexAttrib4f(9, 1, 1, 1, 0);
    glVertexAttribI1ui(10, 0);
    glVertexAttrib1f(11, 1);
  }

  // Draws the visible town tiles in one multi-draw, nearest tiles first so the
  // depth test rejects hidden pixels early, the ground plane last; returns the
  // triangles drawn. `kinds` is a mask of kindBit(TileKind).
  size_t drawTown(const Mat4f& viewproj, const Eigen::Vector3f& eye, bool cull, unsigned kinds,
                  int& calls) {
    size_t tris = 0;
    glBindVertexArray(town_gpu.vao);
    for (GLuint a = 5; a <= 11; ++a) glDisableVertexArrayAttrib(town_gpu.vao, a);
    setStaticInstance();
    const auto planes = frustumPlanes(viewproj);
    std::vector<std::pair<float, const Tile*>> visible;
    for (const Tile& t : town_mesh.tiles) {
      if (!(kinds & kindBit(t.kind))) continue;
      if (cull && !boxVisible(planes, t.lo, t.hi)) continue;
      const float d = groundDistance2(eye, t);
      const float reach = t.kind == TileKind::Detail ? kDetailDistance : kDrawDistance;
      if (cull && d > reach * reach) continue;
      visible.push_back({t.kind == TileKind::Ground ? 1e30f : d, &t});
    }
    std::sort(visible.begin(), visible.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<GLint> first;
    std::vector<GLsizei> count;
    for (const auto& [d, t] : visible) {
      first.push_back(static_cast<GLint>(t->first));
      count.push_back(static_cast<GLsizei>(t->count));
      tris += t->count / 3;
    }
    if (!first.empty()) {
      glBindVertexArray(town_gpu.vao);
      glMultiDrawArrays(GL_TRIANGLES, first.data(), count.data(),
                        static_cast<GLsizei>(first.size()));
      ++calls;
    }
    return tris;
  }

  size_t drawActors(int& calls) {
    size_t tris = 0;
    auto instanced = [&](GpuMesh& g, GLsizei n) {
      if (n == 0) return;
      glBindVertexArray(g.vao);
      glDrawArraysInstanced(GL_TRIANGLES, 0, g.count, n);
      tris += static_cast<size_t>(g.count / 3) * static_cast<size_t>(n);
      ++calls;
    };
    for (size_t b = 0; b < vehicle_gpu.size(); ++b) instanced(vehicle_gpu[b], vehicle_counts[b]);
    instanced(walker_gpu, walker_count);
    instanced(lamp_gpu, lamp_count);
    return tris;
  }

  // Actors first: they are near the camera and hide what is behind them.
  size_t drawScene(const Mat4f& viewproj, const Eigen::Vector3f& eye, bool cull, unsigned kinds,
                   int& calls) {
    const size_t a = drawActors(calls);
    return a + drawTown(viewproj, eye, cull, kinds, calls);
  }
};

Renderer::Renderer(GlContext& ctx, TownPtr town) : impl_(std::make_unique<Impl>()) {
  Impl& I = *impl_;
  I.ctx = &ctx;
  I.town = std::move(town);
  ctx.makeCurrent();
  I.town_mesh = buildTownMesh(*I.town);
  I.town_gpu.upload(I.town_mesh);
  for (size_t b = 0; b < vehicleBlueprints().size(); ++b) {
    const Mesh vehicle = buildVehicleMesh(static_cast<int>(b));
    GpuMesh g;
    g.upload(vehicle);
    I.vehicle_gpu.push_back(g);
    I.vehicle_casters.push_back(vehicle.casters);
  }
  const Mesh walker = buildWalkerMesh();
  I.walker_gpu.upload(walker);
  I.walker_casters = walker.casters;
  I.lamp_gpu.upload(buildLampMesh());
  I.lamps = lampPlacements(*I.town);
  auto scene_fs = [](bool flat, bool wet) {
    return std::string("#version 450 core\n#define FLAT ") + (flat ? "1" : "0") + "\n#define WET " +
           (wet ? "1" : "0") + "\n" + shaders::kSceneFSBody;
  };
  I.solid_prog = program(shaders::kSceneVS, scene_fs(false, false).c_str());
  I.flat_dry_prog = program(shaders::kSceneVS, scene_fs(true, false).c_str());
  I.flat_wet_prog = program(shaders::kSceneVS, scene_fs(true, true).c_str());
  I.sky_prog = program(shaders::kSkyVS, shaders::kSkyFS);
  I.rain_prog = program(shaders::kRainVS, shaders::kRainFS);
  I.bare_prog = program(shaders::kBareVS, shaders::kBareFS);
  I.decal_prog = program(shaders::kDecalVS, shaders::kDecalFS);
  glCreateVertexArrays(1, &I.empty_vao);
  I.shadow_gpu.create();
  stats_.town_triangles = I.town_mesh.triangles();
}

Renderer::~Renderer() {
  Impl& I = *impl_;
  I.ctx->makeCurrent();
  I.town_gpu.release();
  I.lamp_gpu.release();
  I.walker_gpu.release();
  for (auto& g : I.vehicle_gpu) g.release();
  for (GLuint p : {I.solid_prog, I.flat_dry_prog, I.flat_wet_prog, I.sky_prog, I.rain_prog,
                   I.bare_prog, I.decal_prog})
    glDeleteProgram(p);
  glDeleteVertexArrays(1, &I.empty_vao);
  I.shadow_gpu.release();
  for (auto& [k, t] : I.targets) {
    glDeleteFramebuffers(1, &t.fbo);
    GLuint tex[2] = {t.colour, t.ids};
    glDeleteTextures(2, tex);
    glDeleteRenderbuffers(1, &t.zbuf);
    GLuint pbo[3] = {t.pbo_rgb, t.pbo_depth, t.pbo_ids};
    glDeleteBuffers(3, pbo);
  }
}

const std::string& Renderer::glRenderer() const { return impl_->ctx->renderer(); }

namespace {

void drawCamera(Renderer::Impl& I, const CameraSpec& cam, int slot,
                const Eigen::Matrix4d& cam_to_world, const Look& L, uint64_t frame,
                RenderStats& st) {
  Targets& T = I.targetFor(cam.width, cam.height, slot);
  glBindFramebuffer(GL_FRAMEBUFFER, T.fbo);
  glViewport(0, 0, T.w, T.h);
  const float zero[4] = {0, 0, 0, 0};
  const GLuint zero_u[1] = {0};
  glClearBufferfv(GL_COLOR, 0, zero);
  glClearBufferuiv(GL_COLOR, 1, zero_u);
  glStencilMask(0xff);
  glClear(GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
  const Mat4f view = viewOf(cam_to_world), proj = projection(cam), vp = proj * view;
  const Eigen::Vector3f cam_pos = cam_to_world.block<3, 1>(0, 3).cast<float>();
  auto u3 = [&](GLuint prog, const char* n, const Eigen::Vector3f& v) {
    glUniform3fv(glGetUniformLocation(prog, n), 1, v.data());
  };
  // Solids and actors first (near, and they hide the flat surfaces behind them), then the flat
  // surfaces and the ground, each with its own shader variant; the flat ones mark their
  // shadow plane in the stencil.
  const GLuint flat = L.wet > 0.001f || L.puddles > 0.05f ? I.flat_wet_prog : I.flat_dry_prog;
  for (const GLuint p : {I.solid_prog, flat}) {
    glUseProgram(p);
    glUniformMatrix4fv(glGetUniformLocation(p, "u_viewproj"), 1, GL_FALSE, vp.data());
    u3(p, "u_cam_pos", cam_pos);
    u3(p, "u_sun_dir", L.sun_dir);
    u3(p, "u_sun_colour", L.sun_colour);
    u3(p, "u_ambient", L.ambient);
    u3(p, "u_sky_zenith", L.zenith);
    u3(p, "u_sky_horizon", L.horizon);
    u3(p, "u_fog_colour", L.fog_colour);
    glUniform1f(glGetUniformLocation(p, "u_fog_density"), L.fog_density);  // per vertex
    glUniform1f(glGetUniformLocation(p, "u_wet"), L.wet);
    glUniform1f(glGetUniformLocation(p, "u_puddles"), L.puddles);
    if (p == I.solid_prog) {
      st.drawn_triangles += I.drawScene(vp, cam_pos, true, kCasters, st.draw_calls);
      continue;
    }
    glEnable(GL_STENCIL_TEST);
    glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);
    glStencilFunc(GL_ALWAYS, stencilOf(ShadowPlane::Sidewalk), 0xff);
    st.drawn_triangles += I.drawTown(vp, cam_pos, true, kSidewalks, st.draw_calls);
    glStencilFunc(GL_ALWAYS, stencilOf(ShadowPlane::Road), 0xff);
    st.drawn_triangles += I.drawTown(vp, cam_pos, true, kRoadLevel, st.draw_calls);
  }
  // Shadows: where a flat surface is the visible one, its plane's shadow polygons
  // scale the colour to what the ambient light alone gives it (flat surfaces all
  // face up, so the ratio is one colour), keeping the fog's share: lit colour C
  // with fog f becomes k C + (1 - k) f F, k = ambient / (ambient + sun).
  if (L.sun_dir.z() > kMinShadowSunZ) {
    const Eigen::Vector3f sun = L.sun_colour * L.sun_dir.z();
    const Eigen::Vector3f k = L.ambient.cwiseQuotient((L.ambient + sun).cwiseMax(1e-6f));
    drawToColourOnly(T.fbo, true);
    glDisable(GL_DEPTH_TEST);
    glStencilOp(GL_KEEP, GL_KEEP, GL_ZERO);
    glEnablei(GL_BLEND, 0);
    glBlendFunci(0, GL_ONE, GL_CONSTANT_COLOR);
    glBlendColor(k.x(), k.y(), k.z(), 1.0f);
    glUseProgram(I.decal_prog);
    glUniformMatrix4fv(glGetUniformLocation(I.decal_prog, "u_viewproj"), 1, GL_FALSE, vp.data());
    u3(I.decal_prog, "u_cam_pos", cam_pos);
    u3(I.decal_prog, "u_fog_colour", L.fog_colour.cwiseProduct(Eigen::Vector3f::Ones() - k));
    glUniform1f(glGetUniformLocation(I.decal_prog, "u_fog_density"), L.fog_density);
    I.drawShadowDecals(vp, cam_pos, st.draw_calls);
    glDisablei(GL_BLEND, 0);
    glEnable(GL_DEPTH_TEST);
    drawToColourOnly(T.fbo, false);
  }
  glDisable(GL_STENCIL_TEST);
  // Sky behind everything (depth test LEQUAL at the far plane).
  glUseProgram(I.sky_prog);
  const Mat4f inv = vp.inverse();
  glUniformMatrix4fv(glGetUniformLocation(I.sky_prog, "u_inv_viewproj"), 1, GL_FALSE, inv.data());
  u3(I.sky_prog, "u_cam_pos", cam_pos);
  u3(I.sky_prog, "u_sun_dir", L.sun_dir);
  u3(I.sky_prog, "u_sun_colour", L.sun_colour);
  u3(I.sky_prog, "u_sky_zenith", L.zenith);
  u3(I.sky_prog, "u_sky_horizon", L.horizon);
  u3(I.sky_prog, "u_fog_colour", L.fog_colour);
  glUniform1f(glGetUniformLocation(I.sky_prog, "u_cloudiness"), L.cloud);
  glUniform1f(glGetUniformLocation(I.sky_prog, "u_fog_sky"), L.fog_sky);
  glDepthFunc(GL_LEQUAL);
  glBindVertexArray(I.empty_vao);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthFunc(GL_LESS);
  ++st.draw_calls;
  if (L.rain > 0.01f) {
    // Streaks and droplets on the colour target only.
    drawToColourOnly(T.fbo, true);
    glDisable(GL_DEPTH_TEST);
    glEnablei(GL_BLEND, 0);
    glBlendFunci(0, GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glUseProgram(I.rain_prog);
    const int streaks = static_cast<int>(L.rain * 900), drops = static_cast<int>(L.rain * 14);
    glUniform1ui(glGetUniformLocation(I.rain_prog, "u_seed"),
                 static_cast<GLuint>(frame * 2654435761u + 7));
    glUniform1i(glGetUniformLocation(I.rain_prog, "u_streaks"), streaks);
    glUniform1f(glGetUniformLocation(I.rain_prog, "u_aspect"), static_cast<float>(T.w) / T.h);
    glUniform1f(glGetUniformLocation(I.rain_prog, "u_wind"), 0.15f);
    glUniform1f(glGetUniformLocation(I.rain_prog, "u_brightness"), L.ambient.mean() * 1.6f + 0.2f);
    glDrawArrays(GL_TRIANGLES, 0, 6 * (streaks + drops));
    ++st.draw_calls;
    glDisablei(GL_BLEND, 0);
    glEnable(GL_DEPTH_TEST);
    drawToColourOnly(T.fbo, false);
  }
}

// A frame's start: the actors' instances from the World and, given a look,
// their shadows and the static shadows for its sun.
void beginFrame(Renderer::Impl& I, const World& world, const Look* L, RenderStats& st) {
  if (world.townPtr().get() != I.town.get())
    throw std::invalid_argument("renderer: the World runs in another Town");
  I.ctx->makeCurrent();
  glEnable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);  // some props are single-sided plates
  st.drawn_triangles = 0;
  st.draw_calls = 0;
  if (L) I.prepareStaticShadows(L->sun_dir);
  I.updateInstances(world, L ? &L->sun_dir : nullptr);
}

// Every camera of a rig frame drawn into its slot's targets, none read back.
void drawRig(Renderer::Impl& I, const World& world, int ego, const Rig& rig, const Weather& weather,
             uint64_t frame, RenderStats& st) {
  const ActorState e = world.actor(ego);
  const Look L = lookOf(weather);
  beginFrame(I, world, &L, st);
  // Every camera drawn before any is read: llvmpipe rasterises one camera's
  // targets on its threads while this one sets up the next camera's draws.
  for (size_t k = 0; k < rig.cameras.size(); ++k)
    drawCamera(I, rig.cameras[k], static_cast<int>(k), cameraToWorld(e, rig.cameras[k]), L, frame,
               st);
}

}  // namespace

std::vector<CameraImage> Renderer::render(const World& world, int ego, const Rig& rig,
                                          const Weather& weather, uint64_t frame) {
  Impl& I = *impl_;
  drawRig(I, world, ego, rig, weather, frame, stats_);
  const int n = static_cast<int>(rig.cameras.size());
  for (int k = 0; k < n; ++k) {
    const CameraSpec& cam = rig.cameras[static_cast<size_t>(k)];
    startReadBack(I.targetFor(cam.width, cam.height, k), cam);
  }
  std::vector<CameraImage> out;
  for (int k = 0; k < n; ++k) {
    const CameraSpec& cam = rig.cameras[static_cast<size_t>(k)];
    out.push_back(finishReadBack(I.targetFor(cam.width, cam.height, k), cam));
  }
  return out;
}

void Renderer::renderNoReadback(const World& world, int ego, const Rig& rig, const Weather& weather,
                                uint64_t frame) {
  drawRig(*impl_, world, ego, rig, weather, frame, stats_);
  glFinish();
}

CameraImage Renderer::renderView(const World& world, const CameraSpec& cam,
                                 const Eigen::Matrix4d& cam_to_world, const Weather& weather,
                                 uint64_t frame) {
  Impl& I = *impl_;
  const Look L = lookOf(weather);
  beginFrame(I, world, &L, stats_);
  drawCamera(I, cam, 0, cam_to_world, L, frame, stats_);
  const Targets& T = I.targetFor(cam.width, cam.height, 0);
  startReadBack(T, cam);
  return finishReadBack(T, cam);
}

void Renderer::renderBare(const World& world, const CameraSpec& cam,
                          const Eigen::Matrix4d& cam_to_world) {
  Impl& I = *impl_;
  beginFrame(I, world, nullptr, stats_);
  Targets& T = I.targetFor(cam.width, cam.height, 0);
  glBindFramebuffer(GL_FRAMEBUFFER, T.fbo);
  glViewport(0, 0, T.w, T.h);
  glStencilMask(0xff);
  glClear(GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT | GL_COLOR_BUFFER_BIT);
  const Mat4f vp = projection(cam) * viewOf(cam_to_world);
  glUseProgram(I.bare_prog);
  glUniformMatrix4fv(glGetUniformLocation(I.bare_prog, "u_viewproj"), 1, GL_FALSE, vp.data());
  stats_.drawn_triangles = I.drawScene(vp, cam_to_world.block<3, 1>(0, 3).cast<float>(), false,
                                       kCasters | kFlats, stats_.draw_calls);
  glFinish();
}

Renderer& sharedRenderer(const TownPtr& town) {
  // The renderers go before their context (reverse order of construction).
  thread_local std::unique_ptr<GlContext> gl;
  thread_local std::map<const Town*, std::pair<TownPtr, std::unique_ptr<Renderer>>> renderers;
  if (!gl) gl = std::make_unique<GlContext>();
  gl->makeCurrent();
  auto& r = renderers[town.get()];
  if (!r.second) r = {town, std::make_unique<Renderer>(*gl, town)};
  return *r.second;
}

}  // namespace dt
