#include "agents/walkers.h"

#include <algorithm>
#include <cmath>

namespace dt {

namespace {

int otherSide(const std::vector<int>& sides, int k) {
  for (int s : sides)
    if (s != k) return s;
  return -1;
}

}  // namespace

WalkerCrowd::WalkerCrowd(const Town& town, std::vector<int> walkers, double jaywalkers,
                         uint64_t seed)
    : town_(town), road_sides_(town.roads().size()), rng_(seed * 0x9e3779b97f4a7c15ull + 5) {
  const auto& sws = town.sidewalks();
  for (size_t k = 0; k < sws.size(); ++k) {
    const Sidewalk& sw = sws[k];
    road_sides_.at(static_cast<size_t>(sw.road)).push_back(static_cast<int>(k));
    const Road& r = town.road(sw.road);
    for (int e = 0; e < 2; ++e) {
      const Vec2 p = sw.path.pointAt(e == 0 ? 0.0 : sw.path.length());
      JunctionId best = kNone;
      double bd = 1e18;
      for (JunctionId j : {r.from, r.to}) {
        if (j == kNone) continue;
        const double d = (town.junction(j).centre - p).norm();
        if (d < bd) bd = d, best = j;
      }
      ends_.push_back({static_cast<int>(k), e, best, p});
    }
  }
  std::uniform_real_distribution<double> u(0, 1);
  for (int id : walkers) {
    State w;
    w.id = id;
    w.speed = 1.1 + 0.5 * u(rng_);
    w.jaywalker = u(rng_) < jaywalkers;
    w.dir = u(rng_) < 0.5 ? 1 : -1;
    w.calm = static_cast<int>(u(rng_) * 300);
    walkers_.push_back(w);
  }
  placed_ = false;
}

bool WalkerCrowd::vehicleNear(const Snapshot& snap, const Vec2& p, double radius) {
  for (const ActorState& a : snap.actors)
    if (a.kind == ActorKind::Vehicle && std::abs(a.speed) > 0.5 &&
        (Vec2(a.position[0], a.position[1]) - p).norm() < radius)
      return true;
  return false;
}

bool WalkerCrowd::mayCross(const World& world, const Snapshot& snap, int crosswalk) const {
  const Crosswalk& c = town_.crosswalks()[static_cast<size_t>(crosswalk)];
  if (c.junction != kNone) {
    const Junction& j = town_.junction(c.junction);
    for (size_t g = 0; g < j.signal_groups.size(); ++g) {
      const auto& roads = j.signal_groups[g].roads;
      if (std::find(roads.begin(), roads.end(), c.road) != roads.end())
        return world.lightState(c.junction, static_cast<int>(g)) == LightState::Red;
    }
  }
  // Unsignalised: a gap in the traffic.
  return !vehicleNear(snap, 0.5 * (c.a + c.b), 18.0);
}

void WalkerCrowd::checkLoaded() const {
  const auto fits = [](int i, size_t n, bool none_ok) {
    return (none_ok && i == -1) || (i >= 0 && static_cast<size_t>(i) < n);
  };
  const size_t sidewalks = town_.sidewalks().size(), crosswalks = town_.crosswalks().size();
  for (const State& w : walkers_)
    if (!fits(w.sidewalk, sidewalks, false) || !fits(w.next_sidewalk, sidewalks, true) ||
        !fits(w.crosswalk, crosswalks, true) || static_cast<int>(w.mode) > 3)
      throw StateError("the state of walker " + std::to_string(w.id) + " is not of this town");
}

void WalkerCrowd::startAlong(State& w, int sidewalk, double dir, const Vec2& at) {
  w.mode = Mode::Along;
  w.sidewalk = sidewalk;
  w.dir = dir;
  w.s = town_.sidewalks()[static_cast<size_t>(sidewalk)].path.project(at).s;
  w.legs.clear();
  w.crosswalk = -1;
}

void WalkerCrowd::arrive(State& w, const Vec2& pos) {
  const Sidewalk& sw = town_.sidewalks()[static_cast<size_t>(w.sidewalk)];
  const End& here = ends_[static_cast<size_t>(2 * w.sidewalk + (w.dir > 0 ? 1 : 0))];
  std::uniform_real_distribution<double> u(0, 1);
  const double pick = u(rng_);
  const JunctionId J = here.junction;
  // Away from the junction along a sidewalk whose end `e` lies at it.
  auto away = [](int e) { return e == 0 ? 1.0 : -1.0; };
  if (J != kNone && pick < 0.5) {
    // Cross this road at its crosswalk, to the sidewalk on the other side.
    const auto& cws = town_.crosswalks();
    const int opposite = otherSide(road_sides_[static_cast<size_t>(sw.road)], w.sidewalk);
    for (size_t c = 0; c < cws.size() && opposite >= 0; ++c) {
      if (cws[c].junction != J || cws[c].road != sw.road) continue;
      const bool a_near = (cws[c].a - pos).norm() < (cws[c].b - pos).norm();
      const Vec2 near = a_near ? cws[c].a : cws[c].b, far = a_near ? cws[c].b : cws[c].a;
      // Wait a step back from the kerb, off the drivers' path.
      const Vec2 back = (near - far).normalized();
      const End& there = ends_[static_cast<size_t>(2 * opposite)].junction == J
                             ? ends_[static_cast<size_t>(2 * opposite)]
                             : ends_[static_cast<size_t>(2 * opposite + 1)];
      w.mode = Mode::ToPoint;
      w.legs = {near + 0.9 * back};
      w.cross_legs = {far - 0.3 * back, there.p};
      w.crosswalk = static_cast<int>(c);
      w.next_sidewalk = opposite;
      w.next_dir = away(there.end);
      return;
    }
  }
  if (J != kNone && pick < 0.9) {
    // Round the corner to the nearest sidewalk end of another road here.
    const End* best = nullptr;
    double bd = 20.0;
    for (const End& e : ends_) {
      if (e.junction != J || town_.sidewalks()[static_cast<size_t>(e.sidewalk)].road == sw.road)
        continue;
      const double d = (e.p - here.p).norm();
      if (d < bd) bd = d, best = &e;
    }
    if (best) {
      w.mode = Mode::ToPoint;
      w.legs = {best->p};
      w.crosswalk = -1;
      w.next_sidewalk = best->sidewalk;
      w.next_dir = away(best->end);
      return;
    }
  }
  w.dir = -w.dir;  // turn back
}

void WalkerCrowd::control(World& world) {
  const Snapshot snap = world.snapshot();
  const double dt = world.config().tick_s;
  std::uniform_real_distribution<double> u(0, 1);
  const auto& sws = town_.sidewalks();
  for (State& w : walkers_) {
    const ActorState a = world.actor(w.id);
    const Vec2 pos(a.position[0], a.position[1]);
    if (!placed_) {
      // Start on the nearest sidewalk.
      int best = 0;
      double bd = 1e18;
      for (size_t k = 0; k < sws.size(); ++k) {
        const double d = sws[k].path.project(pos).distance;
        if (d < bd) bd = d, best = static_cast<int>(k);
      }
      startAlong(w, best, w.dir, pos);
    }
    Vec2 v(0, 0);
    if (w.mode == Mode::Along) {
      const Polyline& path = sws[static_cast<size_t>(w.sidewalk)].path;
      w.s = path.project(pos, w.s, 5.0).s;
      if (w.calm > 0) --w.calm;
      const int opposite = otherSide(
          road_sides_[static_cast<size_t>(sws[static_cast<size_t>(w.sidewalk)].road)], w.sidewalk);
      if ((w.dir > 0 && w.s >= path.length() - 0.5) || (w.dir < 0 && w.s <= 0.5)) {
        arrive(w, pos);
      } else if (w.jaywalker && w.calm == 0 && opposite >= 0 && w.s > 10 &&
                 w.s < path.length() - 10 && u(rng_) < dt / 40.0 && !vehicleNear(snap, pos, 8.0)) {
        // Jaywalk: straight over to the other side, now.
        const Polyline& other = sws[static_cast<size_t>(opposite)].path;
        w.mode = Mode::Cross;
        w.legs = {other.pointAt(other.project(pos).s)};
        w.crosswalk = -1;
        w.next_sidewalk = opposite;
        w.next_dir = u(rng_) < 0.5 ? 1 : -1;
        w.calm = static_cast<int>(60.0 / dt);
        ++jaywalks_;
      }
      if (w.mode == Mode::Along) {
        const Vec2 t = path.pointAt(std::clamp(w.s + w.dir * 1.5, 0.0, path.length()));
        if ((t - pos).norm() > 1e-3) v = (t - pos).normalized() * w.speed;
      }
    }
    if (w.mode == Mode::Wait && mayCross(world, snap, w.crosswalk)) {
      w.mode = Mode::Cross;
      w.legs = w.cross_legs;
      ++crossings_;
    }
    if (w.mode == Mode::ToPoint || w.mode == Mode::Cross) {
      while (!w.legs.empty() && (w.legs.front() - pos).norm() < 0.4) w.legs.erase(w.legs.begin());
      if (w.legs.empty()) {
        if (w.mode == Mode::ToPoint && w.crosswalk >= 0) {
          w.mode = Mode::Wait;
        } else {
          startAlong(w, w.next_sidewalk, w.next_dir, pos);
        }
      } else {
        v = (w.legs.front() - pos).normalized() * w.speed;
      }
    }
    // Nobody walks into a car: wait while one stands or drives a step ahead.
    if (v.norm() > 1e-6) {
      const Vec2 step = pos + v.normalized() * 0.9;
      for (const ActorState& c : snap.actors) {
        if (c.kind != ActorKind::Vehicle) continue;
        const Vec2 q(c.position[0], c.position[1]);
        if ((q - pos).norm() > 8.0) continue;
        if (pointInPolygon(orientedRect(q, c.yaw, 2 * c.extent[0] + 0.6, 2 * c.extent[1] + 0.6),
                           step)) {
          v = Vec2(0, 0);
          break;
        }
      }
    }
    world.setWalkerVelocity(w.id, v);
  }
  placed_ = true;
}

}  // namespace dt
