#include "world/render/scene.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "world/vehicle.h"

namespace dt {

namespace {

using V3 = std::array<float, 3>;
using RGB = std::array<uint8_t, 3>;

V3 v3(const Vec2& p, double z) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(z)};
}

// Douglas-Peucker on a dense centre line: straight roads become a few points.
void simplify(const std::vector<Vec2>& p, size_t a, size_t b, double tol, std::vector<char>& keep) {
  if (b <= a + 1) return;
  const Vec2 d = p[b] - p[a];
  const double len = d.norm();
  double worst = -1;
  size_t idx = a;
  for (size_t i = a + 1; i < b; ++i) {
    const double e = len > 1e-9 ? std::abs(cross2(d / len, p[i] - p[a])) : (p[i] - p[a]).norm();
    if (e > worst) worst = e, idx = i;
  }
  if (worst > tol) {
    keep[idx] = 1;
    simplify(p, a, idx, tol, keep);
    simplify(p, idx, b, tol, keep);
  }
}

Polyline simplified(const Polyline& pl, double tol = 0.02) {
  const auto& p = pl.points();
  if (p.size() < 3) return pl;
  std::vector<char> keep(p.size(), 0);
  keep.front() = keep.back() = 1;
  simplify(p, 0, p.size() - 1, tol, keep);
  std::vector<Vec2> out;
  for (size_t i = 0; i < p.size(); ++i)
    if (keep[i]) out.push_back(p[i]);
  return Polyline(std::move(out));
}

// A flat band between lateral offsets d_right < d_left of a centre line, at height z.
void band(Mesh& m, const Polyline& centre, double d_left, double d_right, double z, const RGB& rgb,
          SemanticClass cls, Material mat) {
  const Polyline c = simplified(centre);
  const Polyline l = c.offset(d_left), r = c.offset(d_right);
  for (size_t i = 0; i + 1 < c.size(); ++i) {
    const V3 a = v3(r.points()[i], z), b = v3(r.points()[i + 1], z), cc = v3(l.points()[i + 1], z),
             d = v3(l.points()[i], z);
    m.tri(a, b, cc, rgb, cls, mat);
    m.tri(a, cc, d, rgb, cls, mat);
  }
}

// Vertical wall along a polyline at lateral offset d, from z0 to z1, facing `side` (+1 left).
void wall(Mesh& m, const Polyline& centre, double d, double z0, double z1, int side, const RGB& rgb,
          SemanticClass cls) {
  const Polyline c = simplified(centre);
  const Polyline e = c.offset(d);
  for (size_t i = 0; i + 1 < e.size(); ++i) {
    const Vec2 a = e.points()[i], b = e.points()[i + 1];
    if (side > 0) {
      m.tri(v3(a, z0), v3(a, z1), v3(b, z1), rgb, cls);
      m.tri(v3(a, z0), v3(b, z1), v3(b, z0), rgb, cls);
    } else {
      m.tri(v3(a, z0), v3(b, z1), v3(a, z1), rgb, cls);
      m.tri(v3(a, z0), v3(b, z0), v3(b, z1), rgb, cls);
    }
  }
}

void polygonFan(Mesh& m, const Polygon& poly, double z, const RGB& rgb, SemanticClass cls,
                Material mat) {
  if (poly.size() < 3) return;
  const bool ccw = polygonArea(poly) > 0;
  for (size_t i = 1; i + 1 < poly.size(); ++i) {
    if (ccw)
      m.tri(v3(poly[0], z), v3(poly[i], z), v3(poly[i + 1], z), rgb, cls, mat);
    else
      m.tri(v3(poly[0], z), v3(poly[i + 1], z), v3(poly[i], z), rgb, cls, mat);
  }
}

void dashed(Mesh& m, const Polyline& line, double width, double on, double off, double z,
            const RGB& rgb) {
  for (double s = 0; s < line.length(); s += on + off)
    band(m, line.sub(s, std::min(s + on, line.length())), width / 2, -width / 2, z, rgb,
         SemanticClass::RoadLine, Material::Marking);
}

const RGB kAsphalt{62, 62, 66}, kWhite{225, 225, 220}, kYellow{220, 180, 40},
    kPavement{150, 148, 142};
const RGB kKerb{170, 168, 160}, kGrass{82, 112, 60}, kTrunk{90, 64, 40}, kMetal{80, 84, 90};
const RGB kBuildingColours[8] = {{170, 150, 130}, {190, 180, 160}, {140, 90, 75},
                                 {120, 125, 135}, {200, 195, 185}, {160, 120, 95},
                                 {100, 105, 115}, {185, 160, 120}};

}  // namespace

void Mesh::tri(const V3& a, const V3& b, const V3& c, const RGB& rgb, SemanticClass cls,
               Material mat, const std::array<float, 6>& uv) {
  const float ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const float vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  float n[3] = {uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx};
  const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (len < 1e-12f) return;
  for (float& x : n) x /= len;
  const V3* p[3] = {&a, &b, &c};
  for (int i = 0; i < 3; ++i) {
    Vertex v{};
    std::copy(p[i]->begin(), p[i]->end(), v.pos);
    std::copy(n, n + 3, v.normal);
    v.uv[0] = uv[2 * i];
    v.uv[1] = uv[2 * i + 1];
    v.rgba[0] = rgb[0];
    v.rgba[1] = rgb[1];
    v.rgba[2] = rgb[2];
    v.rgba[3] = 255;
    v.semantic = static_cast<uint8_t>(cls);
    v.material = static_cast<uint8_t>(mat);
    vertices.push_back(v);
  }
}

void Mesh::box(const V3& c, const V3& h, float yaw, const RGB& rgb, SemanticClass cls, Material mat,
               bool bottom, bool top_face) {
  if (mat != Material::Glass && mat != Material::Lamp) casters.push_back({c, h, yaw});
  const float cs = std::cos(yaw), sn = std::sin(yaw);
  auto P = [&](float x, float y, float z) -> V3 {
    return {c[0] + cs * x * h[0] - sn * y * h[1], c[1] + sn * x * h[0] + cs * y * h[1],
            c[2] + z * h[2]};
  };
  // uv on walls: metres along the face, metres above the box bottom.
  auto face = [&](V3 a, V3 b, V3 cc, V3 d, float w, float ht) {
    tri(a, b, cc, rgb, cls, mat, {0, 0, w, 0, w, ht});
    tri(a, cc, d, rgb, cls, mat, {0, 0, w, ht, 0, ht});
  };
  const float L = 2 * h[0], W = 2 * h[1], H = 2 * h[2];
  face(P(1, -1, -1), P(1, 1, -1), P(1, 1, 1), P(1, -1, 1), W, H);      // front (+x)
  face(P(-1, 1, -1), P(-1, -1, -1), P(-1, -1, 1), P(-1, 1, 1), W, H);  // back
  face(P(1, 1, -1), P(-1, 1, -1), P(-1, 1, 1), P(1, 1, 1), L, H);      // left (+y)
  face(P(-1, -1, -1), P(1, -1, -1), P(1, -1, 1), P(-1, -1, 1), L, H);  // right
  const Material top = mat == Material::Facade ? Material::Plain : mat;
  if (top_face) {
    tri(P(-1, -1, 1), P(1, -1, 1), P(1, 1, 1), rgb, cls, top);
    tri(P(-1, -1, 1), P(1, 1, 1), P(-1, 1, 1), rgb, cls, top);
  }
  if (bottom) {
    tri(P(-1, -1, -1), P(1, 1, -1), P(1, -1, -1), rgb, cls, top);
    tri(P(-1, -1, -1), P(-1, 1, -1), P(1, 1, -1), rgb, cls, top);
  }
}

namespace {

// Ground: a grid of 32 m squares, so it culls and fogs per vertex like the rest.
void addGround(Mesh& m, const Town& town) {
  const Vec2 lo = town.minCorner() - Vec2(250, 250), hi = town.maxCorner() + Vec2(250, 250);
  const double g = 32.0;
  for (double x = std::floor(lo.x() / g) * g; x < hi.x(); x += g)
    for (double y = std::floor(lo.y() / g) * g; y < hi.y(); y += g)
      polygonFan(m, {Vec2(x, y), Vec2(x + g, y), Vec2(x + g, y + g), Vec2(x, y + g)}, -0.02, kGrass,
                 SemanticClass::Terrain, Material::Plain);
}

// Lanes, junction boxes and connectors as asphalt.
void addRoads(Mesh& m, const Town& town) {
  for (const auto& l : town.lanes())
    if (!l.isConnector())
      band(m, l.centre, l.width / 2, -l.width / 2, 0.0, kAsphalt, SemanticClass::Road,
           Material::Road);
  for (const auto& j : town.junctions())
    polygonFan(m, j.area, 0.0, kAsphalt, SemanticClass::Road, Material::Road);
  for (const auto& l : town.lanes())  // connectors that leave the junction box (slanted arms)
    if (l.isConnector())
      band(m, l.centre, l.width / 2, -l.width / 2, -0.005, kAsphalt, SemanticClass::Road,
           Material::Road);
}

// Centre lines, lane dashes, edge lines, crosswalk stripes and stop lines.
void addMarkings(Mesh& m, const Town& town) {
  const double zm = 0.012, w = 0.14;
  for (const auto& r : town.roads()) {
    const double hl = r.halfWidthLeft(), hr = r.halfWidthRight();
    if (!r.one_way()) {
      band(m, r.centre, 0.2, 0.06, zm, kYellow, SemanticClass::RoadLine, Material::Marking);
      band(m, r.centre, -0.06, -0.2, zm, kYellow, SemanticClass::RoadLine, Material::Marking);
    }
    for (size_t i = 1; i < r.forward.size(); ++i)
      dashed(m, r.centre.offset(-r.lane_width * i), w, 3, 6, zm, kWhite);
    for (size_t i = 1; i < r.backward.size(); ++i)
      dashed(m, r.centre.offset(r.lane_width * i), w, 3, 6, zm, kWhite);
    band(m, r.centre, -hr + 0.15 + w / 2, -hr + 0.15 - w / 2, zm, kWhite, SemanticClass::RoadLine,
         Material::Marking);
    if (hl > 0)
      band(m, r.centre, hl - 0.15 + w / 2, hl - 0.15 - w / 2, zm, kWhite, SemanticClass::RoadLine,
           Material::Marking);
  }
  for (const auto& cw : town.crosswalks())
    for (const auto& stripe : cw.stripes())
      polygonFan(m, stripe, zm, kWhite, SemanticClass::RoadLine, Material::Marking);
  auto stopLine = [&](const Vec2& a, const Vec2& b) {
    band(m, Polyline::line(a, b), 0.2, -0.2, zm, kWhite, SemanticClass::RoadLine,
         Material::Marking);
  };
  for (const auto& h : town.lights()) stopLine(h.stop_line_a, h.stop_line_b);
  for (const auto& s : town.stopSigns()) stopLine(s.stop_line_a, s.stop_line_b);
}

// Sidewalks with their kerbs, and the corners between them.
void addSidewalks(Mesh& m, const Town& town) {
  for (const auto& s : town.sidewalks()) {
    const Road& r = town.road(s.road);
    const double hw = s.side > 0 ? r.halfWidthLeft() : r.halfWidthRight();
    const double d0 = s.side * hw, d1 = s.side * (hw + r.sidewalk_width);
    band(m, r.centre, std::max(d0, d1), std::min(d0, d1), kKerbHeight, kPavement,
         SemanticClass::Sidewalk, Material::Plain);
    wall(m, r.centre, d0, 0, kKerbHeight, -s.side, kKerb, SemanticClass::Sidewalk);
  }
  for (const auto& c : town.sidewalkCorners()) {
    if (!c.kerb.empty()) {  // outer corner: a band along the kerb, road on its left
      const double w = (c.area.front() - c.area.back()).norm();
      band(m, c.kerb, 0.0, -w, kKerbHeight, kPavement, SemanticClass::Sidewalk, Material::Plain);
      wall(m, c.kerb, 0.0, 0, kKerbHeight, +1, kKerb, SemanticClass::Sidewalk);
      continue;
    }
    polygonFan(m, c.area, kKerbHeight, kPavement, SemanticClass::Sidewalk, Material::Plain);
    // Kerb along the road-side edge (last point back to the first).
    const Vec2 a = c.area.back(), b = c.area.front();
    m.tri(v3(a, 0), v3(b, 0), v3(b, kKerbHeight), kKerb, SemanticClass::Sidewalk);
    m.tri(v3(a, 0), v3(b, kKerbHeight), v3(a, kKerbHeight), kKerb, SemanticClass::Sidewalk);
  }
}

void addBuildings(Mesh& m, const Town& town) {
  for (const auto& b : town.buildings())
    m.box(v3(b.centre, b.height / 2),
          {static_cast<float>(b.length / 2), static_cast<float>(b.width / 2),
           static_cast<float>(b.height / 2)},
          static_cast<float>(b.yaw), kBuildingColours[b.colour % 8], SemanticClass::Building,
          Material::Facade);
}

void addProp(Mesh& m, const Prop& p) {
  const float yaw = static_cast<float>(p.yaw);
  switch (p.kind) {
    case PropKind::Tree: {
      const float h = static_cast<float>(p.height);
      const float r = 0.32f * h;
      m.box(v3(p.p, h * 0.25), {0.2f, 0.2f, h * 0.25f}, 0, kTrunk, SemanticClass::Vegetation,
            Material::Plain, false, false);
      const RGB leaf{static_cast<uint8_t>(50 + (p.p.x() > 0 ? 10 : 0)), 105, 45};
      m.box(v3(p.p, h * 0.5 + r * 0.7), {r, r, r * 0.8f},
            static_cast<float>(std::fmod(p.p.x() * 0.37, 1.5)), leaf, SemanticClass::Vegetation,
            Material::Foliage, true);
      break;
    }
    case PropKind::StreetLight: {
      m.box(v3(p.p, p.height / 2), {0.09f, 0.09f, static_cast<float>(p.height / 2)}, yaw, kMetal,
            SemanticClass::Pole);
      const Vec2 arm = p.p + unitFromHeading(p.yaw) * 0.9;
      m.box(v3(arm, p.height - 0.1), {0.9f, 0.06f, 0.06f}, yaw, kMetal, SemanticClass::Pole);
      m.box(v3(p.p + unitFromHeading(p.yaw) * 1.7, p.height - 0.2), {0.3f, 0.15f, 0.08f}, yaw,
            {240, 235, 200}, SemanticClass::Pole, Material::Lamp, true);
      break;
    }
    case PropKind::Pole:
      m.box(v3(p.p, p.height / 2), {0.06f, 0.06f, static_cast<float>(p.height / 2)}, 0, kMetal,
            SemanticClass::Pole);
      break;
    case PropKind::TrafficLight: {
      const float k = static_cast<float>(p.scale);
      m.box(v3(p.p, 1.9), {0.1f, 0.1f, 1.9f}, yaw, kMetal, SemanticClass::Pole);
      // Housing for three lamps, facing traffic (lamps are drawn per frame).
      m.box(v3(p.p + unitFromHeading(p.yaw) * (0.12 * k), 4.3), {0.12f * k, 0.22f * k, 0.62f * k},
            yaw, {25, 25, 25}, SemanticClass::TrafficLight, Material::Plain, true);
      break;
    }
    case PropKind::StopSign: {
      m.box(v3(p.p, 1.1), {0.04f, 0.04f, 1.1f}, yaw, kMetal, SemanticClass::Pole);
      // Octagonal plate facing traffic (+x of yaw), slightly in front of the pole.
      const Vec2 c = p.p + unitFromHeading(p.yaw) * 0.06;
      const Vec2 side = leftNormal(p.yaw);
      const double zc = 2.0;
      m.casters.push_back({v3(c, zc), {0.01f, 0.38f, 0.38f}, yaw});  // the plate's shadow
      for (int i = 0; i < 8; ++i) {
        const double a0 = kPi / 8 + i * kPi / 4, a1 = a0 + kPi / 4;
        auto pt = [&](double a) {
          return v3(c + side * (0.38 * std::cos(a)), zc + 0.38 * std::sin(a));
        };
        m.tri(v3(c, zc), pt(a1), pt(a0), {200, 20, 25}, SemanticClass::TrafficSign);
        m.tri(v3(c, zc), pt(a0), pt(a1), {200, 20, 25}, SemanticClass::TrafficSign);
      }
      break;
    }
  }
}

// Buckets the triangles into tiles by centroid and kind (the first
// `ground_tris` are the ground grid), laid out contiguously.
void tile(Mesh& m, size_t ground_tris, float tile_size) {
  auto kindOf = [&](const Vertex& v, size_t t) {
    if (t < ground_tris) return TileKind::Ground;  // the ground grid comes first
    const auto c = static_cast<SemanticClass>(v.semantic);
    if (c == SemanticClass::Pole || c == SemanticClass::TrafficSign) return TileKind::Detail;
    if (c == SemanticClass::Sidewalk) return TileKind::Sidewalk;
    return (c == SemanticClass::Road || c == SemanticClass::RoadLine || c == SemanticClass::Terrain)
               ? TileKind::Flat
               : TileKind::Solid;
  };
  std::map<std::tuple<int, int, int>, std::vector<size_t>> buckets;
  const size_t ntri = m.vertices.size() / 3;
  for (size_t t = 0; t < ntri; ++t) {
    const Vertex* v = &m.vertices[3 * t];
    const float cx = (v[0].pos[0] + v[1].pos[0] + v[2].pos[0]) / 3,
                cy = (v[0].pos[1] + v[1].pos[1] + v[2].pos[1]) / 3;
    buckets[{static_cast<int>(kindOf(v[0], t)), static_cast<int>(std::floor(cx / tile_size)),
             static_cast<int>(std::floor(cy / tile_size))}]
        .push_back(t);
  }
  std::vector<Vertex> sorted;
  sorted.reserve(m.vertices.size());
  for (const auto& [key, tris] : buckets) {
    Tile tile;
    tile.kind = static_cast<TileKind>(std::get<0>(key));
    tile.first = static_cast<uint32_t>(sorted.size());
    tile.lo = {1e30f, 1e30f, 1e30f};
    tile.hi = {-1e30f, -1e30f, -1e30f};
    for (size_t t : tris)
      for (int k = 0; k < 3; ++k) {
        const Vertex& v = m.vertices[3 * t + k];
        for (int a = 0; a < 3; ++a) {
          tile.lo[a] = std::min(tile.lo[a], v.pos[a]);
          tile.hi[a] = std::max(tile.hi[a], v.pos[a]);
        }
        sorted.push_back(v);
      }
    tile.count = static_cast<uint32_t>(sorted.size()) - tile.first;
    m.tiles.push_back(tile);
  }
  m.vertices = std::move(sorted);
}

}  // namespace

Mesh buildTownMesh(const Town& town, float tile_size) {
  Mesh m;
  addGround(m, town);
  const size_t ground_tris = m.vertices.size() / 3;
  addRoads(m, town);
  addMarkings(m, town);
  addSidewalks(m, town);
  addBuildings(m, town);
  for (const auto& p : town.props()) addProp(m, p);
  tile(m, ground_tris, tile_size);
  return m;
}

Mesh buildVehicleMesh(int blueprint) {
  const auto& bp = vehicleBlueprints()[static_cast<size_t>(blueprint)];
  Mesh m;
  const float L = static_cast<float>(bp.length), W = static_cast<float>(bp.width),
              H = static_cast<float>(bp.height);
  const float r = static_cast<float>(bp.wheel_radius);
  const RGB white{255, 255, 255}, glass{40, 48, 58}, tyre{22, 22, 22};
  const bool van = bp.name == "van";
  const float body_h = van ? 0.62f * H : 0.5f * H;
  const float body_z0 = r * 0.9f;
  // Lower body (instance colour), cabin (instance colour, darker glass band), wheels.
  m.box({0, 0, body_z0 + (body_h - body_z0) / 2}, {L / 2, W / 2, (body_h - body_z0) / 2}, 0, white,
        SemanticClass::Vehicle, Material::Plain, true);
  const float cab_len = van ? 0.78f * L : (bp.name == "suv" ? 0.6f * L : 0.5f * L);
  const float cab_x = van ? -0.08f * L : -0.06f * L;
  m.box({cab_x, 0, body_h + (H - body_h) / 2}, {cab_len / 2, W * 0.45f, (H - body_h) / 2}, 0, white,
        SemanticClass::Vehicle);
  m.box({cab_x + cab_len / 2 + 0.01f, 0, body_h + (H - body_h) * 0.45f},
        {0.02f, W * 0.42f, (H - body_h) * 0.35f}, 0, glass, SemanticClass::Vehicle,
        Material::Glass);
  m.box({cab_x, 0, body_h + (H - body_h) * 0.45f},
        {cab_len / 2 - 0.1f, W * 0.455f, (H - body_h) * 0.3f}, 0, glass, SemanticClass::Vehicle,
        Material::Glass);
  for (int i = 0; i < 4; ++i) {
    const float x = (i < 2 ? 1 : -1) * static_cast<float>(bp.wheelbase) / 2;
    const float y = (i % 2 ? 1 : -1) * (static_cast<float>(bp.track) / 2);
    m.box({x, y, r}, {r, 0.12f, r}, 0, tyre, SemanticClass::Vehicle);
  }
  // Lights: white front, red rear.
  m.box({L / 2 + 0.01f, 0, body_h * 0.8f}, {0.01f, W * 0.4f, 0.06f}, 0, {240, 240, 220},
        SemanticClass::Vehicle, Material::Lamp);
  m.box({-L / 2 - 0.01f, 0, body_h * 0.8f}, {0.01f, W * 0.4f, 0.06f}, 0, {180, 20, 20},
        SemanticClass::Vehicle, Material::Lamp);
  return m;
}

Mesh buildWalkerMesh() {
  Mesh m;
  const RGB white{255, 255, 255}, skin{200, 160, 130}, dark{40, 40, 50};
  m.box({0, -0.1f, 0.42f}, {0.1f, 0.08f, 0.42f}, 0, dark, SemanticClass::Pedestrian);
  m.box({0, 0.1f, 0.42f}, {0.1f, 0.08f, 0.42f}, 0, dark, SemanticClass::Pedestrian);
  m.box({0, 0, 1.15f}, {0.13f, 0.22f, 0.32f}, 0, white, SemanticClass::Pedestrian);
  m.box({0, 0, 1.6f}, {0.1f, 0.09f, 0.12f}, 0, skin, SemanticClass::Pedestrian);
  return m;
}

Mesh buildLampMesh() {
  Mesh m;
  const RGB white{255, 255, 255};
  for (int i = 0; i < 8; ++i) {
    const float a0 = static_cast<float>(2 * kPi * i / 8),
                a1 = static_cast<float>(2 * kPi * (i + 1) / 8);
    m.tri({0, 0, 0}, {0, std::cos(a0), std::sin(a0)}, {0, std::cos(a1), std::sin(a1)}, white,
          SemanticClass::TrafficLight, Material::Lamp);
  }
  return m;
}

std::vector<LampPlacement> lampPlacements(const Town& town) {
  std::vector<LampPlacement> out;
  for (size_t i = 0; i < town.lights().size(); ++i) {
    const auto& h = town.lights()[i];
    auto head = [&](const Vec2& pole, double k) {
      const Vec2 front = pole + unitFromHeading(h.yaw) * (0.25 * k);
      for (int c = 0; c < 3; ++c)
        out.push_back({static_cast<int>(i), c, v3(front, 4.3 + 0.4 * k * (1 - c)),
                       static_cast<float>(h.yaw), static_cast<float>(k)});
    };
    head(h.p, 1.0);
    if (h.has_far) head(h.far_p, kFarHeadScale);
  }
  return out;
}

}  // namespace dt
