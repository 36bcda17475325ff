#include "world/render/shadows.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "world/town.h"

namespace dt {

float shadowPlaneZ(ShadowPlane p) {
  return p == ShadowPlane::Road ? 0.0f : static_cast<float>(kKerbHeight);
}

void appendHullShadow(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& sun,
                      float plane_z, std::vector<Eigen::Vector3f>& out) {
  if (sun.z() <= kMinShadowSunZ) return;
  if (std::none_of(pts.begin(), pts.end(), [&](const auto& p) { return p.z() > plane_z; }))
    return;  // wholly below the plane: it casts nothing on it
  // Along the sun to the plane: p - sun (p.z - plane_z) / sun.z. A corner below
  // the plane stays where it is: an upright box's edge meets the plane above it,
  // so what lies below the plane casts nothing on it.
  std::vector<Eigen::Vector2f> q;
  q.reserve(pts.size());
  for (const auto& p : pts) {
    const float t = std::max(0.0f, p.z() - plane_z) / sun.z();
    q.emplace_back(p.x() - sun.x() * t, p.y() - sun.y() * t);
  }
  // Andrew's monotone chain: the hull counter-clockwise, collinear points dropped.
  std::sort(q.begin(), q.end(), [](const Eigen::Vector2f& a, const Eigen::Vector2f& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Eigen::Vector2f& o, const Eigen::Vector2f& a,
                        const Eigen::Vector2f& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2f> h(2 * q.size());
  size_t k = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], q[i]) <= 0) --k;
    h[k++] = q[i];
  }
  for (size_t i = q.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross(h[k - 2], h[k - 1], q[i]) <= 0) --k;
    h[k++] = q[i];
  }
  if (k < 4) return;  // fewer than three distinct corners: no area
  h.resize(k - 1);    // the last point repeats the first
  for (size_t i = 1; i + 1 < h.size(); ++i)
    for (const auto& v : {h[0], h[i], h[i + 1]}) out.emplace_back(v.x(), v.y(), plane_z);
}

std::vector<Eigen::Vector3f> boxCorners(const CasterBox& b, const Eigen::Matrix4f& model) {
  const float cs = std::cos(b.yaw), sn = std::sin(b.yaw);
  std::vector<Eigen::Vector3f> out;
  out.reserve(8);
  for (int i = 0; i < 8; ++i) {
    const float x = (i & 1 ? 1.0f : -1.0f) * b.half[0], y = (i & 2 ? 1.0f : -1.0f) * b.half[1],
                z = (i & 4 ? 1.0f : -1.0f) * b.half[2];
    const Eigen::Vector4f local(b.centre[0] + cs * x - sn * y, b.centre[1] + sn * x + cs * y,
                                b.centre[2] + z, 1.0f);
    out.push_back((model * local).head<3>());
  }
  return out;
}

ShadowMesh buildStaticShadows(const std::vector<CasterBox>& casters, const Eigen::Vector3f& sun,
                              float tile_size) {
  ShadowMesh m;
  if (sun.z() <= kMinShadowSunZ) return m;
  // (plane, tile x, tile y) -> triangles; a polygon goes to the tile of its first corner.
  std::map<std::tuple<int, int, int>, std::vector<Eigen::Vector3f>> buckets;
  std::vector<Eigen::Vector3f> poly;
  for (const CasterBox& b : casters) {
    const auto corners = boxCorners(b, Eigen::Matrix4f::Identity());
    for (ShadowPlane plane : {ShadowPlane::Road, ShadowPlane::Sidewalk}) {
      poly.clear();
      appendHullShadow(corners, sun, shadowPlaneZ(plane), poly);
      if (poly.empty()) continue;
      auto& dst =
          buckets[{static_cast<int>(plane), static_cast<int>(std::floor(poly[0].x() / tile_size)),
                   static_cast<int>(std::floor(poly[0].y() / tile_size))}];
      dst.insert(dst.end(), poly.begin(), poly.end());
    }
  }
  for (const auto& [key, tris] : buckets) {
    Tile t;
    t.kind = std::get<0>(key) == 0 ? TileKind::Flat : TileKind::Sidewalk;
    t.first = static_cast<uint32_t>(m.vertices.size());
    t.count = static_cast<uint32_t>(tris.size());
    t.lo = {1e30f, 1e30f, 1e30f};
    t.hi = {-1e30f, -1e30f, -1e30f};
    for (const auto& v : tris)
      for (int a = 0; a < 3; ++a) {
        t.lo[a] = std::min(t.lo[a], v[a]);
        t.hi[a] = std::max(t.hi[a], v[a]);
      }
    m.vertices.insert(m.vertices.end(), tris.begin(), tris.end());
    m.tiles.push_back(t);
  }
  return m;
}

ShadowIndex::ShadowIndex(const ShadowMesh& m, float cell) : cell_(cell), tris_(m.vertices) {
  for (const Tile& t : m.tiles) {
    const int plane = t.kind == TileKind::Flat ? 0 : 1;
    for (uint32_t i = t.first; i + 2 < t.first + t.count; i += 3) {
      float lo[2] = {1e30f, 1e30f}, hi[2] = {-1e30f, -1e30f};
      for (uint32_t k = 0; k < 3; ++k)
        for (int a = 0; a < 2; ++a) {
          lo[a] = std::min(lo[a], tris_[i + k][a]);
          hi[a] = std::max(hi[a], tris_[i + k][a]);
        }
      for (int cx = static_cast<int>(std::floor(lo[0] / cell)); cx * cell <= hi[0]; ++cx)
        for (int cy = static_cast<int>(std::floor(lo[1] / cell)); cy * cell <= hi[1]; ++cy)
          grid_[{plane, cx, cy}].push_back(i);
    }
  }
}

bool ShadowIndex::shaded(ShadowPlane plane, float x, float y) const {
  const auto it = grid_.find({static_cast<int>(plane), static_cast<int>(std::floor(x / cell_)),
                              static_cast<int>(std::floor(y / cell_))});
  if (it == grid_.end()) return false;
  for (uint32_t i : it->second) {
    // Inside a counter-clockwise triangle: left of all three edges.
    bool inside = true;
    for (uint32_t k = 0; k < 3 && inside; ++k) {
      const Eigen::Vector3f &a = tris_[i + k], &b = tris_[i + (k + 1) % 3];
      inside = (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x()) >= 0;
    }
    if (inside) return true;
  }
  return false;
}

}  // namespace dt
