// The TownBuilder's insides (world/towns/town_builder.cpp: roads, junctions, lights,
// sidewalks; world/towns/town_scenery.cpp: buildings, props, spawn points).
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <random>
#include <utility>
#include <vector>

#include "world/towns/town_generator.h"

namespace dt {

// One road's end at a junction, as the junction sees it.
struct Arm {
  int edge = 0;
  RoadId road = kNone;
  bool starts = false;                           // the road starts at this junction
  double heading = 0;                            // outward, from the junction into the road
  Vec2 end{0, 0};                                // centre-line end point at the junction
  double half_out_left = 0, half_out_right = 0;  // road half widths seen looking outward
  bool sw_out_left = false, sw_out_right = false;
  double sidewalk_width = 3;
  std::vector<LaneId> in, out;  // index 0 = innermost
};

class TownBuilder {
 public:
  TownBuilder(RoadGraph g, const StyleParams& p, uint64_t seed)
      : g_(std::move(g)), p_(p), rng_(seed) {}

  Town build(const std::string& name, const std::string& style, uint64_t seed);

 private:
  RoadGraph g_;
  StyleParams p_;
  std::mt19937_64 rng_;
  Town t_;
  std::vector<std::pair<double, double>> trim_;  // per edge: at node a, at node b
  std::vector<std::vector<Arm>> arms_;           // per node
  std::vector<char> ring_node_;

  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }

  void expandRoundabouts();
  std::vector<std::pair<Vec2, double>> island_centres_;

  std::vector<std::vector<std::pair<int, bool>>> incidence() const;

  // How far each road end is cut back from its node: far enough to clear the
  // half widths of the roads crossing it (more when they cross at a slant).
  void computeTrims();

  void makeRoads();

  static Turn classify(double theta);

  void link(LaneId from, LaneId to, JunctionId j, Turn turn);
  // Whether node n's movement list allows driving from arm `in` into arm `out`.
  bool allowed(size_t n, const Arm& in, const Arm& out) const;

  void makeJunctions();

  // The far-side head of an incoming arm: on the right kerb of the road
  // straight on, just past its crosswalk; at a T's stem (no road straight on),
  // on the far kerb ahead.
  void farSide(const Junction& j, const std::vector<Arm>& arms, const Arm& in,
               TrafficLightHead& head);

  void makeControl(size_t n);

  void makeSidewalks();

  // Occupancy raster (0.5 m) of everything buildings and props must stay clear of.
  static constexpr double kRes = 0.5;
  cv::Mat reserved_;
  Vec2 origin_{0, 0};
  Vec2 lo_{0, 0}, hi_{0, 0};

  std::vector<cv::Point> toPixels(const Polygon& poly) const;
  void reserve(const Polygon& poly);
  bool isFree(const Polygon& poly) const;

  void rasteriseReserved();

  void placeBuildings();

  void addProp(PropKind k, const Vec2& p, double yaw, double height, double radius, int ref = kNone,
               double scale = 1);

  bool nearCrosswalkOrEnd(const Road& r, double s) const;

  void placeProps();

  void makeSpawns();
};

}  // namespace dt
