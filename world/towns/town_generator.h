// Procedural towns. A style turns a seed into an abstract road graph (nodes,
// edges with lane counts and exact geometry, junction preferences); the builder
// turns any such graph into a lane-level Town with junction control, sidewalks,
// buildings, props and spawn points.
#pragma once

#include <array>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "world/town.h"

namespace dt {

struct RoadGraph {
  struct Node {
    Vec2 p{0, 0};
    bool roundabout = false;  // expanded into a one-way ring by the builder
    double ring_radius = 22;
    double signal_probability = 0;  // for crossings of three or more arms
    // Junction control. Generated: signals with signal_probability, else stop
    // signs by the builder's rule. Signals / None: as named (None leaves right
    // of way to the arbiter). Stops: stop signs on the arms whose edge sets
    // stop_a / stop_b at this node.
    enum class Control { Generated, Signals, Stops, None } control = Control::Generated;
    // Allowed movements as (incoming edge, outgoing edge); empty allows every
    // movement but U-turns.
    std::vector<std::pair<int, int>> movements;
    // Lane-level movements {incoming edge, its lane index, outgoing edge, its
    // lane index} (index 0 next to the centre line). A movement listed here
    // gets exactly these connectors; the others the builder's lane rule.
    std::vector<std::array<int, 4>> lane_movements;
    // Signal groups as lists of arms (edge, whether the edge starts here);
    // arms in none are grouped by the builder (opposite arms together).
    std::vector<std::vector<std::pair<int, bool>>> signal_groups;
    bool ring = false;  // already a node of a roundabout ring (an imported map)
  };
  struct Edge {
    int a = 0, b = 0;
    Polyline geom;  // from node a to node b; empty = straight line
    int forward = 1, backward = 1;
    double lane_width = 3.5;
    double speed_limit = 13.9;
    double sidewalk_width = 3.0;
    bool sidewalk_left = true, sidewalk_right = true;
    // How far the road is cut back from node a / node b; negative: computed
    // from the crossing roads' widths (the geometry then runs node to node).
    double trim_a = -1, trim_b = -1;
    bool stop_a = false, stop_b = false;  // stop signs with Control::Stops
    // Lane changes across the border between lanes i and i + 1 of a
    // direction (index 0 next to the centre line): bit 1 moving left (from
    // i + 1 into i), bit 2 moving right. Empty: every change allowed.
    std::vector<unsigned char> change_forward, change_backward;
    // Crosswalks as arc-length ranges along the edge (with crosswalks_given).
    std::vector<std::pair<double, double>> crosswalks;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  int rings = 0;  // roundabouts among the `ring` nodes
  // Buildings and props given with the graph (an imported map's objects):
  // when `scenery` is set the builder places these instead of its own
  // (traffic lights and stop signs still follow the junction control).
  bool scenery = false;
  // Crosswalks given on the edges (an imported map's): the builder makes none
  // of its own, and keeps those at the ends of junction arms.
  bool crosswalks_given = false;
  std::vector<Building> buildings;
  std::vector<Prop> props;
};

struct StyleParams {
  double building_height_min = 8, building_height_max = 30;
  double building_width_min = 8, building_width_max = 22;
  double building_depth_min = 8, building_depth_max = 18;
  double building_gap_probability = 0.15;  // chance of an open lot instead of a building
  double tree_spacing = 14;                // along sidewalks, metres (0 = none)
  int park_trees = 40;
  double street_light_spacing = 30;
  double min_road_length = 8;  // shortest road left between two junctions (m)
  // Vehicle spawn points only on the largest strongly connected part of the
  // lanes, when that part holds at least half of them (an imported map with
  // a few stray pieces), so that every route and traffic car stays on it.
  bool spawns_in_largest_part = false;
};

// Builds the Town (throws std::runtime_error if the graph cannot be realised).
Town buildTown(RoadGraph graph, const StyleParams& params, const std::string& name,
               const std::string& style, uint64_t seed);

// Circular arc from a to b bulging by `sagitta` metres (> 0 bulges to the left of a->b).
Polyline bulgedArc(const Vec2& a, const Vec2& b, double sagitta);

}  // namespace dt
