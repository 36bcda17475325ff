#include "world/render/camera_math.h"

#include <Eigen/Geometry>

namespace dt::gl {

using Mat4f = Eigen::Matrix4f;

Mat4f projection(const CameraSpec& c, float n, float f) {
  const Eigen::Matrix3d K = c.intrinsics();
  Mat4f P = Mat4f::Zero();
  P(0, 0) = static_cast<float>(2 * K(0, 0) / c.width);
  P(0, 2) = static_cast<float>(1 - 2 * K(0, 2) / c.width);
  // Rows are rendered upside down (image row v at GL row v), so glReadPixels
  // returns the image top row first with no flip.
  P(1, 1) = static_cast<float>(-2 * K(1, 1) / c.height);
  P(1, 2) = static_cast<float>(-(2 * K(1, 2) / c.height - 1));
  P(2, 2) = -(f + n) / (f - n);
  P(2, 3) = -2 * f * n / (f - n);
  P(3, 2) = -1;
  return P;
}

Mat4f viewOf(const Eigen::Matrix4d& cam_to_world) {
  Mat4f cv_to_gl = Mat4f::Identity();
  cv_to_gl(1, 1) = -1;
  cv_to_gl(2, 2) = -1;
  return cv_to_gl * cam_to_world.inverse().cast<float>();
}

std::array<Eigen::Vector4f, 6> frustumPlanes(const Mat4f& m) {
  std::array<Eigen::Vector4f, 6> p;
  for (int i = 0; i < 3; ++i) {
    p[2 * i] = m.row(3).transpose() + m.row(i).transpose();
    p[2 * i + 1] = m.row(3).transpose() - m.row(i).transpose();
  }
  return p;
}

bool boxVisible(const std::array<Eigen::Vector4f, 6>& planes, const std::array<float, 3>& lo,
                const std::array<float, 3>& hi) {
  for (const auto& pl : planes) {
    const Eigen::Vector4f q(pl.x() > 0 ? hi[0] : lo[0], pl.y() > 0 ? hi[1] : lo[1],
                            pl.z() > 0 ? hi[2] : lo[2], 1.0f);
    if (pl.dot(q) < 0) return false;
  }
  return true;
}

}  // namespace dt::gl
