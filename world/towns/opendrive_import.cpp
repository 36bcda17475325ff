// OpenDRIVE map -> RoadGraph -> Town. The file's roads outside junctions
// become the graph's edges (their lane-0 border as the centre line, their
// driving lanes, widths, sidewalks and speed), its junctions, road-to-road
// links and dead ends the nodes; the junctions' connections say which
// movements exist and the signals which control applies. The builder then
// makes the connector lanes, stop lines, crosswalks and scenery as for our
// own styles.
#include "world/towns/opendrive_import.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "world/towns/opendrive_import_impl.h"
#include "world/util/input_error.h"

namespace dt::odr::detail {

Town Importer::build() {
  for (const Road& r : m_.roads) {
    if (roads_.count(r.id)) throw InputError(at(r.line, "road") + "duplicate road id " + r.id);
    roads_[r.id] = &r;
  }
  for (const Junction& j : m_.junctions) junctions_[j.id] = &j;
  for (const Road& r : m_.roads) checkLinks(r);
  for (const Road& r : m_.roads)
    if (!r.inJunction()) makePieces(r);
  if (pieces_.empty())
    throw InputError(m_.path + ": every road lies inside a junction; there is no road to drive");
  makeEdges();
  makeScenery();
  makeMovements();
  makeControl();
  markRings();
  if (!elevated_.empty())
    warn(std::to_string(elevated_.size()) + " road(s) have elevation or superelevation (" +
         list(elevated_) + "); the world is planar, so they are flattened");
  for (const auto& [type, n] : dropped_)
    warn(std::to_string(n) + " lane(s) of type '" + type +
         "' are not modelled (the sidewalk, if any, moves in to the driving lanes)");
  for (const auto& [type, n] : unmodelled_objects_)
    warn(std::to_string(n) + " object(s) of type '" + type +
         "' are not modelled (dreamtown places buildings, trees, street lamps and poles)");
  if (yields_ > 0) warn(std::to_string(yields_) + " yield sign(s): read as right of way (no stop)");
  StyleParams p;
  p.min_road_length = 0.5;
  p.spawns_in_largest_part = true;
  size_t given_crosswalks = 0;
  for (const auto& e : g_.edges) given_crosswalks += e.crosswalks.size();
  Town town;
  try {
    town = dt::buildTown(std::move(g_), p, m_.name, "opendrive", 0);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(m_.path + ": cannot build a town from this network: " + e.what());
  }
  connectivity(town);
  if (given_crosswalks > town.crosswalks().size())
    warn(std::to_string(given_crosswalks - town.crosswalks().size()) +
         " crosswalk(s) not built: dreamtown's crosswalks belong to junctions of three or more "
         "arms (not bends, dead ends or roundabout rings)");
  return town;
}

std::string Importer::at(int line, const char* element) const {
  return m_.path + ":" + std::to_string(line) + ": <" + element + ">: ";
}

void Importer::warn(const std::string& w) {
  if (warnings_) warnings_->push_back(w);
}

std::string Importer::list(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size() && i < 8; ++i) s += (i ? ", " : "") + v[i];
  if (v.size() > 8) s += ", ...";
  return s;
}

void Importer::checkLinks(const Road& r) {
  for (const auto* l : {&r.predecessor, &r.successor}) {
    if (!*l) continue;
    const bool ok =
        (*l)->type == "road" ? roads_.count((*l)->id) > 0 : junctions_.count((*l)->id) > 0;
    if (!ok)
      throw InputError(at(r.line, "road") + "road " + r.id + "'s " +
                       (l == &r.predecessor ? "predecessor" : "successor") + " names " +
                       (*l)->type + " '" + (*l)->id + "', which the file does not have");
  }
  if (r.inJunction() && !junctions_.count(r.junction))
    throw InputError(at(r.line, "road") + "road " + r.id + " lies in junction '" + r.junction +
                     "', which the file does not have");
}

SideLanes Importer::side(const std::vector<Lane>& lanes, const Road& r) {
  SideLanes out;
  bool beyond = false;  // past the first lane that is not a driving lane
  for (const Lane& l : lanes) {
    if (l.type == "driving") {
      if (beyond)
        throw InputError(at(l.line, "lane") + "road " + r.id + ": driving lane " +
                         std::to_string(l.id) +
                         " lies beyond a lane that is not a driving lane; dreamtown roads "
                         "carry their driving lanes next to the centre line");
      ++out.driving;
      continue;
    }
    beyond = true;
    if (l.type == "sidewalk" && !out.sidewalk)
      out.sidewalk = &l;
    else if (l.type != "none")
      out.dropped.push_back(l.type);
  }
  return out;
}

void Importer::makePieces(const Road& r) {
  if (r.elevated) elevated_.push_back(r.id);
  for (size_t i = 0; i < r.sections.size(); ++i) {
    const LaneSection& sec = r.sections[i];
    const double end = i + 1 < r.sections.size() ? r.sections[i + 1].s : r.length;
    const SideLanes left = side(sec.left, r), right = side(sec.right, r);
    for (const auto& t : left.dropped) ++dropped_[t];
    for (const auto& t : right.dropped) ++dropped_[t];
    if (left.driving + right.driving == 0)
      throw InputError(at(sec.line, "laneSection") + "road " + r.id +
                       " has no driving lane at s = " + std::to_string(sec.s));
    auto& mine = pieces_of_[r.id];
    if (!mine.empty() && pieces_[mine.back()].forward == right.driving &&
        pieces_[mine.back()].backward == left.driving) {
      pieces_[mine.back()].s1 = end;
      pieces_[mine.back()].sections.push_back(&sec);
      continue;
    }
    Piece p;
    p.road = &r;
    p.s0 = sec.s;
    p.s1 = end;
    p.forward = right.driving;
    p.backward = left.driving;
    p.sections.push_back(&sec);
    p.sidewalk_left = left.sidewalk;
    p.sidewalk_right = right.sidewalk;
    mine.push_back(pieces_.size());
    pieces_.push_back(p);
  }
}

int Importer::nodeFor(const Road& r, bool start, const Vec2& p) {
  const auto& link = start ? r.predecessor : r.successor;
  std::string key = "R:" + r.id + (start ? ":start" : ":end");
  if (link && link->type == "junction") {
    key = "J:" + link->id;
  } else if (link && link->type == "road") {
    const Road& t = *roads_.at(link->id);
    if (t.inJunction())
      key = "J:" + t.junction;
    else
      key = std::min(key, "R:" + t.id + ":" + link->contact);
  }
  return node(key, p);
}

int Importer::node(const std::string& key, const Vec2& p) {
  auto it = node_of_.find(key);
  int n;
  if (it == node_of_.end()) {
    n = static_cast<int>(g_.nodes.size());
    node_of_[key] = n;
    g_.nodes.emplace_back();
    g_.nodes.back().control = RoadGraph::Node::Control::None;
    node_sum_.push_back({0, 0});
    node_count_.push_back(0);
  } else {
    n = it->second;
  }
  node_sum_[n] += p;
  ++node_count_[n];
  return n;
}

RefPoint Importer::interpolate(const std::vector<RefPoint>& ref, double s) {
  if (s <= ref.front().s) return ref.front();
  if (s >= ref.back().s) return ref.back();
  auto it = std::lower_bound(ref.begin(), ref.end(), s,
                             [](const RefPoint& a, double x) { return a.s < x; });
  const RefPoint& b = *it;
  const RefPoint& a = *(it - 1);
  const double f = b.s > a.s ? (s - a.s) / (b.s - a.s) : 0.0;
  return {s, a.p + (b.p - a.p) * f, wrapAngle(a.hdg + wrapAngle(b.hdg - a.hdg) * f)};
}

double Importer::laneWidth(const Piece& pc) {
  double lo = 1e9, hi = 0, sum = 0;
  int n = 0;
  for (const LaneSection* sec : pc.sections) {
    const size_t i = static_cast<size_t>(sec - pc.road->sections.data());
    const double end =
        i + 1 < pc.road->sections.size() ? pc.road->sections[i + 1].s : pc.road->length;
    for (const auto* lanes : {&sec->left, &sec->right})
      for (const Lane& l : *lanes) {
        if (l.type != "driving") continue;
        for (int k = 0; k <= 8; ++k) {
          const double w = l.widthAt((end - sec->s) * k / 8);
          lo = std::min(lo, w), hi = std::max(hi, w), sum += w, ++n;
        }
      }
  }
  const double mean = sum / std::max(1, n);
  if (hi - lo > std::max(0.25, 0.08 * mean))
    throw InputError(at(pc.sections.front()->line, "laneSection") + "road " + pc.road->id +
                     ": driving lane widths run from " + std::to_string(lo) + " to " +
                     std::to_string(hi) +
                     " m; dreamtown roads carry one lane width (within 8 %), so this road "
                     "is not supported");
  if (mean > 20)
    throw InputError(at(pc.sections.front()->line, "laneSection") + "road " + pc.road->id +
                     ": driving lanes " + std::to_string(mean) + " m wide are not supported");
  if (mean < 1.5)
    throw InputError(at(pc.sections.front()->line, "laneSection") + "road " + pc.road->id +
                     ": driving lanes " + std::to_string(mean) + " m wide are too narrow");
  return mean;
}

std::vector<unsigned char> Importer::changes(const std::vector<Lane>& lanes, int driving,
                                             bool right_side) {
  std::vector<unsigned char> out;
  for (int i = 0; i + 1 < driving; ++i) {
    const Lane& l = lanes[static_cast<size_t>(i)];
    const std::string& c = l.lane_change;
    unsigned char bits = 3;
    if (c == "none")
      bits = 0;
    else if (c == "increase")
      bits = right_side ? 1 : 2;
    else if (c == "decrease")
      bits = right_side ? 2 : 1;
    else if (c.empty() && (l.mark_type == "solid" || l.mark_type == "solid solid"))
      bits = 0;
    out.push_back(bits);
  }
  return out;
}

void Importer::makeEdges() {
  for (const Road& r : m_.roads) {
    if (r.inJunction()) continue;
    const std::vector<RefPoint> ref = sampleReference(r, 1.0);
    // The plan view must be continuous and as long as the road says.
    double plan_length = 0;
    for (size_t i = 0; i < r.plan.size(); ++i) {
      plan_length += r.plan[i].length;
      if (i == 0) continue;
      const auto prev = sampleGeometry(r.plan[i - 1], 10.0);
      const double gap = (prev.back().p - Vec2{r.plan[i].x, r.plan[i].y}).norm();
      if (gap > 0.5)
        throw InputError(m_.path + ":" + std::to_string(r.plan[i].line) + ": <geometry>: road " +
                         r.id + ": starts " + std::to_string(gap) +
                         " m from where the geometry before it ends");
    }
    if (std::abs(plan_length - r.length) > 0.01 * r.length + 0.1)
      throw InputError(at(r.line, "road") + "road " + r.id + " is " + std::to_string(r.length) +
                       " m long but its geometry adds up to " + std::to_string(plan_length) + " m");
    const auto& mine = pieces_of_.at(r.id);
    int prev_node = -1;
    for (size_t k = 0; k < mine.size(); ++k) {
      Piece& pc = pieces_[mine[k]];
      std::vector<Vec2> pts;
      auto centreAt = [&](const RefPoint& q) -> Vec2 {
        return q.p + leftNormal(q.hdg) * evalCubics(r.lane_offset, q.s);
      };
      pts.push_back(centreAt(interpolate(ref, pc.s0)));
      for (const RefPoint& q : ref)
        if (q.s > pc.s0 + 1e-6 && q.s < pc.s1 - 1e-6) pts.push_back(centreAt(q));
      pts.push_back(centreAt(interpolate(ref, pc.s1)));
      for (const Vec2& q : pts)
        if (!std::isfinite(q.x()) || !std::isfinite(q.y()) || q.cwiseAbs().maxCoeff() > 1e6)
          throw InputError(at(r.line, "road") + "road " + r.id +
                           ": its geometry leaves the 1,000 km around the origin (or is not "
                           "finite)");
      RoadGraph::Edge e;
      e.geom = Polyline(pts);
      const double len = e.geom.length();
      if (len < 1.0)
        throw InputError(at(r.line, "road") + "road " + r.id + " is " + std::to_string(len) +
                         " m long (from s = " + std::to_string(pc.s0) + " to " +
                         std::to_string(pc.s1) + "); roads under 1 m are not supported");
      e.forward = pc.forward;
      e.backward = pc.backward;
      e.lane_width = laneWidth(pc);
      e.speed_limit = r.speed_limit > 0 ? r.speed_limit : kDefaultSpeed;
      const LaneSection& first = *pc.sections.front();
      e.change_forward = changes(first.right, pc.forward, true);
      e.change_backward = changes(first.left, pc.backward, false);
      const Lane* sw_left = pc.sidewalk_left;
      const Lane* sw_right = pc.sidewalk_right;
      e.sidewalk_left = sw_left != nullptr;
      e.sidewalk_right = sw_right != nullptr;
      double sw = 0;
      int nsw = 0;
      for (const Lane* l : {sw_left, sw_right})
        if (l) sw += l->widthAt(0), ++nsw;
      if (nsw) e.sidewalk_width = std::clamp(sw / nsw, 1.0, 20.0);
      const double gap = std::min(kLinkGap, len / 4);
      // Start: the road's start or the split from the piece before.
      if (k == 0) {
        e.a = nodeFor(r, true, pts.front());
        const auto& l = r.predecessor;
        const bool at_junction = l && (l->type == "junction" || roads_.at(l->id)->inJunction());
        e.trim_a = l && !at_junction ? gap : 0.0;
      } else {
        e.a = prev_node;
        node_sum_[prev_node] += pts.front();
        ++node_count_[prev_node];
        e.trim_a = gap;
      }
      if (k + 1 == mine.size()) {
        e.b = nodeFor(r, false, pts.back());
        const auto& l = r.successor;
        const bool at_junction = l && (l->type == "junction" || roads_.at(l->id)->inJunction());
        e.trim_b = l && !at_junction ? gap : 0.0;
      } else {
        e.b = node("S:" + r.id + ":" + std::to_string(k), pts.back());
        prev_node = e.b;
        e.trim_b = gap;
      }
      pc.edge = static_cast<int>(g_.edges.size());
      g_.edges.push_back(std::move(e));
    }
  }
  for (size_t n = 0; n < g_.nodes.size(); ++n)
    g_.nodes[n].p = node_sum_[n] / std::max(1, node_count_[n]);
  // The town's ground rasters (0.25 m) bound its size.
  for (const auto& e : g_.edges)
    for (const Vec2& q : e.geom.points()) lo_ = lo_.cwiseMin(q), hi_ = hi_.cwiseMax(q);
  const Vec2 span = hi_ - lo_;
  if (span.maxCoeff() > kMaxSpan)
    throw InputError(m_.path + ": the road network spans " + std::to_string(span.x() / 1000) +
                     " x " + std::to_string(span.y() / 1000) +
                     " km; dreamtown builds towns up to 4 km across");
}

void Importer::makeScenery() {
  for (const Road& r : m_.roads) {
    if (r.objects.empty()) continue;
    for (const Object& o : r.objects) {
      // The pose on the reference line from the one geometry record at s
      // (exact on lines; 0.25 m samples on curves).
      const Geometry* g = &r.plan.front();
      for (const Geometry& x : r.plan)
        if (x.s <= o.s) g = &x;
      RefPoint q = interpolate(sampleGeometry(*g, 0.25), o.s);
      if (o.s > g->s + g->length)  // past the road's end: straight on
        q.p += unitFromHeading(q.hdg) * (o.s - g->s - g->length);
      if (o.type == "crosswalk") {
        crosswalk(r, o);
        continue;
      }
      const Vec2 p = q.p + leftNormal(q.hdg) * o.t;
      const double outside = (p - p.cwiseMax(lo_).cwiseMin(hi_)).norm();
      if (outside > 200)
        throw InputError(at(o.line, "object") + "object '" + o.id + "' lies " +
                         std::to_string(outside) +
                         " m outside the road network; objects within 200 m of it are built");
      const double yaw = wrapAngle(q.hdg + o.hdg);
      auto positive = [&](double v, const char* what) {
        if (!(v > 0))
          throw InputError(at(o.line, "object") + "building '" + o.id + "' needs a positive " +
                           what);
      };
      if (o.type == "building") {
        positive(o.length, "length");
        positive(o.width, "width");
        Building b;
        b.centre = p;
        b.yaw = yaw;
        b.length = o.length;
        b.width = o.width;
        b.height = o.height > 0 ? o.height : 10.0;
        b.footprint = orientedRect(p, yaw, b.length, b.width);
        long colour = static_cast<long>(g_.buildings.size());
        if (o.name.rfind("building ", 0) == 0)
          colour = std::strtol(o.name.c_str() + 9, nullptr, 10);
        b.colour = static_cast<int>(((colour % 8) + 8) % 8);
        g_.buildings.push_back(std::move(b));
      } else if (o.type == "tree" || o.type == "vegetation" || o.type == "streetLamp" ||
                 o.type == "pole") {
        Prop pr;
        pr.kind = o.type == "streetLamp" ? PropKind::StreetLight
                  : o.type == "pole"     ? PropKind::Pole
                                         : PropKind::Tree;
        pr.p = p;
        pr.yaw = yaw;
        const double h = pr.kind == PropKind::Tree ? 6.0 : pr.kind == PropKind::Pole ? 3.0 : 7.5;
        const double rad = pr.kind == PropKind::Tree   ? 0.25
                           : pr.kind == PropKind::Pole ? 0.08
                                                       : 0.12;
        pr.height = o.height > 0 ? o.height : h;
        pr.radius = o.radius > 0 ? o.radius : rad;
        g_.props.push_back(pr);
      } else {
        ++unmodelled_objects_[o.type.empty() ? "(none)" : o.type];
        continue;
      }
      g_.scenery = true;
    }
  }
}

void Importer::crosswalk(const Road& r, const Object& o) {
  if (r.inJunction()) {
    ++unmodelled_objects_["crosswalk (inside a junction)"];
    return;
  }
  const auto [a, b] =
      o.outline_s ? *o.outline_s : std::make_pair(o.s - o.length / 2, o.s + o.length / 2);
  if (!(b > a))
    throw InputError(at(o.line, "object") + "crosswalk '" + o.id +
                     "' needs a length or an outline of cornerRoads");
  for (size_t k : pieces_of_.at(r.id)) {
    const Piece& pc = pieces_[k];
    if (a < pc.s0 - 1e-6 || b > pc.s1 + 1e-6) continue;
    g_.edges[static_cast<size_t>(pc.edge)].crosswalks.push_back({a - pc.s0, b - pc.s0});
    g_.crosswalks_given = true;
    return;
  }
  ++unmodelled_objects_["crosswalk (across lane sections)"];
}

}  // namespace dt::odr::detail

namespace dt::odr {

Town buildTown(const Map& m, std::vector<std::string>* warnings) {
  return detail::Importer(m, warnings).build();
}

Town importOpenDrive(const std::string& path) {
  const Map m = parseOpenDrive(path);
  std::vector<std::string> warnings;
  Town t = buildTown(m, &warnings);
  for (const auto& w : warnings) spdlog::warn("{}: {}", path, w);
  return t;
}

}  // namespace dt::odr
