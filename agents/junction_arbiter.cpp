#include "agents/junction_arbiter.h"

#include <algorithm>
#include <cmath>

#include "world/town_cache.h"

namespace dt {

namespace {

// Closest approach of two centre lines (sampled both ways, so symmetric).
double polylineGap(const Polyline& a, const Polyline& b) {
  double best = 1e18;
  for (double s = 0; s <= a.length(); s += 0.5)
    best = std::min(best, b.project(a.pointAt(s)).distance);
  for (double s = 0; s <= b.length(); s += 0.5)
    best = std::min(best, a.project(b.pointAt(s)).distance);
  return best;
}

using Conflicts = std::map<LaneId, std::vector<LaneId>>;

Conflicts findConflicts(const Town& town) {
  Conflicts conflicts;
  for (const Junction& j : town.junctions())
    for (LaneId a : j.connectors)
      for (LaneId b : j.connectors) {
        if (a == b) continue;
        const Lane &la = town.lane(a), &lb = town.lane(b);
        const bool same_entry = !la.predecessors.empty() && !lb.predecessors.empty() &&
                                la.predecessors.front() == lb.predecessors.front();
        // Turns that end side by side (a left and a right into neighbouring
        // lanes) swing into each other too.
        const bool side_by_side = la.turn != lb.turn && !la.successors.empty() &&
                                  !lb.successors.empty() &&
                                  (town.lane(la.successors.front()).left == lb.successors.front() ||
                                   town.lane(la.successors.front()).right == lb.successors.front());
        if (!same_entry && (side_by_side || polylineGap(la.centre, lb.centre) < 3.0))
          conflicts[a].push_back(b);
      }
  return conflicts;
}

}  // namespace

// The conflicts are the Town's alone: found once per Town (they are most of
// the cost of setting up an episode's traffic, and of a fork's) and shared
// while an arbiter of it lives.
JunctionArbiter::JunctionArbiter(const Town& town)
    : town_(town), conflicts_(sharedForTown<const Conflicts>(town, [&] {
        return std::make_shared<const Conflicts>(findConflicts(town));
      })) {}

bool JunctionArbiter::conflicts(LaneId a, LaneId b) const {
  auto it = conflicts_->find(a);
  return it != conflicts_->end() &&
         std::find(it->second.begin(), it->second.end(), b) != it->second.end();
}

bool JunctionArbiter::request(const World& world, int vehicle, LaneId connector) {
  auto mine = claims_.find(vehicle);
  if (mine != claims_.end() && mine->second == connector) return true;
  auto it = conflicts_->find(connector);
  const std::vector<LaneId> none;
  const std::vector<LaneId>& against = it == conflicts_->end() ? none : it->second;
  for (const auto& [other, lane] : claims_)
    if (other != vehicle && std::find(against.begin(), against.end(), lane) != against.end())
      return false;
  // Vehicles that hold no grant count where they are: on a conflicting connector.
  const Junction& j = town_.junction(town_.lane(connector).junction);
  for (const ActorState& a : world.snapshot().actors) {
    if (a.kind != ActorKind::Vehicle || a.id == vehicle || claims_.count(a.id)) continue;
    const Vec2 q(a.position[0], a.position[1]);
    if ((q - j.centre).norm() > 40.0) continue;
    for (LaneId l : against)
      if (town_.lane(l).centre.project(q).distance < 1.8) return false;
  }
  claims_[vehicle] = connector;
  return true;
}

void JunctionArbiter::release(int vehicle) { claims_.erase(vehicle); }

}  // namespace dt
