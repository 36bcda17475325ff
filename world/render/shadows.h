// The sun's shadows as geometry instead of a shadow map: every casting box
// (Mesh::casters) projected along the sun onto the two planes that receive
// shadows, the road level (z = 0: lanes, junctions, markings, the ground) and
// the sidewalks' top (z = kKerbHeight). The renderer draws these polygons over
// the flat surfaces of their plane as darkening decals, so no pixel fetches a
// texture for its shadow (llvmpipe's texture path cost 2.6 ms a frame).
// Shadows fall on flat surfaces only: walls, roofs and actors are shaded by
// their orientation to the sun alone.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <tuple>
#include <vector>

#include "world/render/scene.h"

namespace dt {

// Below this sun elevation (sin of about 3 degrees) nothing casts: shadows
// would run for kilometres and the sun's light is nearly gone anyway.
constexpr float kMinShadowSunZ = 0.05f;

// The receiving planes, in the order the renderer's stencil numbers them.
enum class ShadowPlane { Road = 0, Sidewalk = 1 };
float shadowPlaneZ(ShadowPlane p);

// The shadow on the plane z = plane_z of the points `pts` (world frame) cast
// by a sun in direction `sun` (unit, towards the sun, sun.z > kMinShadowSunZ):
// the convex hull of the points projected along the sun (points below the
// plane where they are), appended to `out` as a triangle fan (x, y, plane_z),
// counter-clockwise seen from above. An upright box's shadow is exactly this
// hull of its corners.
void appendHullShadow(const std::vector<Eigen::Vector3f>& pts, const Eigen::Vector3f& sun,
                      float plane_z, std::vector<Eigen::Vector3f>& out);

// The eight corners of a caster placed by `model` (mesh frame to world).
std::vector<Eigen::Vector3f> boxCorners(const CasterBox& b, const Eigen::Matrix4f& model);

// The static scene's shadows: each box's shadow on both planes, bucketed into
// tiles (kind Flat for the road plane, Sidewalk for the sidewalks' plane) so
// they cull like the town. Empty when the sun is too low.
struct ShadowMesh {
  std::vector<Eigen::Vector3f> vertices;  // triangle list
  std::vector<Tile> tiles;
};
ShadowMesh buildStaticShadows(const std::vector<CasterBox>& casters, const Eigen::Vector3f& sun,
                              float tile_size = 64.0f);

// Which points of a plane lie in the static scene's shadow: the shadow
// triangles of a ShadowMesh bucketed into a grid. Actors are lit by the sun
// as the ground under them is (they receive no shadow polygons of their own).
class ShadowIndex {
 public:
  ShadowIndex() = default;
  explicit ShadowIndex(const ShadowMesh& m, float cell = 8.0f);
  bool shaded(ShadowPlane plane, float x, float y) const;

 private:
  float cell_ = 8.0f;
  std::vector<Eigen::Vector3f> tris_;
  std::map<std::tuple<int, int, int>, std::vector<uint32_t>> grid_;  // (plane, cx, cy) -> triangles
};

}  // namespace dt
