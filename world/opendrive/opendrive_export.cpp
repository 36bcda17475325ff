// Town -> OpenDRIVE 1.6. Each road's centre line is written as the line
// records between its samples (the file reproduces the polyline exactly),
// its lanes as driving lanes of one width with sidewalk lanes beside them;
// each connector lane as a connecting road inside its junction, with the
// connection and lane links; traffic lights as dynamic signals with one
// controller per signal group, stop signs as signals of type 206.
#include <algorithm>
#include <cmath>
#include <map>
#include <pugixml.hpp>
#include <sstream>

#include "world/opendrive/opendrive.h"
#include "world/util/io.h"

namespace dt::odr {

namespace {

std::string id(int k) { return std::to_string(k + 1); }

void planView(pugi::xml_node road, const Polyline& centre) {
  pugi::xml_node pv = road.append_child("planView");
  const auto& pts = centre.points();
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    const Vec2 d = pts[i + 1] - pts[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    pugi::xml_node g = pv.append_child("geometry");
    g.append_attribute("s") = centre.sAt(i);
    g.append_attribute("x") = pts[i].x();
    g.append_attribute("y") = pts[i].y();
    g.append_attribute("hdg") = std::atan2(d.y(), d.x());
    g.append_attribute("length") = len;
    g.append_child("line");
  }
}

void width(pugi::xml_node lane, double w) {
  pugi::xml_node n = lane.append_child("width");
  n.append_attribute("sOffset") = 0.0;
  n.append_attribute("a") = w;
  n.append_attribute("b") = 0.0;
  n.append_attribute("c") = 0.0;
  n.append_attribute("d") = 0.0;
}

const char* markType(Marking m) {
  switch (m) {
    case Marking::Solid:
      return "solid";
    case Marking::Dashed:
      return "broken";
    case Marking::DoubleSolid:
      return "solid solid";
    case Marking::None:
      return "none";
  }
  return "none";
}

pugi::xml_node lane(pugi::xml_node side, int lane_id, const char* type, double w) {
  pugi::xml_node l = side.append_child("lane");
  l.append_attribute("id") = lane_id;
  l.append_attribute("type") = type;
  l.append_attribute("level") = "false";
  width(l, w);
  return l;
}

void roadMark(pugi::xml_node lane, Marking m, const char* change) {
  pugi::xml_node rm = lane.append_child("roadMark");
  rm.append_attribute("sOffset") = 0.0;
  rm.append_attribute("type") = markType(m);
  rm.append_attribute("color") = m == Marking::DoubleSolid ? "yellow" : "white";
  rm.append_attribute("laneChange") = change;
}

// The laneChange of the border outside lane `inner` towards `outer` (see the
// import: "increase" is a move left for right lanes, right for left lanes).
const char* laneChange(const dt::Lane& inner, const dt::Lane& outer, bool right_side) {
  const bool left = outer.may_change_left, right = inner.may_change_right;
  if (left && right) return "both";
  if (!left && !right) return "none";
  return (left == right_side) ? "increase" : "decrease";
}

void link(pugi::xml_node parent, const char* tag, const char* type, const std::string& eid,
          const char* contact = nullptr) {
  pugi::xml_node l = parent.append_child(tag);
  l.append_attribute("elementType") = type;
  l.append_attribute("elementId") = eid.c_str();
  if (contact) l.append_attribute("contactPoint") = contact;
}

void speed(pugi::xml_node road, double v) {
  pugi::xml_node t = road.append_child("type");
  t.append_attribute("s") = 0.0;
  t.append_attribute("type") = "town";
  pugi::xml_node sp = t.append_child("speed");
  sp.append_attribute("max") = v;
  sp.append_attribute("unit") = "m/s";
}

// The road's OpenDRIVE lane id of one of its lanes: forward lanes are the
// right lanes -1, -2, ..., backward lanes the left lanes 1, 2, ...
int odrLaneId(const dt::Road& r, LaneId l) {
  for (size_t i = 0; i < r.forward.size(); ++i)
    if (r.forward[i] == l) return -static_cast<int>(i) - 1;
  for (size_t i = 0; i < r.backward.size(); ++i)
    if (r.backward[i] == l) return static_cast<int>(i) + 1;
  return 0;
}

// Where an object goes on a reference line.
struct Place {
  size_t line = 0;
  double s = 0, distance = 1e18;
};

// The file, section by section: the header, each road with its lanes and
// signals, each connector lane as a connecting road, the objects (crosswalks,
// buildings, props), and each junction with its connections and controllers.
class Exporter {
 public:
  explicit Exporter(const Town& town) : town_(town) {
    pugi::xml_node decl = doc_.append_child(pugi::node_declaration);
    decl.append_attribute("version") = "1.0";
    decl.append_attribute("encoding") = "UTF-8";
    root_ = doc_.append_child("OpenDRIVE");
    const int n_roads = static_cast<int>(town.roads().size());
    for (const dt::Junction& j : town.junctions())
      for (LaneId c : j.connectors) {
        const int k = n_roads + static_cast<int>(connector_road_.size());
        connector_road_[c] = k;
      }
    // Every road's and connecting road's file id and reference line.
    for (const dt::Road& r : town.roads()) lines_.push_back({id(r.id), &r.centre});
    for (const auto& [c, k] : connector_road_) lines_.push_back({id(k), &town.lane(c).centre});
  }

  std::string write() {
    header();
    for (const dt::Road& r : town_.roads()) road(r);
    for (const auto& [c, k] : connector_road_) connectingRoad(c, k);
    // Buildings and props (but the control's lights and signs) as objects of
    // the nearest road, in its coordinates; crosswalks across their road.
    for (const Crosswalk& cw : town_.crosswalks()) crosswalk(cw);
    for (const Building& b : town_.buildings())
      addObject(b.centre, b.yaw, "building", "building " + std::to_string(b.colour), b.length,
                b.width, b.height, 0);
    for (const Prop& p : town_.props()) {
      const char* type = p.kind == PropKind::Tree          ? "tree"
                         : p.kind == PropKind::StreetLight ? "streetLamp"
                         : p.kind == PropKind::Pole        ? "pole"
                                                           : nullptr;
      if (type) addObject(p.p, p.yaw, type, type, 0, 0, p.height, p.radius);
    }
    for (const dt::Junction& j : town_.junctions()) junction(j);
    std::ostringstream out;
    doc_.save(out, "  ");
    return out.str();
  }

 private:
  const Town& town_;
  pugi::xml_document doc_;
  pugi::xml_node root_;
  std::map<LaneId, int> connector_road_;  // connector lane -> its road's index
  std::vector<std::pair<std::string, const Polyline*>> lines_;
  int object_id_ = 0;

  void header() {
    pugi::xml_node header = root_.append_child("header");
    header.append_attribute("revMajor") = 1;
    header.append_attribute("revMinor") = 6;
    header.append_attribute("name") = town_.name().c_str();
    header.append_attribute("version") = "1";
    header.append_attribute("vendor") = "dreamtown";
    header.append_attribute("north") = town_.maxCorner().y();
    header.append_attribute("south") = town_.minCorner().y();
    header.append_attribute("east") = town_.maxCorner().x();
    header.append_attribute("west") = town_.minCorner().x();
  }

  // A road between junctions: one lane section (its sidewalks as lanes), and
  // the lights and stop signs at the stop lines of its incoming lanes.
  void road(const dt::Road& r) {
    pugi::xml_node road = root_.append_child("road");
    road.append_attribute("name") = ("road " + id(r.id)).c_str();
    road.append_attribute("length") = r.centre.length();
    road.append_attribute("id") = id(r.id).c_str();
    road.append_attribute("junction") = "-1";
    pugi::xml_node lk = road.append_child("link");
    link(lk, "predecessor", "junction", id(r.from));
    link(lk, "successor", "junction", id(r.to));
    speed(road, r.speed_limit);
    planView(road, r.centre);
    pugi::xml_node lanes = road.append_child("lanes");
    pugi::xml_node sec = lanes.append_child("laneSection");
    sec.append_attribute("s") = 0.0;
    bool sidewalk_left = false, sidewalk_right = false;
    for (const Sidewalk& s : town_.sidewalks())
      if (s.road == r.id) (s.side > 0 ? sidewalk_left : sidewalk_right) = true;
    laneSide(sec, r, "left", r.backward, 1, sidewalk_left);
    pugi::xml_node centre = sec.append_child("center").append_child("lane");
    centre.append_attribute("id") = 0;
    centre.append_attribute("type") = "none";
    centre.append_attribute("level") = "false";
    roadMark(centre,
             r.forward.empty() || r.backward.empty() ? Marking::Solid : Marking::DoubleSolid,
             "none");
    laneSide(sec, r, "right", r.forward, -1, sidewalk_right);
    pugi::xml_node signals;
    for (size_t h = 0; h < town_.lights().size(); ++h) {
      const TrafficLightHead& head = town_.lights()[h];
      if (head.road == r.id)
        signal(road, signals, r, "light" + std::to_string(h), head.stop_line_a, head.stop_line_b,
               head.p, head.junction, true);
    }
    for (size_t k = 0; k < town_.stopSigns().size(); ++k) {
      const StopSign& st = town_.stopSigns()[k];
      if (st.road == r.id)
        signal(road, signals, r, "stop" + std::to_string(k), st.stop_line_a, st.stop_line_b, st.p,
               st.junction, false);
    }
  }

  void laneSide(pugi::xml_node sec, const dt::Road& r, const char* tag,
                const std::vector<LaneId>& ids, int sign, bool sidewalk) {
    if (ids.empty()) return;
    pugi::xml_node sd = sec.append_child(tag);
    for (size_t i = 0; i < ids.size(); ++i) {
      const dt::Lane& l = town_.lane(ids[i]);
      pugi::xml_node ln = lane(sd, sign * static_cast<int>(i + 1), "driving", l.width);
      // A lane's roadMark is its outer border's.
      roadMark(ln, l.right_marking,
               i + 1 < ids.size() ? laneChange(l, town_.lane(ids[i + 1]), sign < 0) : "none");
    }
    if (sidewalk) lane(sd, sign * static_cast<int>(ids.size() + 1), "sidewalk", r.sidewalk_width);
  }

  // A light or stop sign of road `r` (its <signals> made when it has none).
  static void signal(pugi::xml_node road, pugi::xml_node& signals, const dt::Road& r,
                     const std::string& sid, const Vec2& line_a, const Vec2& line_b,
                     const Vec2& pole, JunctionId j, bool light) {
    if (!signals) signals = road.append_child("signals");
    const auto pr = r.centre.project((line_a + line_b) * 0.5);
    const auto pp = r.centre.project(pole);
    const double lateral =
        cross2(unitFromHeading(r.centre.headingAt(pp.s)), pole - r.centre.pointAt(pp.s));
    pugi::xml_node s = signals.append_child("signal");
    s.append_attribute("s") = pr.s;
    s.append_attribute("t") = lateral;
    s.append_attribute("id") = sid.c_str();
    s.append_attribute("name") = light ? "traffic light" : "stop";
    s.append_attribute("dynamic") = light ? "yes" : "no";
    s.append_attribute("orientation") = r.to == j ? "+" : "-";
    s.append_attribute("zOffset") = light ? 2.0 : 1.5;
    s.append_attribute("country") = "OpenDRIVE";
    s.append_attribute("type") = light ? "1000001" : "206";
    s.append_attribute("subtype") = "-1";
  }

  // A connecting road: one connector lane, its reference line the lane's
  // centre (lane -1 with a lane offset of half its width).
  void connectingRoad(LaneId c, int k) {
    const dt::Lane& l = town_.lane(c);
    const dt::Lane& from = town_.lane(l.predecessors.at(0));
    const dt::Lane& to = town_.lane(l.successors.at(0));
    const dt::Road& rin = town_.road(from.road);
    const dt::Road& rout = town_.road(to.road);
    pugi::xml_node road = root_.append_child("road");
    road.append_attribute("name") = ("connector " + id(c)).c_str();
    road.append_attribute("length") = l.centre.length();
    road.append_attribute("id") = id(k).c_str();
    road.append_attribute("junction") = id(l.junction).c_str();
    pugi::xml_node lk = road.append_child("link");
    const bool in_fwd = odrLaneId(rin, from.id) < 0, out_fwd = odrLaneId(rout, to.id) < 0;
    link(lk, "predecessor", "road", id(rin.id), in_fwd ? "end" : "start");
    link(lk, "successor", "road", id(rout.id), out_fwd ? "start" : "end");
    speed(road, l.speed_limit);
    planView(road, l.centre);
    pugi::xml_node lanes = road.append_child("lanes");
    pugi::xml_node off = lanes.append_child("laneOffset");
    off.append_attribute("s") = 0.0;
    off.append_attribute("a") = l.width / 2;
    off.append_attribute("b") = 0.0;
    off.append_attribute("c") = 0.0;
    off.append_attribute("d") = 0.0;
    pugi::xml_node sec = lanes.append_child("laneSection");
    sec.append_attribute("s") = 0.0;
    pugi::xml_node centre = sec.append_child("center").append_child("lane");
    centre.append_attribute("id") = 0;
    centre.append_attribute("type") = "none";
    centre.append_attribute("level") = "false";
    pugi::xml_node ln = lane(sec.append_child("right"), -1, "driving", l.width);
    pugi::xml_node ll = ln.insert_child_before("link", ln.first_child());
    ll.append_child("predecessor").append_attribute("id") = odrLaneId(rin, from.id);
    ll.append_child("successor").append_attribute("id") = odrLaneId(rout, to.id);
  }

  // Where an object goes: the nearest foot of a perpendicular from it onto a
  // segment of a road's or connecting road's reference line, or onto its
  // continuation past the end (s and t then put it back exactly); without
  // one, the nearest point of any line.
  Place nearest(const Vec2& p) const {
    Place square, any;
    for (size_t i = 0; i < lines_.size(); ++i) {
      const Polyline& c = *lines_[i].second;
      const auto& pts = c.points();
      for (size_t k = 0; k + 1 < pts.size(); ++k) {
        const Vec2 d = pts[k + 1] - pts[k];
        const double len2 = d.squaredNorm();
        if (len2 < 1e-12) continue;
        const double u = (p - pts[k]).dot(d) / len2;
        const double uc = std::clamp(u, 0.0, 1.0);
        const double dist = (pts[k] + d * uc - p).norm();
        const double s_at = c.sAt(k) + uc * std::sqrt(len2);
        if (u > 1e-6 && u < 1 - 1e-6 && dist < square.distance) square = {i, s_at, dist};
        // Past the line's end: s beyond its length (the import goes on
        // straight along the last heading).
        if (k + 2 == pts.size() && u >= 1 - 1e-6) {
          const double far = std::abs(cross2(d, p - pts[k])) / std::sqrt(len2);
          if (far < square.distance) square = {i, c.sAt(k) + u * std::sqrt(len2), far};
        }
        if (dist < any.distance) any = {i, s_at, dist};
      }
    }
    return square.distance < 1e17 ? square : any;
  }

  // A new <object> of road `road_id` with the attributes every object has
  // (the road's <objects> made, before its <signals>, when it has none).
  pugi::xml_node newObject(const std::string& road_id, const char* type, const char* name, double s,
                           double t, double hdg) {
    pugi::xml_node road = root_.find_child_by_attribute("road", "id", road_id.c_str());
    pugi::xml_node objs = road.child("objects");
    if (!objs)
      objs = road.child("signals") ? road.insert_child_before("objects", road.child("signals"))
                                   : road.append_child("objects");
    pugi::xml_node o = objs.append_child("object");
    o.append_attribute("id") = ("o" + std::to_string(object_id_++)).c_str();
    o.append_attribute("type") = type;
    o.append_attribute("name") = name;
    o.append_attribute("s") = s;
    o.append_attribute("t") = t;
    o.append_attribute("zOffset") = 0.0;
    o.append_attribute("hdg") = hdg;
    o.append_attribute("orientation") = "none";
    return o;
  }

  void addObject(const Vec2& p, double yaw, const char* type, const std::string& name,
                 double length, double width, double height, double radius) {
    const Place at = nearest(p);
    const auto& [road_id, centre] = lines_[at.line];
    const double s = at.s;
    const double h = centre->headingAt(std::min(s, centre->length()));
    const Vec2 base = s <= centre->length() ? centre->pointAt(s)
                                            : centre->pointAt(centre->length()) +
                                                  unitFromHeading(h) * (s - centre->length());
    pugi::xml_node o = newObject(road_id, type, name.c_str(), s,
                                 cross2(unitFromHeading(h), p - base), wrapAngle(yaw - h));
    if (length > 0) o.append_attribute("length") = length;
    if (width > 0) o.append_attribute("width") = width;
    if (radius > 0) o.append_attribute("radius") = radius;
    o.append_attribute("height") = height;
  }

  // A crosswalk: an object across the road with its outline in road
  // coordinates (kerb to kerb over the zebra's s range).
  void crosswalk(const Crosswalk& cw) {
    const dt::Road& r = town_.road(cw.road);
    double s0 = 1e18, s1 = -1e18;
    for (const Vec2& c : cw.area) {
      const double cs = r.centre.project(c).s;
      s0 = std::min(s0, cs), s1 = std::max(s1, cs);
    }
    const double hl = r.halfWidthLeft(), hr = r.halfWidthRight();
    pugi::xml_node o =
        newObject(id(r.id), "crosswalk", "crosswalk", (s0 + s1) / 2, (hl - hr) / 2, 0.0);
    o.append_attribute("length") = s1 - s0;
    o.append_attribute("width") = hl + hr;
    o.append_attribute("height") = 0.0;
    pugi::xml_node outline = o.append_child("outlines").append_child("outline");
    outline.append_attribute("id") = 0;
    outline.append_attribute("closed") = "true";
    for (const auto& [cs, ct] : {std::pair{s0, hl}, {s1, hl}, {s1, -hr}, {s0, -hr}}) {
      pugi::xml_node c = outline.append_child("cornerRoad");
      c.append_attribute("s") = cs;
      c.append_attribute("t") = ct;
      c.append_attribute("dz") = 0.0;
      c.append_attribute("height") = 0.0;
    }
  }

  // A junction's controllers (one a signal group), then the junction with its
  // connections (one a connector lane) and the controllers it uses.
  void junction(const dt::Junction& j) {
    for (size_t g = 0; g < j.signal_groups.size(); ++g) {
      pugi::xml_node ctl = root_.append_child("controller");
      ctl.append_attribute("id") = (id(j.id) + "_" + std::to_string(g)).c_str();
      ctl.append_attribute("name") =
          ("junction " + id(j.id) + " group " + std::to_string(g)).c_str();
      for (int h : j.signal_groups[g].heads) {
        pugi::xml_node c = ctl.append_child("control");
        c.append_attribute("signalId") = ("light" + std::to_string(h)).c_str();
        c.append_attribute("type") = "0";
      }
    }
    pugi::xml_node jn = root_.append_child("junction");
    jn.append_attribute("id") = id(j.id).c_str();
    jn.append_attribute("name") = ("junction " + id(j.id)).c_str();
    for (LaneId c : j.connectors) {
      const dt::Lane& l = town_.lane(c);
      const dt::Lane& from = town_.lane(l.predecessors.at(0));
      pugi::xml_node cn = jn.append_child("connection");
      cn.append_attribute("id") = id(c).c_str();
      cn.append_attribute("incomingRoad") = id(from.road).c_str();
      cn.append_attribute("connectingRoad") = id(connector_road_.at(c)).c_str();
      cn.append_attribute("contactPoint") = "start";
      pugi::xml_node ll = cn.append_child("laneLink");
      ll.append_attribute("from") = odrLaneId(town_.road(from.road), from.id);
      ll.append_attribute("to") = -1;
    }
    for (size_t g = 0; g < j.signal_groups.size(); ++g) {
      pugi::xml_node c = jn.append_child("controller");
      c.append_attribute("id") = (id(j.id) + "_" + std::to_string(g)).c_str();
      c.append_attribute("type") = "0";
      c.append_attribute("sequence") = static_cast<int>(g);
    }
    if (j.roundabout) {
      pugi::xml_node u = jn.append_child("userData");
      u.append_attribute("code") = "dreamtown";
      u.append_attribute("value") = "roundabout";
    }
  }
};

}  // namespace

void exportOpenDrive(const Town& town, const std::string& path) {
  writeFileAtomic(path, Exporter(town).write());
}

}  // namespace dt::odr
