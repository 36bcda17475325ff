#include "agents/traffic.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace dt {

TrafficDriver::TrafficDriver(const Town& town, uint64_t seed, ExpertOptions opt)
    : town_(town), seed_(seed), opt_(std::move(opt)) {}

VehicleControl TrafficDriver::act(const World& world, int vehicle) {
  if (!expert_ || expert_->follower().finished()) {
    const ActorState me = world.actor(vehicle);
    const LaneFrame f = town_.nearestLane(Vec2(me.position[0], me.position[1]), me.yaw);
    expert_.reset();
    if (opt_.follow.arbiter) opt_.follow.arbiter->release(vehicle);
    try {
      if (f.lane == kNone) throw NoRoute("off the lanes");
      route_ = RoutePlanner(town_).randomFrom(f.lane, f.s, 300.0, 1500.0,
                                              seed_ * 1000003 + static_cast<uint64_t>(routes_));
      expert_ = std::make_unique<Expert>(town_, route_, opt_);
      ++routes_;
    } catch (const NoRoute&) {
      return {0, 1, 0};  // nowhere to go from here: stand
    }
  }
  return expert_->act(world, vehicle);
}

void TrafficDriver::saveState(StateWriter& w) const {
  w(route_, routes_, expert_ != nullptr);
  if (expert_) expert_->saveState(w);
}

void TrafficDriver::loadState(StateReader& r) {
  bool has = false;
  r(route_, routes_, has);
  // A route the town can hold: its lanes, and stretches of them (what an
  // Expert is then built over, sampled every 2 m).
  double length = 0;
  for (const RouteStep& st : route_.steps) {
    r.check(st.lane >= 0 && st.lane < static_cast<LaneId>(town_.lanes().size()),
            "a route through lane " + std::to_string(st.lane));
    const double L = town_.lane(st.lane).length();
    r.check(std::isfinite(st.s_begin) && std::isfinite(st.s_end) && st.s_begin >= -1.0 &&
                st.s_begin <= st.s_end && st.s_end <= L + 1.0,
            "a route's stretch of lane " + std::to_string(st.lane));
    r.check(static_cast<int>(st.command) <= static_cast<int>(Command::ChangeLaneRight),
            "a route's command");
    length += st.s_end - st.s_begin;
  }
  r.check(std::isfinite(route_.length) && route_.length >= 0 && route_.steps.size() < 100000 &&
              length < 1e6,
          "a route's length");
  expert_.reset();
  if (!has) return;
  expert_ = std::make_unique<Expert>(town_, route_, opt_);
  expert_->loadState(r);
}

Traffic::Traffic(World& world, const TrafficOptions& opt, const Pose2& ego_start)
    : arbiter_(world.town()), stuck_s_(opt.stuck_s) {
  unjam_.traffic = this;
  for (const ActorState& a : world.snapshot().actors)
    if (a.kind == ActorKind::Vehicle &&
        (Vec2(a.position[0], a.position[1]) - ego_start.p).norm() < 0.5)
      ego_ = a.id;
  const Town& t = world.town();
  std::mt19937_64 rng(opt.seed * 0x2545f4914f6cdd1dull + 3);
  std::vector<Vec2> taken;  // vehicles already there (the ego, parked cars)
  for (const ActorState& a : world.snapshot().actors)
    if (a.kind == ActorKind::Vehicle) taken.push_back(Vec2(a.position[0], a.position[1]));
  auto pick = [&](const std::vector<SpawnPoint>& all, int n, double gap) {
    std::vector<size_t> order(all.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<size_t> chosen;
    for (size_t i : order) {
      if (static_cast<int>(chosen.size()) >= n) break;
      if ((all[i].pose.p - ego_start.p).norm() < opt.keep_clear_m) continue;
      bool free = true;
      for (const Vec2& q : taken) free = free && (all[i].pose.p - q).norm() >= gap;
      if (!free) continue;
      bool ok = true;
      for (size_t c : chosen) ok = ok && (all[c].pose.p - all[i].pose.p).norm() >= gap;
      if (ok) chosen.push_back(i);
    }
    return chosen;  // as many as fit
  };
  const auto& bps = vehicleBlueprints();
  ExpertOptions eo;
  eo.planner = opt.planner;
  eo.follow.arbiter = &arbiter_;
  eo.standing_time_s = 12.0;  // traffic is patient: it goes round only what has stood a while
  for (size_t i : pick(t.vehicleSpawns(), opt.vehicles, 14.0)) {
    const int id = world.spawnVehicle(bps[rng() % bps.size()].name, t.vehicleSpawns()[i].pose);
    vehicles_.push_back(id);
    eo.follow.max_speed = 8.0 + 6.0 * std::uniform_real_distribution<double>(0, 1)(rng);
    agents_.push_back(
        std::make_unique<TrafficDriver>(t, opt.seed * 7919 + static_cast<uint64_t>(id), eo));
  }
  std::vector<int> walkers;
  for (size_t i : pick(t.walkerSpawns(), opt.walkers, 3.0))
    walkers.push_back(world.spawnWalker(t.walkerSpawns()[i].pose));
  crowd_ = std::make_unique<WalkerCrowd>(t, walkers, opt.jaywalkers, opt.seed);
}

void Traffic::Unjam::control(World& world) {
  const Town& t = world.town();
  const Snapshot snap = world.snapshot();
  const double dt = world.config().tick_s;
  std::vector<Vec2> cars;
  Vec2 ego(1e9, 1e9);
  for (const ActorState& a : snap.actors)
    if (a.kind == ActorKind::Vehicle) {
      cars.push_back(Vec2(a.position[0], a.position[1]));
      if (a.id == traffic->ego_) ego = cars.back();
    }
  for (size_t i = 0; i < traffic->vehicles_.size(); ++i) {
    const int id = traffic->vehicles_[i];
    const ActorState a = world.actor(id);
    int& n = still[id];
    n = std::abs(a.speed) < 0.1 ? n + 1 : 0;
    if (n * dt < traffic->stuck_s_) continue;
    // Out of the jam: the spawn point (in a fixed order from this vehicle's
    // id and the tick) that is free and far from the ego.
    const auto& sp = t.vehicleSpawns();
    const Vec2 here(a.position[0], a.position[1]);
    for (size_t k = 0; k < sp.size(); ++k) {
      const SpawnPoint& p =
          sp[(static_cast<size_t>(id) * 7919 + world.tickIndex() + k) % sp.size()];
      if ((p.pose.p - ego).norm() < 60 || (p.pose.p - here).norm() < 60) continue;
      bool free = true;
      for (const Vec2& c : cars) free = free && (c - p.pose.p).norm() > 12;
      if (!free) continue;
      traffic->arbiter_.release(id);
      world.teleportVehicle(id, p.pose);
      traffic->agents_[i]->reset();
      cars.push_back(p.pose.p);
      n = 0;
      ++teleports;
      break;
    }
  }
}

void Traffic::Unjam::saveState(StateWriter& w) const {
  w(still, teleports);
  const_cast<JunctionArbiter&>(traffic->arbiter_).state(w);
}

void Traffic::Unjam::loadState(StateReader& r) {
  r(still, teleports);
  traffic->arbiter_.state(r);
}

const TrafficDriver& Traffic::driver(int id) const {
  for (size_t i = 0; i < vehicles_.size(); ++i)
    if (vehicles_[i] == id) return *agents_[i];
  throw std::out_of_range("Traffic::driver: vehicle " + std::to_string(id) + " is not traffic");
}

std::vector<Driver> Traffic::drivers() {
  std::vector<Driver> out;
  for (size_t i = 0; i < vehicles_.size(); ++i) out.push_back({vehicles_[i], agents_[i].get()});
  return out;
}

}  // namespace dt
