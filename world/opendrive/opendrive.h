// OpenDRIVE (ASAM, versions 1.4-1.6) road networks: the file's elements as
// read (parseOpenDrive), the reference-line geometry maths, and the export of
// a Town. Making a Town of a file is world/towns/opendrive_import.h.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "world/geometry.h"
#include "world/town.h"

namespace dt::odr {

// a + b ds + c ds^2 + d ds^3 with ds = s - s0 (laneOffset, width, elevation).
struct Cubic {
  double s0 = 0, a = 0, b = 0, c = 0, d = 0;
  double at(double s) const {
    const double x = s - s0;
    return a + x * (b + x * (c + x * d));
  }
};
// Value of a piecewise cubic (records sorted by s0) at s; 0 before the first.
double evalCubics(const std::vector<Cubic>& records, double s);

// One <geometry> record of a road's plan view.
struct Geometry {
  enum class Kind { Line, Arc, Spiral, Poly3, ParamPoly3 } kind = Kind::Line;
  double s = 0, x = 0, y = 0, hdg = 0, length = 0;
  double curvature = 0;                 // arc
  double curv_start = 0, curv_end = 0;  // spiral
  double a = 0, b = 0, c = 0, d = 0;    // poly3: v(u) in the local frame
  double au = 0, bu = 0, cu = 0, du = 0, av = 0, bv = 0, cv = 0, dv = 0;  // paramPoly3
  bool normalized = true;  // paramPoly3 pRange: [0, 1] (true) or [0, length]
  int line = 0;            // where it is in the file
};
const char* kindName(Geometry::Kind k);

// A point of a reference line: arc length from the road's start, pose.
struct RefPoint {
  double s = 0;
  Vec2 p{0, 0};
  double hdg = 0;
};
// Samples one geometry every `step` metres or less (both ends included, s
// measured along the road). Line and arc in closed form, the spiral's Fresnel
// integrals by Gauss-Legendre quadrature, the polynomials by their arc length.
std::vector<RefPoint> sampleGeometry(const Geometry& g, double step);

struct Lane {
  int id = 0;  // > 0 left of the reference line, < 0 right
  std::string type;
  std::vector<Cubic> width;  // s0 relative to the section's start
  std::optional<int> predecessor, successor;
  std::string mark_type, lane_change;  // the first <roadMark>
  int line = 0;
  double widthAt(double ds) const { return evalCubics(width, ds); }
};
struct LaneSection {
  double s = 0;
  std::vector<Lane> left, right;  // left: ids 1, 2, ...; right: -1, -2, ...
  int line = 0;
};

struct Link {
  std::string type;  // "road" or "junction"
  std::string id;
  std::string contact;  // "start" / "end" (roads only)
};

struct Signal {
  std::string id, type, subtype, orientation, name;
  double s = 0, t = 0;
  bool dynamic = false;
  int line = 0;
  bool isTrafficLight() const { return dynamic || type == "1000001"; }
  bool isStop() const { return type == "206"; }
  bool isYield() const { return type == "205"; }
};

// An <object> beside a road, in the road's coordinates.
struct Object {
  std::string id, type, name;
  double s = 0, t = 0, hdg = 0;  // hdg relative to the reference line
  double length = 0, width = 0, height = 0, radius = 0;
  // The s range of an <outline> of <cornerRoad>s, when there is one.
  std::optional<std::pair<double, double>> outline_s;
  int line = 0;
};

struct Road {
  std::string id, name, junction = "-1";
  double length = 0;
  std::optional<Link> predecessor, successor;
  std::vector<Geometry> plan;
  std::vector<Cubic> lane_offset;
  std::vector<LaneSection> sections;
  std::vector<Signal> signals;
  std::vector<Object> objects;
  double speed_limit = 0;  // m/s, 0 = not given
  bool elevated = false;   // an elevation or superelevation that is not flat
  int line = 0;
  bool inJunction() const { return junction != "-1"; }
};

struct Connection {
  std::string id, incoming, connecting, contact;
  std::vector<std::pair<int, int>> lane_links;  // from, to
  int line = 0;
};
struct Junction {
  std::string id, name;
  std::vector<Connection> connections;
  std::vector<std::string> controllers;
  bool roundabout = false;  // <userData code="dreamtown" value="roundabout"/>
  int line = 0;
};
struct Controller {
  std::string id;
  std::vector<std::string> signals;
};

struct Map {
  std::string path, name;
  std::vector<Road> roads;
  std::vector<Junction> junctions;
  std::vector<Controller> controllers;
};

// Reads an OpenDRIVE file. Throws InputError "<path>:<line>: <element>: ..."
// for a malformed file or an unsupported element.
Map parseOpenDrive(const std::string& path);

// The road's reference line sampled every `step` metres or less.
std::vector<RefPoint> sampleReference(const Road& r, double step = 1.0);

// Writes a town as OpenDRIVE 1.6 (as PATH.partial, renamed when complete).
// Import of the export gives the same lane graph.
void exportOpenDrive(const Town& town, const std::string& path);

}  // namespace dt::odr
