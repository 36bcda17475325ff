// The sun's shadows as geometry (world/render/shadows.h): the polygons, the
// point index, and shadows in a rendered image where Bullet's geometry says
// the buildings block the sun.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "tests/render_support.h"
#include "tests/support.h"
#include "world/render/look.h"
#include "world/render/renderer.h"
#include "world/render/semantic.h"
#include "world/render/shadows.h"
#include "world/town.h"
#include "world/world.h"

using namespace dt;
using namespace dt::test;

namespace {

// Area of a triangle list seen from above, and the z values it uses.
double area(const std::vector<Eigen::Vector3f>& tris) {
  double a = 0;
  for (size_t i = 0; i + 2 < tris.size(); i += 3) {
    const Eigen::Vector3f u = tris[i + 1] - tris[i], v = tris[i + 2] - tris[i];
    a += 0.5 * (u.x() * v.y() - u.y() * v.x());  // > 0: counter-clockwise
  }
  return a;
}

// A 2 m cube standing on the ground at the origin, the sun at 45 degrees in the east.
const CasterBox kCube{{0, 0, 1}, {1, 1, 1}, 0};
const Eigen::Vector3f kSun45 = Eigen::Vector3f(1, 0, 1).normalized();

}  // namespace

TEST(Shadows, ABoxCastsItsFootprintPlusItsTopProjectedAwayFromTheSun) {
  std::vector<Eigen::Vector3f> road, kerb;
  const auto corners = boxCorners(kCube, Eigen::Matrix4f::Identity());
  appendHullShadow(corners, kSun45, 0.0f, road);
  // Footprint [-1, 1]^2, top 2 m up moved 2 m west: the hull is [-3, 1] x [-1, 1].
  EXPECT_NEAR(area(road), 8.0, 1e-4);
  for (const auto& v : road) {
    EXPECT_FLOAT_EQ(v.z(), 0.0f);
    EXPECT_GE(v.x(), -3.0f - 1e-5f);
    EXPECT_LE(v.x(), 1.0f + 1e-5f);
  }
  // On the sidewalks' plane only the part above it casts: the top moves 1.85 m.
  const float h = shadowPlaneZ(ShadowPlane::Sidewalk);
  appendHullShadow(corners, kSun45, h, kerb);
  EXPECT_NEAR(area(kerb), 2.0 * (2.0 + (2.0 - h)), 1e-4);
  // A box wholly below a plane casts nothing on it; nor does a sun at the horizon.
  std::vector<Eigen::Vector3f> none;
  appendHullShadow(boxCorners({{0, 0, 0.05f}, {1, 1, 0.05f}, 0}, Eigen::Matrix4f::Identity()),
                   kSun45, h, none);
  appendHullShadow(corners, Eigen::Vector3f(1, 0, 0.02f).normalized(), 0.0f, none);
  EXPECT_TRUE(none.empty());
}

TEST(Shadows, ThePlacedBoxIsTurnedAndMovedByItsModelMatrix) {
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();
  model.block<3, 3>(0, 0) = Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  model.block<3, 1>(0, 3) = Eigen::Vector3f(10, -4, 0);
  std::vector<Eigen::Vector3f> moved;
  appendHullShadow(boxCorners(kCube, model), Eigen::Vector3f(0, 0, 1), 0.0f, moved);
  // A sun overhead: the shadow is the footprint, 4 m^2, round the new centre.
  EXPECT_NEAR(area(moved), 4.0, 1e-4);
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& v : moved) mean += v / static_cast<float>(moved.size());
  EXPECT_NEAR(mean.x(), 10.0f, 0.3f);
  EXPECT_NEAR(mean.y(), -4.0f, 0.3f);
}

TEST(Shadows, TheIndexAnswersWhichGroundPointsAreShaded) {
  const ShadowMesh m = buildStaticShadows({kCube, {{40, 40, 5}, {2, 2, 5}, 0.3f}}, kSun45);
  ASSERT_FALSE(m.tiles.empty());
  const ShadowIndex index(m);
  EXPECT_TRUE(index.shaded(ShadowPlane::Road, -2.0f, 0.0f));   // behind the cube
  EXPECT_TRUE(index.shaded(ShadowPlane::Road, 0.5f, 0.5f));    // under it
  EXPECT_FALSE(index.shaded(ShadowPlane::Road, 2.0f, 0.0f));   // on its sunny side
  EXPECT_FALSE(index.shaded(ShadowPlane::Road, -3.5f, 0.0f));  // past the shadow's end
  EXPECT_FALSE(index.shaded(ShadowPlane::Road, 0.0f, 1.5f));   // beside it
  EXPECT_TRUE(index.shaded(ShadowPlane::Road, 33.0f, 40.0f));  // the tower's shadow, 10 m tall
  EXPECT_TRUE(index.shaded(ShadowPlane::Sidewalk, -2.0f, 0.0f));
  EXPECT_FALSE(index.shaded(ShadowPlane::Sidewalk, -2.95f, 0.0f));  // shorter on the kerb plane
  EXPECT_TRUE(buildStaticShadows({kCube}, Eigen::Vector3f(1, 0, 0.01f).normalized()).tiles.empty());
}

// Road pixels of Harbor at ClearNoon: those whose ground point Bullet says a
// building hides from the sun are darker, by the ambient light's share, than
// those it says are lit; nine in ten pixels on either side agree.
TEST(Shadows, RoadPixelsAreDarkWhereBuildingsBlockTheSun) {
  const Weather w = weather("ClearNoon");
  const Look L = lookOf(w);
  const Eigen::Vector3d sun = L.sun_dir.cast<double>();
  World world(harbor());
  const CameraSpec cam = smallCamera(320, 200, 90, "street");
  std::vector<double> lit, shaded;  // green channel of samples
  std::vector<std::pair<double, bool>> samples;
  size_t views = 0;
  for (size_t k = 0; k < harbor()->vehicleSpawns().size() && views < 6; ++k) {
    const Eigen::Matrix4d pose = spawnCameraPose(*harbor(), k);
    const CameraImage img = harborRenderer().renderView(world, cam, pose, w, 0);
    const Eigen::Matrix3d Kinv = cam.intrinsics().inverse(), R = pose.block<3, 3>(0, 0);
    const Eigen::Vector3d eye = pose.block<3, 1>(0, 3), axis = R.col(2);
    bool used = false;
    for (int r = 1; r < img.height; r += 5)
      for (int c = 2; c < img.width; c += 7) {
        const size_t i = at(img, c, r);
        if (img.semantic[i] != cls(SemanticClass::Road) || img.depth[i] > 50) continue;
        const Eigen::Vector3d dir =
            (R * (Kinv * Eigen::Vector3d(c + 0.5, r + 0.5, 1))).normalized();
        const Eigen::Vector3d p = eye + dir * (img.depth[i] / dir.dot(axis));
        // Towards the sun from just above the ground; trees and props are left out
        // (their Bullet shapes are not the boxes drawn).
        const Eigen::Vector3d from = p + Eigen::Vector3d(0, 0, 0.05), to = from + sun * 400.0;
        const auto hit = world.rayCast({from.x(), from.y(), from.z()}, {to.x(), to.y(), to.z()});
        if (hit && hit->body.kind != ActorKind::Building) continue;
        const double g = img.rgb[3 * i + 1];
        (hit ? shaded : lit).push_back(g);
        samples.push_back({g, hit.has_value()});
        used = true;
      }
    views += used;
  }
  ASSERT_GE(lit.size(), 20u) << "too few lit road samples";
  ASSERT_GE(shaded.size(), 20u) << "too few shaded road samples";
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  const double m_lit = median(lit), m_shaded = median(shaded);
  const float k = L.ambient.y() / (L.ambient.y() + L.sun_colour.y() * L.sun_dir.z());
  EXPECT_NEAR(m_shaded / m_lit, k, 0.12 * k) << "lit " << m_lit << ", shaded " << m_shaded;
  const double cut = std::sqrt(m_lit * m_shaded);
  int agree = 0;
  for (const auto& [g, in_shadow] : samples) agree += (g < cut) == in_shadow;
  EXPECT_GE(agree, 0.9 * static_cast<double>(samples.size()))
      << agree << " of " << samples.size() << " samples agree";
  std::printf(
      "[ shadows ] %zu lit and %zu shaded road samples in %zu views: green %.0f and %.0f "
      "(ratio %.3f, ambient share %.3f); %d of %zu agree with Bullet\n",
      lit.size(), shaded.size(), views, m_lit, m_shaded, m_shaded / m_lit, k, agree,
      samples.size());
}
