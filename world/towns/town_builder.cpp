// Turns an abstract RoadGraph into a lane-level Town.
#include <algorithm>
#include <map>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "world/towns/town_builder_impl.h"
#include "world/towns/town_generator.h"

namespace dt {

Polyline bulgedArc(const Vec2& a, const Vec2& b, double sagitta) {
  const Vec2 ch = b - a;
  const double c = ch.norm();
  if (std::abs(sagitta) < 1e-3) return Polyline::line(a, b);
  const double h = std::abs(sagitta);
  const double R = (c * c / 4 + h * h) / (2 * h);
  const double alpha = std::asin(std::min(1.0, c / (2 * R)));
  const double chord_yaw = std::atan2(ch.y(), ch.x());
  // Bulging left of a->b means the arc turns right (clockwise).
  const double sgn = sagitta > 0 ? -1.0 : 1.0;
  return Polyline::arc(a, chord_yaw - sgn * alpha, sgn / R, R * 2 * alpha);
}

Town TownBuilder::build(const std::string& name, const std::string& style, uint64_t seed) {
  t_.name_ = name;
  t_.style_ = style;
  t_.seed_ = seed;
  expandRoundabouts();
  for (auto& e : g_.edges)
    if (e.geom.empty()) e.geom = Polyline::line(g_.nodes[e.a].p, g_.nodes[e.b].p);
  computeTrims();
  makeRoads();
  makeJunctions();
  makeSidewalks();
  rasteriseReserved();
  placeBuildings();
  placeProps();
  makeSpawns();
  t_.buildIndex();
  return std::move(t_);
}

void TownBuilder::expandRoundabouts() {
  ring_node_.assign(g_.nodes.size(), 0);
  for (size_t n = 0; n < g_.nodes.size(); ++n) ring_node_[n] = g_.nodes[n].ring;
  t_.roundabouts_ += g_.rings;
  const size_t n_nodes = g_.nodes.size();
  for (size_t n = 0; n < n_nodes; ++n) {
    if (!g_.nodes[n].roundabout) continue;
    const Vec2 c = g_.nodes[n].p;
    const double R = g_.nodes[n].ring_radius;
    struct Spoke {
      size_t edge;
      double angle;
    };
    std::vector<Spoke> spokes;
    for (size_t e = 0; e < g_.edges.size(); ++e) {
      auto& ed = g_.edges[e];
      if (ed.a != static_cast<int>(n) && ed.b != static_cast<int>(n)) continue;
      const Vec2 other = g_.nodes[ed.a == static_cast<int>(n) ? ed.b : ed.a].p;
      spokes.push_back({e, std::atan2(other.y() - c.y(), other.x() - c.x())});
    }
    std::sort(spokes.begin(), spokes.end(), [](auto& x, auto& y) { return x.angle < y.angle; });
    std::vector<int> ring;
    for (auto& s : spokes) {
      RoadGraph::Node rn;
      rn.p = c + unitFromHeading(s.angle) * R;
      ring.push_back(static_cast<int>(g_.nodes.size()));
      g_.nodes.push_back(rn);
      ring_node_.push_back(1);
      auto& ed = g_.edges[s.edge];
      if (ed.a == static_cast<int>(n))
        ed.a = ring.back();
      else
        ed.b = ring.back();
      ed.geom = Polyline();  // straight from the ring node
    }
    const size_t k = spokes.size();
    for (size_t i = 0; i < k; ++i) {
      const double a0 = spokes[i].angle;
      double a1 = spokes[(i + 1) % k].angle;
      if (a1 <= a0) a1 += 2 * kPi;
      RoadGraph::Edge re;
      re.a = ring[i];
      re.b = ring[(i + 1) % k];
      re.forward = 1;
      re.backward = 0;
      re.lane_width = 4.0;
      re.speed_limit = 8.3;
      re.sidewalk_left = false;  // the central island
      re.geom = Polyline::arc(g_.nodes[re.a].p, a0 + kPi / 2, 1.0 / R, R * (a1 - a0));
      g_.edges.push_back(re);
    }
    g_.nodes[n].roundabout = false;
    t_.roundabouts_++;
    island_centres_.push_back({c, R});
  }
  // Drop the ring centres, which no road touches any more, and renumber.
  std::vector<int> deg(g_.nodes.size(), 0), remap(g_.nodes.size(), kNone);
  for (const auto& e : g_.edges) deg[e.a]++, deg[e.b]++;
  std::vector<RoadGraph::Node> kept;
  std::vector<char> kept_ring;
  for (size_t i = 0; i < g_.nodes.size(); ++i)
    if (deg[i] > 0) {
      remap[i] = static_cast<int>(kept.size());
      kept.push_back(g_.nodes[i]);
      kept_ring.push_back(ring_node_[i]);
    }
  for (auto& e : g_.edges) e.a = remap[e.a], e.b = remap[e.b];
  g_.nodes = std::move(kept);
  ring_node_ = std::move(kept_ring);
}

std::vector<std::vector<std::pair<int, bool>>> TownBuilder::incidence() const {
  std::vector<std::vector<std::pair<int, bool>>> inc(g_.nodes.size());
  for (size_t e = 0; e < g_.edges.size(); ++e) {
    inc[g_.edges[e].a].push_back({static_cast<int>(e), true});
    inc[g_.edges[e].b].push_back({static_cast<int>(e), false});
  }
  return inc;
}

void TownBuilder::computeTrims() {
  auto inc = incidence();
  trim_.assign(g_.edges.size(), {0.0, 0.0});
  for (size_t n = 0; n < g_.nodes.size(); ++n) {
    struct End {
      int edge;
      bool starts;
      double heading, half;
    };
    std::vector<End> ends;
    for (auto [e, starts] : inc[n]) {
      const auto& ed = g_.edges[e];
      const double h =
          starts ? ed.geom.headingAt(0) : wrapAngle(ed.geom.headingAt(ed.geom.length()) + kPi);
      ends.push_back({e, starts, h, ed.lane_width * std::max(ed.forward, ed.backward)});
    }
    const double margin = ring_node_[n] ? 2.5 : (ends.size() == 2 ? 2.0 : 4.0);
    for (const End& a : ends) {
      double t = 0;
      for (const End& b : ends) {
        if (&a == &b) continue;
        const double sn = std::abs(std::sin(wrapAngle(b.heading - a.heading)));
        if (sn > 0.25) t = std::max(t, b.half / sn);
      }
      const double fixed = a.starts ? g_.edges[a.edge].trim_a : g_.edges[a.edge].trim_b;
      (a.starts ? trim_[a.edge].first : trim_[a.edge].second) = fixed >= 0 ? fixed : t + margin;
    }
  }
}

void TownBuilder::makeRoads() {
  for (size_t e = 0; e < g_.edges.size(); ++e) {
    const auto& ed = g_.edges[e];
    const double L = ed.geom.length();
    const double s0 = trim_[e].first, s1 = L - trim_[e].second;
    if (s1 - s0 < p_.min_road_length)
      throw std::runtime_error("town generator: road " + std::to_string(e) +
                               " is too short after junction trimming");
    Road r;
    r.id = static_cast<RoadId>(t_.roads_.size());
    r.from = ed.a;
    r.to = ed.b;
    r.centre = ed.geom.sub(s0, s1);
    r.lane_width = ed.lane_width;
    r.sidewalk_width = ed.sidewalk_width;
    r.speed_limit = ed.speed_limit;
    auto addLanes = [&](int count, bool fwd) {
      std::vector<LaneId> ids;
      for (int i = 0; i < count; ++i) {
        Lane l;
        l.id = static_cast<LaneId>(t_.lanes_.size());
        l.road = r.id;
        l.index = i;
        l.width = ed.lane_width;
        l.speed_limit = ed.speed_limit;
        const double d = (i + 0.5) * ed.lane_width;
        l.centre = fwd ? r.centre.offset(-d) : r.centre.offset(d).reversed();
        const bool two_way = ed.forward > 0 && ed.backward > 0;
        l.left_marking =
            i == 0 ? (two_way ? Marking::DoubleSolid : Marking::Solid) : Marking::Dashed;
        l.right_marking = i == count - 1 ? Marking::Solid : Marking::Dashed;
        ids.push_back(l.id);
        t_.lanes_.push_back(std::move(l));
      }
      for (int i = 0; i < count; ++i) {
        if (i > 0) t_.lanes_[ids[i]].left = ids[i - 1];
        if (i + 1 < count) t_.lanes_[ids[i]].right = ids[i + 1];
      }
      const auto& change = fwd ? ed.change_forward : ed.change_backward;
      for (size_t i = 0; i + 1 < ids.size() && i < change.size(); ++i) {
        Lane& inner = t_.lanes_[ids[i]];
        Lane& outer = t_.lanes_[ids[i + 1]];
        outer.may_change_left = change[i] & 1;
        inner.may_change_right = change[i] & 2;
        if (change[i] == 0) inner.right_marking = outer.left_marking = Marking::Solid;
      }
      return ids;
    };
    r.forward = addLanes(ed.forward, true);
    r.backward = addLanes(ed.backward, false);
    t_.roads_.push_back(std::move(r));
  }
}

Turn TownBuilder::classify(double theta) {
  if (std::abs(theta) < 35.0 * kPi / 180) return Turn::Straight;
  return theta > 0 ? Turn::Left : Turn::Right;
}

void TownBuilder::link(LaneId from, LaneId to, JunctionId j, Turn turn) {
  const Lane& a = t_.lanes_[from];
  const Lane& b = t_.lanes_[to];
  Lane c;
  c.id = static_cast<LaneId>(t_.lanes_.size());
  c.junction = j;
  c.width = std::min(a.width, b.width);
  c.speed_limit = std::min(a.speed_limit, b.speed_limit);
  if (turn != Turn::Straight) c.speed_limit = std::min(c.speed_limit, 8.3);
  c.turn = turn;
  c.centre = Polyline::transition(a.centre.poseAt(a.length()), b.centre.poseAt(0));
  c.predecessors = {from};
  c.successors = {to};
  t_.lanes_[from].successors.push_back(c.id);
  t_.lanes_[to].predecessors.push_back(c.id);
  t_.junctions_[j].connectors.push_back(c.id);
  t_.lanes_.push_back(std::move(c));
}

bool TownBuilder::allowed(size_t n, const Arm& in, const Arm& out) const {
  const auto& m = g_.nodes[n].movements;
  return m.empty() || std::find(m.begin(), m.end(), std::make_pair(in.edge, out.edge)) != m.end();
}

void TownBuilder::makeJunctions() {
  auto inc = incidence();
  arms_.assign(g_.nodes.size(), {});
  for (size_t n = 0; n < g_.nodes.size(); ++n) {
    Junction j;
    j.id = static_cast<JunctionId>(t_.junctions_.size());
    j.centre = g_.nodes[n].p;
    j.roundabout = ring_node_[n];
    j.bend = inc[n].size() == 2 && !j.roundabout;
    t_.junctions_.push_back(j);
    std::vector<Vec2> corners;
    for (auto [e, starts] : inc[n]) {
      const Road& r = t_.roads_[e];
      const auto& ed = g_.edges[e];
      Arm a;
      a.edge = e;
      a.road = r.id;
      a.starts = starts;
      a.end = starts ? r.centre.points().front() : r.centre.points().back();
      a.heading =
          starts ? r.centre.headingAt(0) : wrapAngle(r.centre.headingAt(r.centre.length()) + kPi);
      const double hl = r.halfWidthLeft(), hr = r.halfWidthRight();
      a.half_out_left = starts ? hl : hr;
      a.half_out_right = starts ? hr : hl;
      a.sw_out_left = starts ? ed.sidewalk_left : ed.sidewalk_right;
      a.sw_out_right = starts ? ed.sidewalk_right : ed.sidewalk_left;
      a.sidewalk_width = ed.sidewalk_width;
      a.in = starts ? r.backward : r.forward;
      a.out = starts ? r.forward : r.backward;
      corners.push_back(a.end + leftNormal(a.heading) * a.half_out_left);
      corners.push_back(a.end - leftNormal(a.heading) * a.half_out_right);
      t_.junctions_[j.id].roads.push_back(r.id);
      arms_[n].push_back(std::move(a));
    }
    std::sort(arms_[n].begin(), arms_[n].end(),
              [](const Arm& x, const Arm& y) { return x.heading < y.heading; });
    t_.junctions_[j.id].area = convexHull(corners);
    // Connectors: every movement except U-turns.
    for (const Arm& ai : arms_[n]) {
      if (ai.in.empty()) continue;
      const double h_in = wrapAngle(ai.heading + kPi);
      for (const Arm& ao : arms_[n]) {
        if (&ao == &ai || ao.out.empty() || !allowed(n, ai, ao)) continue;
        const Turn turn = classify(wrapAngle(ao.heading - h_in));
        const int ni = static_cast<int>(ai.in.size()), no = static_cast<int>(ao.out.size());
        bool given = false;
        for (const auto& m : g_.nodes[n].lane_movements)
          if (m[0] == ai.edge && m[2] == ao.edge && m[1] < ni && m[3] < no) {
            link(ai.in[m[1]], ao.out[m[3]], j.id, turn);
            given = true;
          }
        if (given) continue;
        if (turn == Turn::Straight) {
          for (int i = 0; i < std::max(ni, no); ++i)
            link(ai.in[std::min(i, ni - 1)], ao.out[std::min(i, no - 1)], j.id, turn);
        } else if (turn == Turn::Left) {
          link(ai.in[0], ao.out[0], j.id, turn);
        } else {
          link(ai.in[ni - 1], ao.out[no - 1], j.id, turn);
        }
      }
      // Lanes with no movement yet (middle lanes where there is no straight on,
      // as at T-junction stems and bends) turn in parallel with their neighbours:
      // inner half to the leftmost movement, outer half to the rightmost.
      const Arm* leftmost = nullptr;
      const Arm* rightmost = nullptr;
      double lo = 1e9, hi = -1e9;
      for (const Arm& ao : arms_[n]) {
        if (&ao == &ai || ao.out.empty() || !allowed(n, ai, ao)) continue;
        const double th = wrapAngle(ao.heading - h_in);
        if (th > hi) hi = th, leftmost = &ao;
        if (th < lo) lo = th, rightmost = &ao;
      }
      const int ni = static_cast<int>(ai.in.size());
      for (int i = 0; i < ni; ++i) {
        if (!t_.lanes_[ai.in[i]].successors.empty() || !leftmost ||
            !g_.nodes[n].lane_movements.empty())
          continue;
        const bool inner = 2 * i < ni;
        const Arm& ao = inner ? *leftmost : *rightmost;
        const int no = static_cast<int>(ao.out.size());
        const int k = inner ? std::min(i, no - 1) : std::max(0, no - (ni - i));
        link(ai.in[i], ao.out[k], j.id, classify(wrapAngle(ao.heading - h_in)));
      }
    }
    makeControl(n);
  }
}

void TownBuilder::farSide(const Junction& j, const std::vector<Arm>& arms, const Arm& in,
                          TrafficLightHead& head) {
  const double travel = wrapAngle(in.heading + kPi);
  for (const Arm& ao : arms) {
    if (&ao == &in || ao.out.empty() || classify(wrapAngle(ao.heading - travel)) != Turn::Straight)
      continue;
    const Lane& outer = t_.lanes_[ao.out.back()];
    const double s = std::min(5.0, outer.length());
    head.far_p =
        outer.centre.pointAt(s) - leftNormal(outer.centre.headingAt(s)) * (outer.width / 2 + 0.8);
    head.has_far = true;
    return;
  }
  const Vec2 mid = (head.stop_line_a + head.stop_line_b) * 0.5;
  const Vec2 dir = unitFromHeading(wrapAngle(head.yaw + kPi));
  bool inside = false;
  for (double d = 0; d < 80; d += 0.25) {
    const bool now = pointInPolygon(j.area, mid + dir * d);
    if (inside && !now) {
      head.far_p = mid + dir * (d + 1.0);
      head.has_far = true;
      return;
    }
    inside = inside || now;
  }
}

void TownBuilder::makeControl(size_t n) {
  Junction& j = t_.junctions_[n];
  auto& arms = arms_[n];
  if (j.bend || j.roundabout || arms.size() < 3) return;
  using Control = RoadGraph::Node::Control;
  const Control control = g_.nodes[n].control;
  const bool signal = control == Control::Signals ||
                      (control == Control::Generated && uni(0, 1) < g_.nodes[n].signal_probability);
  // Stop lines and crosswalks on every incoming arm.
  auto stopLine = [&](const Arm& a, Vec2& p0, Vec2& p1, Vec2& pole, double& yaw) {
    const Lane& inner = t_.lanes_[a.in.front()];
    const Lane& outer = t_.lanes_[a.in.back()];
    const double s_in = inner.length() - 5.0, s_out = outer.length() - 5.0;
    const double h = inner.centre.headingAt(s_in);
    p0 = inner.centre.pointAt(s_in) + leftNormal(h) * (inner.width / 2);
    p1 = outer.centre.pointAt(s_out) - leftNormal(h) * (outer.width / 2);
    pole = p1 - leftNormal(h) * 0.8;
    yaw = wrapAngle(h + kPi);
  };
  auto addStopSign = [&](const Arm& a) {
    StopSign s;
    s.junction = j.id;
    s.road = a.road;
    stopLine(a, s.stop_line_a, s.stop_line_b, s.p, s.yaw);
    t_.stop_signs_.push_back(s);
    for (LaneId l : a.in) {
      t_.lanes_[l].ends_at = j.id;
      t_.lanes_[l].stop_sign = true;
    }
  };
  auto addCrosswalk = [&](const Road& r, double s0, double s1) {
    Crosswalk cw;
    cw.junction = j.id;
    cw.road = r.id;
    cw.area = bandPolygon(r.centre.sub(s0, s1), r.halfWidthLeft(), -r.halfWidthRight());
    const double sm = (s0 + s1) / 2;
    const Vec2 c = r.centre.pointAt(sm);
    const Vec2 nl = leftNormal(r.centre.headingAt(sm));
    cw.a = c + nl * r.halfWidthLeft();
    cw.b = c - nl * r.halfWidthRight();
    t_.crosswalks_.push_back(cw);
  };
  for (const Arm& a : arms) {
    const Road& r = t_.roads_[a.road];
    const double L = r.centre.length();
    if (g_.crosswalks_given) {  // the map's, on the half of the road at this end
      for (const auto& [s0, s1] : g_.edges[a.edge].crosswalks)
        if (a.starts == (s0 + s1 < L)) addCrosswalk(r, s0, s1);
      continue;
    }
    if (L < 16) continue;
    const double s0 = a.starts ? 0.5 : L - 4.0;
    addCrosswalk(r, s0, s0 + 3.5);
  }
  if (signal) {
    // The graph's groups first (an imported map's controllers); then arms
    // roughly opposite each other share a green.
    std::vector<int> group_of(arms.size(), kNone);
    const auto& given = g_.nodes[n].signal_groups;
    std::vector<int> remap(given.size(), kNone);
    for (size_t a = 0; a < arms.size(); ++a)
      for (size_t gi = 0; gi < given.size() && group_of[a] == kNone; ++gi)
        if (std::find(given[gi].begin(), given[gi].end(),
                      std::make_pair(arms[a].edge, arms[a].starts)) != given[gi].end()) {
          if (remap[gi] == kNone) {
            remap[gi] = static_cast<int>(j.signal_groups.size());
            j.signal_groups.emplace_back();
          }
          group_of[a] = remap[gi];
        }
    for (size_t a = 0; a < arms.size(); ++a) {
      // With groups given, an arm no traffic enters by needs none.
      if (group_of[a] != kNone || (!given.empty() && arms[a].in.empty())) continue;
      group_of[a] = static_cast<int>(j.signal_groups.size());
      j.signal_groups.emplace_back();
      for (size_t b = a + 1; b < arms.size(); ++b)
        if (group_of[b] == kNone &&
            std::abs(wrapAngle(arms[a].heading - arms[b].heading)) > 135.0 * kPi / 180)
          group_of[b] = group_of[a];
    }
    for (size_t a = 0; a < arms.size(); ++a) {
      if (arms[a].in.empty()) continue;
      SignalGroup& g = j.signal_groups[group_of[a]];
      g.roads.push_back(arms[a].road);
      TrafficLightHead head;
      head.junction = j.id;
      head.group = group_of[a];
      head.road = arms[a].road;
      stopLine(arms[a], head.stop_line_a, head.stop_line_b, head.p, head.yaw);
      farSide(j, arms, arms[a], head);
      g.heads.push_back(static_cast<int>(t_.lights_.size()));
      t_.lights_.push_back(head);
      for (LaneId l : arms[a].in) {
        g.lanes.push_back(l);
        t_.lanes_[l].ends_at = j.id;
        t_.lanes_[l].signal_group = group_of[a];
      }
    }
    return;
  }
  if (control == Control::None) return;
  if (control == Control::Stops) {
    for (const Arm& a : arms) {
      const auto& ed = g_.edges[a.edge];
      if (a.in.empty() || !(a.starts ? ed.stop_a : ed.stop_b)) continue;
      addStopSign(a);
    }
    return;
  }
  // Unsignalised: all-way stop, or two-way stop when one road clearly dominates.
  size_t max_lanes = 0, min_lanes = 99;
  for (const Arm& a : arms) {
    max_lanes = std::max(max_lanes, a.in.size() + a.out.size());
    min_lanes = std::min(min_lanes, a.in.size() + a.out.size());
  }
  for (const Arm& a : arms) {
    if (a.in.empty()) continue;
    if (max_lanes > min_lanes && a.in.size() + a.out.size() == max_lanes) continue;  // major road
    addStopSign(a);
  }
}

void TownBuilder::makeSidewalks() {
  for (const Road& r : t_.roads_) {
    const auto& ed = g_.edges[r.id];
    for (int side : {+1, -1}) {
      if ((side > 0 && !ed.sidewalk_left) || (side < 0 && !ed.sidewalk_right)) continue;
      const double hw = side > 0 ? r.halfWidthLeft() : r.halfWidthRight();
      Sidewalk s;
      s.road = r.id;
      s.side = side;
      const double d0 = side * hw, d1 = side * (hw + r.sidewalk_width);
      s.area = bandPolygon(r.centre, std::max(d0, d1), std::min(d0, d1));
      s.path = r.centre.offset(side * (hw + r.sidewalk_width / 2));
      t_.sidewalks_.push_back(std::move(s));
    }
  }
  // Corners: between consecutive arms (counter-clockwise), a's outward-left to b's outward-right.
  for (size_t n = 0; n < arms_.size(); ++n) {
    const auto& arms = arms_[n];
    if (arms.size() < 2) continue;
    for (size_t i = 0; i < arms.size(); ++i) {
      const Arm& a = arms[i];
      const Arm& b = arms[(i + 1) % arms.size()];
      if (!a.sw_out_left || !b.sw_out_right) continue;
      const Vec2 na = leftNormal(a.heading), nb = leftNormal(b.heading);
      SidewalkCorner c;
      c.junction = static_cast<JunctionId>(n);
      const Vec2 ea = a.end + na * a.half_out_left, eb = b.end - nb * b.half_out_right;
      double gap = b.heading - a.heading;
      if (gap <= 0) gap += 2 * kPi;
      if (gap < kPi - 0.02) {
        c.area = {ea, a.end + na * (a.half_out_left + a.sidewalk_width),
                  b.end - nb * (b.half_out_right + b.sidewalk_width), eb};
      } else {
        // Outer corner: the road edge runs in along a and out along b with the
        // road on its left; a chamfer here would cut across the outer lanes.
        c.kerb = Polyline::transition({ea, wrapAngle(a.heading + kPi)}, {eb, b.heading});
        c.area = bandPolygon(c.kerb, 0.0, -std::min(a.sidewalk_width, b.sidewalk_width));
      }
      if (std::abs(polygonArea(c.area)) > 0.5) t_.corners_.push_back(std::move(c));
    }
  }
}

Town buildTown(RoadGraph graph, const StyleParams& params, const std::string& name,
               const std::string& style, uint64_t seed) {
  TownBuilder b(std::move(graph), params, seed ^ 0x9e3779b97f4a7c15ULL);
  return b.build(name, style, seed);
}

}  // namespace dt
