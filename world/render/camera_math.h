// The renderer's camera matrices (renderer.cpp only): an OpenCV pinhole camera
// as a GL projection and view, and frustum culling of boxes.
#pragma once

#include <Eigen/Core>
#include <array>

#include "world/rig.h"

namespace dt::gl {

constexpr float kNear = 0.1f, kFar = 1000.0f;

Eigen::Matrix4f projection(const CameraSpec& c, float n = kNear, float f = kFar);
// World-to-GL-camera view matrix from an OpenCV camera-to-world pose.
Eigen::Matrix4f viewOf(const Eigen::Matrix4d& cam_to_world);
std::array<Eigen::Vector4f, 6> frustumPlanes(const Eigen::Matrix4f& m);
bool boxVisible(const std::array<Eigen::Vector4f, 6>& planes, const std::array<float, 3>& lo,
                const std::array<float, 3>& hi);

}  // namespace dt::gl
