// Bird's-eye-view labels as MILE and FIERY train on: an ego-centred, bit-packed
// semantic raster (road, lane markings, vehicles, pedestrians, light states),
// instance labels for vehicles and pedestrians (ids, centre heatmap, centre
// offsets, future flow) and a route map. Read from a Town and a World Snapshot;
// the static layers are rasterised once per Town by a BevRenderer.
//
// Frame: 192 x 192 pixels at 0.2 m, ego forward up, ego left to the image's
// left. A point (x, y) in the ego's ISO frame lies at image coordinates
// col = 96 - y / 0.2, row = 160 - x / 0.2, where integer coordinates are pixel
// CENTRES (OpenCV's convention): the ego's centre is the centre of pixel
// (row 160, col 96); pixel (r, c) covers coordinates [r - 0.5, r + 0.5) x [c - 0.5, c + 0.5).
// All buffers are row-major; multi-channel buffers interleave their channels.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "world/geometry.h"
#include "world/town.h"
#include "world/world.h"

namespace dt {

constexpr int kBevSize = 192;                 // pixels, square
constexpr double kBevResolution = 0.2;        // metres per pixel
constexpr double kBevEgoCol = 96.0;           // ego centre, pixel-centre coordinates
constexpr double kBevEgoRow = 160.0;          // 32 m visible ahead, 6.4 m behind
constexpr int kRouteSize = 64;                // the route map: same 38.4 m window ...
constexpr double kRouteResolution = 0.6;      // ... at a third of the resolution
constexpr double kRouteEgoCol = 32.0;         // = kBevEgoCol / 3
constexpr double kRouteEgoRow = 160.0 / 3.0;  // = kBevEgoRow / 3
constexpr double kRouteWidth = 3.5;           // metres: about one lane

// Bit k of a BEV pixel is class k; classes overlap (a vehicle on a road has both bits).
enum BevClass : int {
  kBevBackground = 0,   // set exactly where no other bit is
  kBevRoad = 1,         // lanes, junction connectors, junction areas
  kBevLaneMarking = 2,  // road centre lines, lane dividers, road edges
  kBevVehicle = 3,      // every vehicle's footprint but the ego's
  kBevPedestrian = 4,   // walkers
  kBevGreen = 5,        // light bands: 3 m of lane before a stop line, in its light's state
  kBevYellow = 6,
  kBevRed = 7,  // red lights and stop signs
};
constexpr int kBevClasses = 8;
const char* bevClassName(int cls);

// Continuous image coordinates of an ego-frame point (see the frame above).
struct BevPoint {
  double row = 0, col = 0;
};
BevPoint egoToBev(const Vec2& ego_xy);
Vec2 bevToEgo(double row, double col);
// A world point in the ego's ISO frame (x forward, y left).
Vec2 worldToEgo(const Pose2& ego, const Vec2& world);
Pose2 poseOf(const ActorState& a);

struct BevLabel {
  std::vector<uint8_t> bits;  // kBevSize * kBevSize, bit k = class k
  uint8_t at(int row, int col) const { return bits[static_cast<size_t>(row * kBevSize + col)]; }
  bool has(int row, int col, int cls) const { return (at(row, col) >> cls) & 1; }
  int count(int cls) const;  // pixels with the class's bit set
};

// FIERY-style instance labels for vehicles and pedestrians (the ego excluded).
// Each instance's centre is its actor's exact box centre in image coordinates.
struct BevInstances {
  std::vector<uint16_t> id;  // per pixel: 0 = none, else actor id + 1 (higher ids drawn last)
  // Per pixel: max over instances of exp(-d^2 / (2 sigma^2)), d in pixels, sigma = 3.
  std::vector<float> centre;
  // Per pixel, 2 channels (d_row, d_col): from the pixel to its instance's centre,
  // pixels; 0 outside instances.
  std::vector<float> offset;
  // Per pixel, 2 channels (d_row, d_col): how far the pixel's instance centre
  // moves from this tick to the next, pixels, in THIS tick's ego frame; 0
  // outside instances, without a next snapshot, and for actors gone by then.
  std::vector<float> flow;
  uint16_t idAt(int row, int col) const { return id[static_cast<size_t>(row * kBevSize + col)]; }
  float centreAt(int row, int col) const {
    return centre[static_cast<size_t>(row * kBevSize + col)];
  }
  float offsetAt(int row, int col, int ch) const {
    return offset[static_cast<size_t>((row * kBevSize + col) * 2 + ch)];
  }
  float flowAt(int row, int col, int ch) const {
    return flow[static_cast<size_t>((row * kBevSize + col) * 2 + ch)];
  }
};
constexpr double kBevCentreSigma = 3.0;  // pixels

// What one tick gives a learner: labels, instances and the route map.
struct BevFrame {
  BevLabel label;
  BevInstances instances;
  std::vector<uint8_t> route;  // kRouteSize * kRouteSize, 255 on the route, else 0
};

// Holds the Town's road and lane-marking layers rasterised once, world-aligned
// at kBevResolution; each call cuts the ego's window out of them and draws the
// dynamic layers in the ego frame. Const and stateless per call: one renderer
// can serve many Worlds and threads over the same Town.
class BevRenderer {
 public:
  explicit BevRenderer(TownPtr town);

  const Town& town() const { return *town_; }

  // Semantic labels. Light bands take their state from `now.lights`.
  // `ego_id`: the actor left out of the vehicle layer (kNone = none).
  BevLabel label(const Snapshot& now, const Pose2& ego, int ego_id = kNone) const;
  // The ego given as an actor is left out of its own label.
  BevLabel label(const Snapshot& now, const ActorState& ego) const;

  // Instance labels; `next` (the snapshot one tick later, or nullptr) gives the flow.
  BevInstances instances(const Snapshot& now, const Snapshot* next, const Pose2& ego,
                         int ego_id = kNone) const;
  BevInstances instances(const Snapshot& now, const Snapshot* next, const ActorState& ego) const;

  // All three at once; `route` in world-frame waypoints (see routeFromLanes).
  BevFrame frame(const Snapshot& now, const Snapshot* next, const Pose2& ego, int ego_id,
                 const std::vector<Vec2>& route) const;
  BevFrame frame(const Snapshot& now, const Snapshot* next, const ActorState& ego,
                 const std::vector<Vec2>& route) const;

  // The world-aligned static raster (bits 1 and 2 only), for inspection:
  // pixel (r, c) is centred at staticOrigin() + (c, r) * kBevResolution.
  int staticRows() const { return rows_; }
  int staticCols() const { return cols_; }
  Vec2 staticOrigin() const { return origin_; }
  uint8_t staticAt(int row, int col) const {
    return static_bits_[static_cast<size_t>(row) * static_cast<size_t>(cols_) +
                        static_cast<size_t>(col)];
  }

 private:
  struct LightBand {
    Polygon poly;  // world frame
    Vec2 centre;
    double radius = 0;
    int head = kNone;  // index into Town::lights / Snapshot::lights; kNone = stop sign
  };
  void rasteriseStatic();
  void drawDynamic(const Snapshot& now, const Pose2& ego, int ego_id, BevLabel& out) const;

  TownPtr town_;
  Vec2 origin_{0, 0};
  int rows_ = 0, cols_ = 0;
  std::vector<uint8_t> static_bits_;
  std::vector<LightBand> bands_;
};

// The route map alone: `route` as world-frame waypoints joined by a polyline
// kRouteWidth wide; only the part inside the window shows.
std::vector<uint8_t> renderRouteMap(const std::vector<Vec2>& route, const Pose2& ego);
// A route given as lanes: their centre lines end to end. Throws InputError on an unknown lane.
std::vector<Vec2> routeFromLanes(const Town& town, const std::vector<LaneId>& lanes);

// Colour rendering for people, RGB, painted bottom to top: background
// (20, 20, 20), road (110, 110, 110), lane marking (240, 240, 240), green
// (40, 200, 60), yellow (240, 200, 30), red (220, 40, 40), vehicle (40, 110, 240),
// pedestrian (240, 60, 200).
struct BevColour {
  uint8_t r, g, b;
};
BevColour bevPalette(int cls);
// The same colour as "#rrggbb", for charts.
std::string bevClassColor(int cls);
std::vector<uint8_t> bevToRgb(const BevLabel& label);  // kBevSize^2 * 3, RGB
// One class per pixel, as the model's decoder is trained on: the highest class
// bit set, max-pooled to size x size (size divides kBevSize; 96 pools 2 x 2).
std::vector<uint8_t> bevClassMap(const BevLabel& label, int size);
// The classes the BEV metrics report, offline (eval-bev) and closed loop
// (eval --bev-iou): road, lane marking, vehicle, pedestrian.
const std::vector<int>& bevScoredClasses();

// An 8-bit image (1 = grey, 3 = RGB channels), row-major, interleaved.
struct Image {
  int rows = 0, cols = 0, channels = 1;
  std::vector<uint8_t> data;
};
// PNG files, written atomically (X.partial, then renamed). Throw std::runtime_error.
void writePng(const std::string& path, const Image& img);
Image readPng(const std::string& path);  // grey or RGB, as stored
void writeBevPng(const std::string& path, const BevLabel& label);
void writeRoutePng(const std::string& path, const std::vector<uint8_t>& route);
void writeHeatmapPng(const std::string& path, const std::vector<float>& centre);  // 0..1 -> 0..255

}  // namespace dt
