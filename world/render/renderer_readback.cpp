// The renderer's readback: a camera's targets copied into its pixel-pack
// buffers, then mapped and converted to a CameraImage.
#include <epoxy/gl.h>

#include <algorithm>

#include "world/render/camera_math.h"
#include "world/render/renderer_impl.h"

namespace dt {

void startReadBack(const gl::Targets& T, const CameraSpec& cam) {
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, T.fbo);
  const auto read = [&](GLuint pbo, GLenum format, GLenum type) {
    glBindBuffer(GL_PIXEL_PACK_BUFFER, pbo);
    glReadPixels(0, 0, T.w, T.h, format, type, nullptr);
  };
  if (cam.wants("rgb")) {
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    read(T.pbo_rgb, GL_RGBA, GL_UNSIGNED_BYTE);
  }
  if (cam.wants("depth")) read(T.pbo_depth, GL_DEPTH_STENCIL, GL_UNSIGNED_INT_24_8);
  if (cam.wants("semantic") || cam.wants("instance")) {
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    read(T.pbo_ids, GL_RED_INTEGER, GL_UNSIGNED_INT);
  }
  glBindBuffer(GL_PIXEL_PACK_BUFFER, 0);
}

CameraImage finishReadBack(const gl::Targets& T, const CameraSpec& cam) {
  CameraImage img;
  img.camera = cam.name;
  img.width = T.w;
  img.height = T.h;
  const size_t n = static_cast<size_t>(T.w) * T.h;
  const auto mapped = [&](GLuint pbo, size_t bytes) {
    return glMapNamedBufferRange(pbo, 0, static_cast<GLsizeiptr>(bytes), GL_MAP_READ_BIT);
  };
  if (cam.wants("rgb")) {
    const auto* p = static_cast<const uint8_t*>(mapped(T.pbo_rgb, n * 4));
    img.rgb.resize(n * 3);
    for (size_t i = 0; i < n; ++i) std::copy(p + 4 * i, p + 4 * i + 3, img.rgb.begin() + 3 * i);
    glUnmapNamedBuffer(T.pbo_rgb);
  }
  if (cam.wants("depth")) {
    // Window depth in [0, 1] back to metres along the optical axis, with the
    // near and far planes of projection(); the sky (far plane) reads 1000 m.
    const auto* p = static_cast<const uint32_t*>(mapped(T.pbo_depth, n * sizeof(uint32_t)));
    img.depth.resize(n);
    const float nr = gl::kNear, fr = gl::kFar, unit = 1.0f / 16777215.0f;
    for (size_t i = 0; i < n; ++i) {
      const float d = static_cast<float>(p[i] >> 8) * unit;  // 24-bit depth above 8-bit stencil
      img.depth[i] = 2 * fr * nr / ((fr + nr) - (2 * d - 1) * (fr - nr));
    }
    glUnmapNamedBuffer(T.pbo_depth);
  }
  if (cam.wants("semantic") || cam.wants("instance")) {
    const auto* ids = static_cast<const uint32_t*>(mapped(T.pbo_ids, n * sizeof(uint32_t)));
    if (cam.wants("semantic")) {
      img.semantic.resize(n);
      for (size_t i = 0; i < n; ++i) img.semantic[i] = static_cast<uint8_t>(ids[i] >> 24);
    }
    if (cam.wants("instance")) {
      img.instance.resize(n);
      for (size_t i = 0; i < n; ++i) img.instance[i] = ids[i] & 0xffffffu;
    }
    glUnmapNamedBuffer(T.pbo_ids);
  }
  return img;
}

}  // namespace dt
