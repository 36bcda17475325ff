// Junction right of way shared by every driver of an episode: the expert's
// route follower asks it before entering a junction, the traffic shares one.
#pragma once

#include <map>
#include <memory>
#include <vector>

#include "world/town.h"
#include "world/world.h"

namespace dt {

// Junction right of way, first come first served: a vehicle about to enter a
// junction asks for its connector lane and may go when no other vehicle holds
// a conflicting connector of that junction, either by an earlier grant or by
// being on it (drivers that do not ask, such as a learned agent, count by
// where they are). Connectors conflict when they leave from different lanes
// (queues on one lane are the speed plan's business) and their centre lines
// come within 3 m of each other, or they are different turns ending in
// neighbouring lanes. Drivers release a grant once through.
class JunctionArbiter {
 public:
  explicit JunctionArbiter(const Town& town);
  bool request(const World& world, int vehicle, LaneId connector);
  void release(int vehicle);
  bool holds(int vehicle) const { return claims_.count(vehicle) > 0; }
  bool conflicts(LaneId a, LaneId b) const;
  size_t claims() const { return claims_.size(); }
  template <class A>
  void state(A& a) {
    a(claims_);
  }

 private:
  const Town& town_;
  std::shared_ptr<const std::map<LaneId, std::vector<LaneId>>> conflicts_;  // the Town's, shared
  std::map<int, LaneId> claims_;  // vehicle -> connector (ordered: deterministic)
};

}  // namespace dt
