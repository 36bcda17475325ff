// The GL objects the renderer draws with (renderer.cpp only): shader programs,
// uploaded meshes with their per-instance attributes, and the offscreen
// targets a camera is drawn into.
#pragma once

#include <epoxy/gl.h>

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "world/render/scene.h"

namespace dt::gl {

GLuint compile(GLenum type, const char* src);
GLuint program(const char* vs, const char* fs);

struct Instance {
  float m[16];
  float tint[4];
  uint32_t id;
  float sun;  // the share of the sun's light it gets (0 in a shadow)
};
Instance makeInstance(const Eigen::Matrix4f& m, const Eigen::Vector4f& tint, uint32_t id,
                      float sun = 1.0f);

// One uploaded triangle mesh with its VAO; instance attributes come from `ibo`.
struct GpuMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei count = 0;
  void upload(const Mesh& m);
  void setInstances(const std::vector<Instance>& inst);
  void release();
};

// Two colour targets (RGB; semantic class << 24 | instance id) and a float
// depth buffer that readback turns into metres, with a stencil (the shadow
// decals'): fewer targets to clear, write and read than one per output.
struct Targets {
  GLuint fbo = 0, colour = 0, ids = 0, zbuf = 0;
  GLuint pbo_rgb = 0, pbo_depth = 0, pbo_ids = 0;  // readback: RGB8, float depth, ids
  int w = 0, h = 0;
  void create(int width, int height);
};

}  // namespace dt::gl
