// The OpenDRIVE import, its junctions: which movements each connection allows
// (down to the lane links), the signal groups and stop signs of its control,
// roundabout rings, and the check that the built lanes are connected.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>

#include "world/towns/opendrive_import.h"
#include "world/towns/opendrive_import_impl.h"
#include "world/util/input_error.h"

namespace dt::odr::detail {

std::optional<std::pair<int, bool>> Importer::armOf(const std::string& id,
                                                    const std::string& j) const {
  const Road& r = *roads_.at(id);
  if (r.inJunction()) return std::nullopt;
  auto touches = [&](const std::optional<Link>& l) {
    if (!l) return false;
    if (l->type == "junction") return l->id == j;
    const Road& t = *roads_.at(l->id);
    return t.inJunction() && t.junction == j;
  };
  const auto& mine = pieces_of_.at(id);
  if (touches(r.successor)) return std::make_pair(pieces_[mine.back()].edge, false);
  if (touches(r.predecessor)) return std::make_pair(pieces_[mine.front()].edge, true);
  return std::nullopt;
}

void Importer::makeMovements() {
  std::map<int, std::set<std::pair<int, int>>> incomplete;  // by node: movements
  for (const Junction& j : m_.junctions) {
    auto it = node_of_.find("J:" + j.id);
    if (it == node_of_.end()) continue;
    auto& moves = g_.nodes[it->second].movements;
    for (const Connection& c : j.connections) {
      if (!roads_.count(c.incoming))
        throw InputError(at(c.line, "connection") + "incomingRoad '" + c.incoming +
                         "' is not a road of the file");
      if (!roads_.count(c.connecting))
        throw InputError(at(c.line, "connection") + "connectingRoad '" + c.connecting +
                         "' is not a road of the file");
      const Road& cr = *roads_.at(c.connecting);
      const auto& out_link = c.contact == "start" ? cr.successor : cr.predecessor;
      if (!out_link || out_link->type != "road") continue;
      const auto in = armOf(c.incoming, j.id), out = armOf(out_link->id, j.id);
      if (!in || !out) continue;
      const auto mv = std::make_pair(in->first, out->first);
      if (std::find(moves.begin(), moves.end(), mv) == moves.end()) moves.push_back(mv);
      laneLinks(c, cr, *in, *out, g_.nodes[it->second], incomplete[it->second]);
    }
  }
  // A movement whose lane links are not all given is the builder's to lay out.
  for (const auto& node_bad : incomplete) {
    const std::set<std::pair<int, int>>& bad = node_bad.second;
    auto& lm = g_.nodes[static_cast<size_t>(node_bad.first)].lane_movements;
    lm.erase(std::remove_if(lm.begin(), lm.end(),
                            [&](const std::array<int, 4>& m) {
                              return bad.count({m[0], m[2]}) > 0;
                            }),
             lm.end());
  }
}

void Importer::laneLinks(const Connection& c, const Road& cr, std::pair<int, bool> in,
                         std::pair<int, bool> out, RoadGraph::Node& node,
                         std::set<std::pair<int, int>>& incomplete) {
  const auto& ein = g_.edges[static_cast<size_t>(in.first)];
  const auto& eout = g_.edges[static_cast<size_t>(out.first)];
  // Traffic into the junction: left lanes (ids > 0) at a road's start,
  // right lanes (< 0) at its end; out of it the reverse.
  const int in_sign = in.second ? 1 : -1, out_sign = out.second ? -1 : 1;
  const int in_count = in.second ? ein.backward : ein.forward;
  const int out_count = out.second ? eout.forward : eout.backward;
  const LaneSection& sec = c.contact == "start" ? cr.sections.front() : cr.sections.back();
  bool any = false;
  for (const auto& [from, to] : c.lane_links) {
    if (from * in_sign <= 0 || std::abs(from) > in_count) continue;
    const Lane* cl = nullptr;
    for (const auto* side : {&sec.left, &sec.right})
      for (const Lane& l : *side)
        if (l.id == to) cl = &l;
    const std::optional<int> far = !cl                    ? std::nullopt
                                   : c.contact == "start" ? cl->successor
                                                          : cl->predecessor;
    if (!far) {
      incomplete.insert({in.first, out.first});
      return;
    }
    if (*far * out_sign <= 0 || std::abs(*far) > out_count) continue;
    node.lane_movements.push_back({in.first, std::abs(from) - 1, out.first, std::abs(*far) - 1});
    any = true;
  }
  if (!any) incomplete.insert({in.first, out.first});
}

void Importer::connectivity(const Town& town) {
  const std::vector<char> part = largestStronglyConnected(town.lanes());
  const size_t n = part.size(), in = static_cast<size_t>(std::count(part.begin(), part.end(), 1));
  if (in == n) return;
  std::vector<std::string> roads;
  for (const Piece& pc : pieces_) {
    const dt::Road& r = town.road(pc.edge);
    bool out = false;
    for (const auto* ids : {&r.forward, &r.backward})
      for (LaneId l : *ids) out = out || !part[static_cast<size_t>(l)];
    if (out && (roads.empty() || roads.back() != pc.road->id)) roads.push_back(pc.road->id);
  }
  if (2 * in >= n)
    warn("the driving network is not strongly connected: " + std::to_string(n - in) + " of " +
         std::to_string(n) + " lanes (on roads " + list(roads) +
         ") lie outside its largest strongly connected part; no route or traffic car starts "
         "or ends on them");
  else
    warn(
        "the driving network is not strongly connected (dead ends?): its largest strongly "
        "connected part holds " +
        std::to_string(in) + " of " + std::to_string(n) +
        " lanes, so all are kept; routes are drawn between spawn points that connect, and "
        "traffic stands where its lane ends (roads " +
        list(roads) + ")");
}

void Importer::markRings() {
  for (const Junction& j : m_.junctions) {
    auto it = node_of_.find("J:" + j.id);
    if (it != node_of_.end() && j.roundabout) g_.nodes[it->second].ring = true;
  }
  std::vector<int> parent(g_.nodes.size());
  for (size_t n = 0; n < parent.size(); ++n) parent[n] = static_cast<int>(n);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& e : g_.edges)
    if (g_.nodes[e.a].ring && g_.nodes[e.b].ring) parent[find(e.a)] = find(e.b);
  for (size_t n = 0; n < g_.nodes.size(); ++n)
    if (g_.nodes[n].ring && find(static_cast<int>(n)) == static_cast<int>(n)) ++g_.rings;
}

void Importer::makeControl() {
  std::set<std::string> controlled;  // junctions with a controller
  for (const Junction& j : m_.junctions)
    if (!j.controllers.empty()) controlled.insert(j.id);
  for (const Junction& j : m_.junctions) {
    auto it = node_of_.find("J:" + j.id);
    if (it == node_of_.end()) continue;
    RoadGraph::Node& node = g_.nodes[it->second];
    bool lights = controlled.count(j.id) > 0, stops = false;
    for (const Road& r : m_.roads) {
      const auto arm = armOf(r.id, j.id);
      if (!arm) continue;
      for (const Signal& s : r.signals) {
        // "+" applies to traffic along the reference line (it ends at the
        // road's end), "-" to traffic against it (it ends at the start).
        const bool to_end = s.orientation != "-", to_start = s.orientation != "+";
        const bool here = arm->second ? to_start : to_end;
        if (!here) continue;
        if (s.isTrafficLight())
          lights = true;
        else if (s.isStop()) {
          stops = true;
          (arm->second ? g_.edges[arm->first].stop_a : g_.edges[arm->first].stop_b) = true;
        } else if (s.isYield()) {
          ++yields_;
        }
      }
    }
    using C = RoadGraph::Node::Control;
    node.control = lights ? C::Signals : stops ? C::Stops : C::None;
    // Each of the junction's controllers a signal group: the arms its
    // signals face.
    for (const std::string& cid : j.controllers) {
      auto ct = std::find_if(m_.controllers.begin(), m_.controllers.end(),
                             [&](const Controller& c) { return c.id == cid; });
      if (ct == m_.controllers.end())
        throw InputError(at(j.line, "junction") + "junction " + j.id + " names controller '" + cid +
                         "', which the file does not have");
      std::vector<std::pair<int, bool>> group;
      for (const std::string& sid : ct->signals) {
        for (const Road& r : m_.roads) {
          const auto arm = armOf(r.id, j.id);
          if (!arm) continue;
          for (const Signal& s : r.signals) {
            if (s.id != sid) continue;
            const bool here = arm->second ? s.orientation != "+" : s.orientation != "-";
            const auto a = std::make_pair(arm->first, arm->second);
            if (here && std::find(group.begin(), group.end(), a) == group.end()) group.push_back(a);
          }
        }
      }
      if (!group.empty()) node.signal_groups.push_back(std::move(group));
    }
  }
}

}  // namespace dt::odr::detail
