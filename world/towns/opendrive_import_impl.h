// The OpenDRIVE import's state, shared by its two files: opendrive_import.cpp
// (roads into the graph's edges, objects into scenery) and opendrive_junctions.cpp
// (junction movements, control, rings, connectivity). Private to world/towns/.
#pragma once

#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "world/opendrive/opendrive.h"
#include "world/towns/town_generator.h"

namespace dt::odr::detail {

constexpr double kDefaultSpeed = 13.9;  // m/s, when the file gives none
constexpr double kLinkGap = 1.5;        // m cut back at road-to-road links (room for a connector)
constexpr double kMaxSpan = 4000;       // m, the widest network built

struct SideLanes {
  int driving = 0;
  const Lane* sidewalk = nullptr;
  std::vector<std::string> dropped;  // lane types not modelled
};

// One run of lane sections with the same driving lane counts: one edge.
struct Piece {
  const Road* road = nullptr;
  double s0 = 0, s1 = 0;
  int forward = 0, backward = 0;
  std::vector<const LaneSection*> sections;
  const Lane *sidewalk_left = nullptr, *sidewalk_right = nullptr;  // the first section's
  int edge = 0;
};

class Importer {
 public:
  Importer(const Map& m, std::vector<std::string>* warnings) : m_(m), warnings_(warnings) {}

  Town build();

 private:
  const Map& m_;
  std::vector<std::string>* warnings_;
  std::map<std::string, const Road*> roads_;
  std::map<std::string, const Junction*> junctions_;
  std::vector<Piece> pieces_;
  std::map<std::string, std::vector<size_t>> pieces_of_;  // road id -> its pieces, in order
  RoadGraph g_;
  std::map<std::string, int> node_of_;  // node key -> node
  std::vector<Vec2> node_sum_;
  std::vector<int> node_count_;
  std::vector<std::string> elevated_;
  std::map<std::string, int> dropped_;
  int yields_ = 0;
  std::map<std::string, int> unmodelled_objects_;
  Vec2 lo_{1e18, 1e18}, hi_{-1e18, -1e18};  // the roads' bounding box

  std::string at(int line, const char* element) const;
  void warn(const std::string& w);
  static std::string list(const std::vector<std::string>& v);

  void checkLinks(const Road& r);

  SideLanes side(const std::vector<Lane>& lanes, const Road& r);

  void makePieces(const Road& r);

  // Node for one end of a road (the piece's end at s = 0 or s = length).
  int nodeFor(const Road& r, bool start, const Vec2& p);
  int node(const std::string& key, const Vec2& p);

  static RefPoint interpolate(const std::vector<RefPoint>& ref, double s);

  // Mean width of the driving lanes over the piece; throws when they differ
  // more than a road of one lane width can stand for.
  double laneWidth(const Piece& pc);

  // Lane changes across each border between driving lanes, from the inner
  // lane's roadMark (a lane's mark is its outer border's). Right lanes travel
  // with the reference line, so "increase" (-2 -> -1) is a move left for them
  // and a move right for left lanes (1 -> 2).
  static std::vector<unsigned char> changes(const std::vector<Lane>& lanes, int driving,
                                            bool right_side);

  void makeEdges();

  // The file's buildings, trees, street lamps and poles; with any of them the
  // builder places these instead of its own scatter.
  void makeScenery();

  // A crosswalk object: its s range (the outline's, else s -/+ length / 2) on
  // the edge that holds it.
  void crosswalk(const Road& r, const Object& o);

  // The edge at the end of road `id` that touches junction `j`, and which end.
  std::optional<std::pair<int, bool>> armOf(const std::string& id, const std::string& j) const;

  void makeMovements();

  // The lane pairs of one connection: the incoming lane (laneLink from), the
  // connecting road's lane (to) and that lane's link at its far end, as lane
  // indices of the two arms. Links from or to lanes that are not driving
  // lanes of the arm (a sidewalk's) are passed over.
  void laneLinks(const Connection& c, const Road& cr, std::pair<int, bool> in,
                 std::pair<int, bool> out, RoadGraph::Node& node,
                 std::set<std::pair<int, int>>& incomplete);

  // What the largest strongly connected part leaves out, by the file's road ids.
  void connectivity(const Town& town);

  // Junctions our export marks as parts of a roundabout; the rings counted
  // as the groups of such nodes joined by roads.
  void markRings();

  void makeControl();
};

}  // namespace dt::odr::detail
