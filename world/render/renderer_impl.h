// The renderer's private parts shared by its files (renderer.cpp and
// renderer_readback.cpp).
#pragma once

#include "world/render/gl_resources.h"
#include "world/render/renderer.h"

namespace dt {

// Readback in two halves: startReadBack queues the copies of a camera's
// targets into its pixel-pack buffers and returns; finishReadBack maps them
// (waiting for the copies) and converts. Between the two the next camera draws.
void startReadBack(const gl::Targets& T, const CameraSpec& cam);
CameraImage finishReadBack(const gl::Targets& T, const CameraSpec& cam);

}  // namespace dt
