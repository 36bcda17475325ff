// Triangle meshes for the renderer, built on the CPU: the whole Town once
// (tiled for frustum culling) and one mesh per actor shape (vehicle
// blueprints, walkers, traffic-light lamps), drawn instanced.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "world/render/semantic.h"
#include "world/town.h"

namespace dt {

enum class Material : uint8_t {
  Plain = 0,
  Road = 1,
  Facade = 2,
  Marking = 3,
  Foliage = 4,
  Lamp = 5,
  Glass = 6
};

struct Vertex {
  float pos[3];
  float normal[3];
  float uv[2];       // facades: metres along the wall, metres up
  uint8_t rgba[4];   // albedo
  uint8_t semantic;  // SemanticClass
  uint8_t material;  // Material
  uint8_t pad[2];
};

// What a tile holds decides its passes: flat surfaces only receive the sun's
// shadow (road level: lanes, junctions, markings; Sidewalk: the raised
// pavements and their kerbs), solids also cast it; the ground plane is drawn
// last so everything in front of it rejects its pixels early. Detail: small
// solids (poles, lamps, signs) drawn only near the camera.
enum class TileKind : uint8_t { Flat = 0, Solid = 1, Ground = 2, Detail = 3, Sidewalk = 4 };

// A box that casts the sun's shadow, in the mesh's frame: centre, half sizes,
// yaw about z (as Mesh::box takes them).
struct CasterBox {
  std::array<float, 3> centre{}, half{};
  float yaw = 0;
};

struct Tile {
  uint32_t first = 0, count = 0;  // vertex range (triangles)
  std::array<float, 3> lo{}, hi{};
  TileKind kind = TileKind::Flat;
};

struct Mesh {
  std::vector<Vertex> vertices;    // triangle list
  std::vector<Tile> tiles;         // empty for actor meshes
  std::vector<CasterBox> casters;  // every box but glass and lamps (see shadows.h)
  size_t triangles() const { return vertices.size() / 3; }

  void tri(const std::array<float, 3>& a, const std::array<float, 3>& b,
           const std::array<float, 3>& c, const std::array<uint8_t, 3>& rgb, SemanticClass cls,
           Material m = Material::Plain, const std::array<float, 6>& uv = {0, 0, 0, 0, 0, 0});
  // Axis-aligned in a local frame: centre, half sizes, yaw about z. Boxes of
  // every material but glass and lamps (small, inside a larger box) cast shadows.
  void box(const std::array<float, 3>& centre, const std::array<float, 3>& half, float yaw,
           const std::array<uint8_t, 3>& rgb, SemanticClass cls, Material m = Material::Plain,
           bool bottom = false, bool top = true);
};

Mesh buildTownMesh(const Town& town, float tile_size = 64.0f);

// Unit-placed actor meshes: vehicles centred on their bounding box, z from the
// ground (0) up; walkers likewise. Colour comes per instance (white albedo here).
Mesh buildVehicleMesh(int blueprint);
Mesh buildWalkerMesh();
// A lamp: a unit disc facing +x, coloured per instance.
Mesh buildLampMesh();

// Where each traffic-light head's three lamps are (world frame) and which way they face.
struct LampPlacement {
  int head;
  int colour;  // 0 red (top), 1 yellow, 2 green (bottom)
  std::array<float, 3> p;
  float yaw;
  float scale = 1;  // kFarHeadScale for a far-side head
};
std::vector<LampPlacement> lampPlacements(const Town& town);

}  // namespace dt
