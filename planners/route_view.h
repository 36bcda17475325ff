// A route seen as one path: its centre line (from the route's waypoints), the
// speed limit along it, its stop lines, and what stands ahead on it. Shared by
// drivers, monitors and the reward so they agree on where the route is.
#pragma once

#include <algorithm>
#include <optional>
#include <vector>

#include "planners/route.h"
#include "world/world.h"

namespace dt {

class RouteView {
 public:
  RouteView(const Town& town, const Route& route);

  struct StopLine {
    double s;  // along the path
    LaneId lane;
    JunctionId junction;
    int group;  // signal group, kNone for a stop sign
    bool stop_sign;
  };

  // Where the route drives through a junction: its connector lane, from entry
  // to exit (metres along the path). Junction right of way is arbitrated here.
  struct JunctionEntry {
    double s_entry, s_exit;
    LaneId connector;
    JunctionId junction;
  };

  const Town& town() const { return town_; }
  const Polyline& path() const { return path_; }
  double length() const { return path_.length(); }
  const std::vector<StopLine>& stopLines() const { return stops_; }
  const std::vector<JunctionEntry>& junctionEntries() const { return entries_; }
  const std::vector<LaneId>& lanes() const {
    return lanes_;
  }  // the route's lanes and their lane-change neighbours
  double speedLimit(const Polyline::Projection& at) const;
  Polyline::Projection locate(const Vec2& p, double s_hint, double window = 10.0) const {
    return path_.project(p, s_hint, window);
  }

  // The nearest vehicle and walker ahead of the ego (bumper to bumper, metres
  // along the path) within `range`, inside a corridor of `corridor` m plus the
  // other's half width either side of the path. A walker counts when it is in
  // the corridor or will be within `walker_lead_s` seconds at its velocity.
  struct Ahead {
    std::optional<double> vehicle_gap, walker_gap;
    double vehicle_speed = 0;
  };
  Ahead actorsAhead(const World& world, int ego, double s, double range, double corridor,
                    const std::vector<int>& ignore = {}, double walker_lead_s = 1.5) const;

 private:
  const Town& town_;
  Polyline path_;
  std::vector<double> limit_;
  std::vector<StopLine> stops_;
  std::vector<JunctionEntry> entries_;
  std::vector<LaneId> lanes_;
};

}  // namespace dt
