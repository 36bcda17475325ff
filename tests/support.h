// Shared by the test suites: the town most tests drive in, built once per
// test binary, and an agent that holds one control.
#pragma once

#include "agents/agent.h"
#include "world/towns/town_catalog.h"

namespace dt::test {

inline TownPtr harbor() {
  static TownPtr t = makeTown("Harbor");
  return t;
}

// The first lane (not a junction connector) longer than 75 m: room to put a
// car behind a standing one. kNone if the town has none.
inline LaneId longLane(const Town& t) {
  for (const auto& l : t.lanes())
    if (!l.isConnector() && l.length() > 75) return l.id;
  return kNone;
}

// Holds one control forever (a parked car: {0, 1, 0}).
struct Constant : Agent {
  VehicleControl c;
  explicit Constant(VehicleControl v) : c(v) {}
  std::string name() const override { return "constant"; }
  VehicleControl act(const World&, int) override { return c; }
};

}  // namespace dt::test
