// A headless OpenGL 4.5 core context through EGL, with no display and no
// window: EGL_PLATFORM_DEVICE_EXT first (Mesa's software device, NVIDIA's
// GPUs), EGL_PLATFORM_SURFACELESS_MESA as the fallback. One context serves
// any number of cameras and Worlds; it must be current on the rendering thread.
#pragma once

#include <memory>
#include <string>

namespace dt {

class GlContext {
 public:
  // Throws std::runtime_error with a clear message when no EGL device or no
  // GL 4.5 core context can be had. `device` picks among EGL devices (-1 =
  // the first one that gives a context).
  explicit GlContext(int device = -1);
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  void makeCurrent();
  const std::string& renderer() const { return renderer_; }  // GL_RENDERER
  const std::string& version() const { return version_; }    // GL_VERSION
  const std::string& platform() const { return platform_; }  // which EGL path worked

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string renderer_, version_, platform_;
};

}  // namespace dt
