// The Town: the static half of the simulation (as MuJoCo's mjModel). Built once
// from (style, seed) by the generator, immutable afterwards, shared by any number
// of Worlds. Holds the lane-level road network, junction control (signal groups,
// stop signs), crosswalks, sidewalks, buildings, props and spawn points.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "world/geometry.h"

namespace dt {

using LaneId = int;
using RoadId = int;
using JunctionId = int;
constexpr int kNone = -1;
// Sidewalks are raised above the road by a kerb of this height (m).
constexpr double kKerbHeight = 0.15;

enum class Marking { None, Solid, Dashed, DoubleSolid };  // DoubleSolid = yellow centre line
enum class Turn { None, Straight, Left, Right };          // for connector lanes

const char* markingName(Marking m);
const char* turnName(Turn t);

// A lane: one direction of travel, centreline sampled from exact geometry.
// Road lanes run between junctions; connector lanes run through a junction.
struct Lane {
  LaneId id = kNone;
  RoadId road = kNone;          // kNone for connectors
  JunctionId junction = kNone;  // set for connectors
  int index = 0;                // 0 = next to the road's centre line (leftmost of its direction)
  double width = 3.5;
  double speed_limit = 13.9;  // m/s
  Polyline centre;
  std::vector<LaneId> successors, predecessors;
  LaneId left = kNone, right = kNone;  // same-direction neighbours
  // Whether a car may change into the left / right neighbour (road marks).
  bool may_change_left = true, may_change_right = true;
  Marking left_marking = Marking::None, right_marking = Marking::None;
  Turn turn = Turn::None;
  // Control at the lane's end (road lanes entering a junction).
  JunctionId ends_at = kNone;
  int signal_group = kNone;  // index into Junction::signal_groups, kNone if unsignalised
  bool stop_sign = false;

  bool isConnector() const { return junction != kNone; }
  double length() const { return centre.length(); }
};

// A road between two junctions. The centre line runs from `from` to `to`
// (trimmed at the junction boxes); forward lanes lie to its right (right-hand
// traffic), backward lanes to its left. One-way roads have no backward lanes.
struct Road {
  RoadId id = kNone;
  JunctionId from = kNone, to = kNone;
  Polyline centre;
  double lane_width = 3.5;
  double sidewalk_width = 3.0;
  double speed_limit = 13.9;
  std::vector<LaneId> forward, backward;  // index 0 next to the centre line
  bool one_way() const { return backward.empty(); }
  double halfWidthRight() const { return lane_width * forward.size(); }
  double halfWidthLeft() const { return lane_width * backward.size(); }
};

// Which arms of a junction get green together, and the lanes they hold.
struct SignalGroup {
  std::vector<RoadId> roads;  // incoming arms
  std::vector<LaneId> lanes;  // incoming road lanes controlled
  std::vector<int> heads;     // indices into Town::lights
};

struct Junction {
  JunctionId id = kNone;
  Vec2 centre{0, 0};
  Polygon area;  // drivable area between the trimmed road ends (convex)
  std::vector<RoadId> roads;
  std::vector<LaneId> connectors;
  std::vector<SignalGroup> signal_groups;  // empty when unsignalised
  bool roundabout = false;                 // part of a roundabout ring
  bool bend = false;                       // two arms only: a corner, not a crossing
  bool signalized() const { return !signal_groups.empty(); }
};

struct Crosswalk {
  JunctionId junction = kNone;
  RoadId road = kNone;
  Polygon area;  // 4 corners
  Vec2 a, b;     // the walking line across the road, kerb to kerb
  // The painted zebra: 0.5 m stripes every metre along a->b, 3.2 m long.
  std::vector<Polygon> stripes() const;
};

// A sidewalk strip along one side of a road, with the line walkers follow.
struct Sidewalk {
  RoadId road = kNone;
  int side = 0;  // +1 left of the road centre line, -1 right
  Polygon area;
  Polyline path;
};

// Raised kerbed pavement pieces at junction corners (between two arms). Inner
// corners (arms less than 180 degrees apart) are a quad chamfering the corner;
// outer ones (the far side of a bend or a T) follow a fillet of the road edge,
// `kerb`, and are a band of it (bandPolygon layout, road side last).
struct SidewalkCorner {
  JunctionId junction = kNone;
  Polygon area;
  Polyline kerb;  // empty for quads
};

struct Building {
  Polygon footprint;  // oriented rectangle
  Vec2 centre;
  double yaw = 0, length = 10, width = 10, height = 10;
  int colour = 0;
};

enum class PropKind { Tree, StreetLight, Pole, TrafficLight, StopSign };
const char* propKindName(PropKind k);

struct Prop {
  PropKind kind = PropKind::Tree;
  Vec2 p{0, 0};
  double yaw = 0;
  double height = 5;
  double radius = 0.15;  // collision radius of the trunk / pole
  int ref = kNone;       // TrafficLight: index into Town::lights
  double scale = 1;      // TrafficLight: size of the head (kFarHeadScale across the junction)
};

// Far-side traffic-light heads are this much larger than near ones: a lamp
// 0.48 m across is about 2 pixels of a tiny model's 80 x 208 image at 22 m.
constexpr double kFarHeadScale = 1.5;

// A traffic-light head facing one incoming arm of a signalised junction.
struct TrafficLightHead {
  JunctionId junction = kNone;
  int group = kNone;
  RoadId road = kNone;
  Vec2 p{0, 0};    // pole position (kerb corner)
  double yaw = 0;  // direction the lamps face (towards approaching traffic)
  Vec2 stop_line_a, stop_line_b;
  // A second, larger head across the junction facing the same arm (a
  // far-side signal): from the stop line the near head is above the front
  // camera's crop, the far one in view.
  Vec2 far_p{0, 0};
  bool has_far = false;
};

struct StopSign {
  JunctionId junction = kNone;
  RoadId road = kNone;
  Vec2 p{0, 0};
  double yaw = 0;
  Vec2 stop_line_a, stop_line_b;
};

struct SpawnPoint {
  Pose2 pose;
  LaneId lane = kNone;  // kNone for sidewalk spawn points
  int sidewalk = kNone;
  double s = 0;
};

struct TownStats {
  double road_length_m = 0;  // road centre lines, outside junctions
  double lane_length_m = 0;  // driving lanes, outside junctions (both directions)
  int lanes = 0, junctions = 0, signalized_junctions = 0, roundabouts = 0;
  int crosswalks = 0, buildings = 0, spawn_points = 0;
  bool strongly_connected = false;
};

// Where a point lies in a lane's frame.
struct LaneFrame {
  LaneId lane = kNone;
  double s = 0;  // along the lane from its start
  double d = 0;  // lateral, left positive
  double distance = 1e18;
  double heading = 0;  // lane heading at s
};

class Town {
 public:
  // Named towns and styles live in town_catalog.h; this is the generator's output.
  Town() = default;

  const std::string& name() const { return name_; }
  const std::string& style() const { return style_; }
  uint64_t seed() const { return seed_; }

  const std::vector<Lane>& lanes() const { return lanes_; }
  const std::vector<Road>& roads() const { return roads_; }
  const std::vector<Junction>& junctions() const { return junctions_; }
  const std::vector<Crosswalk>& crosswalks() const { return crosswalks_; }
  const std::vector<Sidewalk>& sidewalks() const { return sidewalks_; }
  const std::vector<SidewalkCorner>& sidewalkCorners() const { return corners_; }
  const std::vector<Building>& buildings() const { return buildings_; }
  const std::vector<Prop>& props() const { return props_; }
  const std::vector<TrafficLightHead>& lights() const { return lights_; }
  const std::vector<StopSign>& stopSigns() const { return stop_signs_; }
  const std::vector<SpawnPoint>& vehicleSpawns() const { return vehicle_spawns_; }
  const std::vector<SpawnPoint>& walkerSpawns() const { return walker_spawns_; }
  const Lane& lane(LaneId id) const { return lanes_.at(static_cast<size_t>(id)); }
  const Road& road(RoadId id) const { return roads_.at(static_cast<size_t>(id)); }
  const Junction& junction(JunctionId id) const { return junctions_.at(static_cast<size_t>(id)); }

  // Bounding box of everything in the town, metres.
  Vec2 minCorner() const { return min_; }
  Vec2 maxCorner() const { return max_; }

  // Queries.
  // Nearest lane centreline to (x, y); with a heading hint, lanes whose
  // direction differs by more than 90 degrees are skipped.
  LaneFrame nearestLane(const Vec2& q, std::optional<double> heading = std::nullopt,
                        double max_distance = 30.0) const;
  LaneFrame laneFrame(LaneId lane, const Vec2& q) const;
  bool isDrivable(const Vec2& q) const;
  bool isOnSidewalk(const Vec2& q) const;
  bool insideBuilding(const Vec2& q) const;
  // Height of the walkable / drivable surface: kKerbHeight on sidewalks, else 0.
  // O(1) from a 0.25 m raster (vehicle wheel rays use it every substep).
  double groundHeight(const Vec2& q) const;
  const std::vector<LaneId>& successors(LaneId id) const { return lane(id).successors; }
  const std::vector<LaneId>& predecessors(LaneId id) const { return lane(id).predecessors; }

  TownStats stats() const;
  // Every lane reachable from every lane, over successors and lane changes.
  bool stronglyConnected() const;

 private:
  friend class TownBuilder;
  void buildIndex();
  void buildSurface();

  std::string name_, style_;
  uint64_t seed_ = 0;
  std::vector<Lane> lanes_;
  std::vector<Road> roads_;
  std::vector<Junction> junctions_;
  std::vector<Crosswalk> crosswalks_;
  std::vector<Sidewalk> sidewalks_;
  std::vector<SidewalkCorner> corners_;
  std::vector<Building> buildings_;
  std::vector<Prop> props_;
  std::vector<TrafficLightHead> lights_;
  std::vector<StopSign> stop_signs_;
  std::vector<SpawnPoint> vehicle_spawns_, walker_spawns_;
  Vec2 min_{0, 0}, max_{0, 0};
  int roundabouts_ = 0;

  // Uniform grid over lane segments, sidewalk and building polygons for queries.
  struct Cell {
    std::vector<std::pair<LaneId, uint32_t>> lane_segments;
    std::vector<int> junctions, sidewalks, corners, buildings;
  };
  double cell_ = 8.0;
  int nx_ = 0, ny_ = 0;
  std::vector<Cell> grid_;
  static constexpr double kSurfaceRes = 0.25;
  int sx_ = 0, sy_ = 0;
  std::vector<uint8_t> surface_;  // 1 = raised sidewalk
  const Cell* cellAt(const Vec2& q) const;
  template <typename F>
  void forCellsAround(const Vec2& q, double radius, F&& f) const;
};

using TownPtr = std::shared_ptr<const Town>;

// The lanes of the largest strongly connected part of a lane graph (over
// successors and lane changes), as a mask by lane id.
std::vector<char> largestStronglyConnected(const std::vector<Lane>& lanes);

}  // namespace dt
