#include "world/render/gl_context.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace dt {

struct GlContext::Impl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
};

namespace {

// eglGetPlatformDisplayEXT gives every context of a process the same display
// for the same device, and eglTerminate ends it for all of them: a display is
// terminated only when its last GlContext goes (a collection with a learned
// driver holds two contexts, and the first to go took the other's with it).
// Contexts are made and freed under one lock: threads making theirs at once
// (VectorEnv's workers) would otherwise terminate a display that another has
// initialised and not yet counted.
std::mutex egl_mu;
std::map<EGLDisplay, int> display_users;

void useDisplay(EGLDisplay d) { ++display_users[d]; }

void releaseDisplay(EGLDisplay d) {
  if (--display_users[d] > 0) return;
  display_users.erase(d);
  eglTerminate(d);
}

// Tries to get a GL 4.5 core context on a display; returns EGL_NO_CONTEXT on failure.
EGLContext tryContext(EGLDisplay d) {
  EGLint major = 0, minor = 0;
  if (!eglInitialize(d, &major, &minor)) return EGL_NO_CONTEXT;
  if (!eglBindAPI(EGL_OPENGL_API)) return EGL_NO_CONTEXT;
  const EGLint cfg_attr[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig cfg = nullptr;
  EGLint n = 0;
  if (!eglChooseConfig(d, cfg_attr, &cfg, 1, &n) || n < 1) {
    // Surfaceless displays may expose no config: EGL_KHR_no_config_context.
    cfg = EGL_NO_CONFIG_KHR;
  }
  const EGLint ctx_attr[] = {EGL_CONTEXT_MAJOR_VERSION,
                             4,
                             EGL_CONTEXT_MINOR_VERSION,
                             5,
                             EGL_CONTEXT_OPENGL_PROFILE_MASK,
                             EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                             EGL_NONE};
  EGLContext c = eglCreateContext(d, cfg, EGL_NO_CONTEXT, ctx_attr);
  if (c == EGL_NO_CONTEXT) return EGL_NO_CONTEXT;
  if (!eglMakeCurrent(d, EGL_NO_SURFACE, EGL_NO_SURFACE, c)) {
    eglDestroyContext(d, c);
    return EGL_NO_CONTEXT;
  }
  return c;
}

}  // namespace

GlContext::GlContext(int device) : impl_(std::make_unique<Impl>()) {
  std::lock_guard<std::mutex> lock(egl_mu);
  std::string tried;
  if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_enumeration") ||
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_EXT_device_base")) {
    EGLint count = 0;
    eglQueryDevicesEXT(0, nullptr, &count);
    std::vector<EGLDeviceEXT> devices(static_cast<size_t>(std::max(count, 0)));
    if (count > 0) eglQueryDevicesEXT(count, devices.data(), &count);
    for (EGLint i = 0; i < count && impl_->context == EGL_NO_CONTEXT; ++i) {
      if (device >= 0 && i != device) continue;
      EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT,
                                              devices[static_cast<size_t>(i)], nullptr);
      if (d == EGL_NO_DISPLAY) continue;
      EGLContext c = tryContext(d);
      useDisplay(d);
      if (c != EGL_NO_CONTEXT) {
        impl_->display = d;
        impl_->context = c;
        platform_ =
            "EGL_PLATFORM_DEVICE_EXT device " + std::to_string(i) + " of " + std::to_string(count);
      } else {
        releaseDisplay(d);
      }
    }
    tried += std::to_string(count) + " EGL device(s)";
  } else {
    tried += "no EGL_EXT_device_enumeration";
  }
  if (impl_->context == EGL_NO_CONTEXT && device < 0 &&
      epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) {
      EGLContext c = tryContext(d);
      if (c != EGL_NO_CONTEXT) {
        useDisplay(d);
        impl_->display = d;
        impl_->context = c;
        platform_ = "EGL_PLATFORM_SURFACELESS_MESA";
      }
    }
    tried += ", surfaceless Mesa";
  }
  if (impl_->context == EGL_NO_CONTEXT) {
    if (device >= 0)
      throw std::runtime_error("no EGL device " + std::to_string(device) +
                               " gives an OpenGL 4.5 core context (" + tried +
                               "; use -1 for the first that works)");
    throw std::runtime_error(
        "no headless OpenGL 4.5 core context (tried " + tried +
        "): install libegl-mesa0 and libgl1-mesa-dri, or a GPU driver with EGL");
  }
  renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
}

GlContext::~GlContext() {
  std::lock_guard<std::mutex> lock(egl_mu);
  if (impl_->display != EGL_NO_DISPLAY) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (impl_->context != EGL_NO_CONTEXT) eglDestroyContext(impl_->display, impl_->context);
    releaseDisplay(impl_->display);
  }
}

void GlContext::makeCurrent() {
  if (!eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, impl_->context))
    throw std::runtime_error("eglMakeCurrent failed");
}

}  // namespace dt
