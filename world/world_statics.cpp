#include "world/town_cache.h"
#include "world/world_impl.h"

namespace dt {

namespace {

// Wheel rays against the town's surface (road plane and raised sidewalks), read
// from the Town's height raster instead of Bullet's broadphase: the only things
// wheels stand on here are those two levels, and this is the hottest call of a tick.
class SurfaceRaycaster : public btVehicleRaycaster {
 public:
  SurfaceRaycaster(const Town& town, btRigidBody* ground) : town_(town), ground_(ground) {}
  void* castRay(const btVector3& from, const btVector3& to,
                btVehicleRaycasterResult& result) override {
    const btVector3 d = to - from;
    if (d.z() >= 0) return nullptr;
    // Sample the surface under the ray's end (rays are near vertical).
    const double h = town_.groundHeight(Vec2(to.x(), to.y()));
    const double f = (h - from.z()) / d.z();
    if (f < 0 || f > 1) return nullptr;
    result.m_hitPointInWorld = from + d * static_cast<btScalar>(f);
    result.m_hitNormalInWorld = btVector3(0, 0, 1);
    result.m_distFraction = static_cast<btScalar>(f);
    return ground_;
  }

 private:
  const Town& town_;
  btRigidBody* ground_;
};

}  // namespace

namespace {

std::shared_ptr<StaticColliders> buildColliders(const Town& town) {
  auto C = std::make_shared<StaticColliders>();
  const auto add = [&](std::unique_ptr<btCollisionShape> shape, const btTransform& tr,
                       ActorKind kind, int index) {
    C->items.push_back({shape.get(), tr, kind, index});
    C->shapes.push_back(std::move(shape));
  };
  // Ground.
  {
    btTransform tr;
    tr.setIdentity();
    add(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0), tr, ActorKind::Ground, 0);
  }
  // Raised sidewalks (and their kerbs) as one triangle mesh of prisms.
  C->kerb_mesh = std::make_unique<btTriangleMesh>();
  auto prism = [&](const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    const float h = static_cast<float>(kKerbHeight);
    auto v = [](const Vec2& p, float z) {
      return btVector3(static_cast<float>(p.x()), static_cast<float>(p.y()), z);
    };
    C->kerb_mesh->addTriangle(v(a, h), v(b, h), v(c, h));
    C->kerb_mesh->addTriangle(v(a, h), v(c, h), v(d, h));
    const Vec2* q[4] = {&a, &b, &c, &d};
    for (int i = 0; i < 4; ++i) {
      const Vec2& p0 = *q[i];
      const Vec2& p1 = *q[(i + 1) % 4];
      if ((p1 - p0).norm() < 1e-4) continue;
      C->kerb_mesh->addTriangle(v(p0, 0), v(p1, 0), v(p1, h));
      C->kerb_mesh->addTriangle(v(p0, 0), v(p1, h), v(p0, h));
    }
  };
  for (const auto& s : town.sidewalks()) {
    // bandPolygon: right offset points, then left offset points reversed.
    const size_t n = s.area.size() / 2;
    for (size_t i = 0; i + 1 < n; ++i)
      prism(s.area[i], s.area[i + 1], s.area[2 * n - 2 - i], s.area[2 * n - 1 - i]);
  }
  for (const auto& c : town.sidewalkCorners()) {
    if (c.kerb.empty()) {
      prism(c.area[0], c.area[1], c.area[2], c.area[3]);
      continue;
    }
    const size_t n = c.area.size() / 2;  // a band, laid out as the sidewalks
    for (size_t i = 0; i + 1 < n; ++i)
      prism(c.area[i], c.area[i + 1], c.area[2 * n - 2 - i], c.area[2 * n - 1 - i]);
  }
  if (C->kerb_mesh->getNumTriangles() > 0) {
    btTransform tr;
    tr.setIdentity();
    add(std::make_unique<btBvhTriangleMeshShape>(C->kerb_mesh.get(), true), tr, ActorKind::Kerb, 0);
  }
  // Buildings and props.
  for (size_t i = 0; i < town.buildings().size(); ++i) {
    const Building& b = town.buildings()[i];
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(btVector3(b.centre.x(), b.centre.y(), b.height / 2));
    tr.setRotation(btQuaternion(btVector3(0, 0, 1), b.yaw));
    add(std::make_unique<btBoxShape>(btVector3(b.length / 2, b.width / 2, b.height / 2)), tr,
        ActorKind::Building, static_cast<int>(i));
  }
  for (size_t i = 0; i < town.props().size(); ++i) {
    const Prop& p = town.props()[i];
    const double h = p.kind == PropKind::Tree ? 3.0 : p.height;
    btTransform tr;
    tr.setIdentity();
    tr.setOrigin(btVector3(p.p.x(), p.p.y(), h / 2));
    add(std::make_unique<btCylinderShapeZ>(btVector3(p.radius, p.radius, h / 2)), tr,
        ActorKind::Prop, static_cast<int>(i));
  }
  return C;
}

}  // namespace

std::shared_ptr<StaticColliders> world_detail::staticColliders(const Town& town) {
  return sharedForTown<StaticColliders>(town, [&] { return buildColliders(town); });
}

void World::Impl::addTownStatics(const Town& town) {
  colliders = staticColliders(town);
  for (const StaticColliders::Item& it : colliders->items)
    addStatic(it.shape, it.transform, it.kind, it.index);
  // The ground is the first static.
  raycaster = std::make_unique<SurfaceRaycaster>(town, statics.front().get());
}

}  // namespace dt
