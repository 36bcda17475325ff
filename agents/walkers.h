// Walkers: they walk the sidewalks, turn corners, cross at crosswalks when
// their signal allows (the crossed road's traffic stands at red; at
// unsignalised crossings, when no vehicle is close), and a fraction of them
// (jaywalkers) sometimes cross mid-block, so drivers must react to them.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include "agents/episode.h"
#include "world/world.h"

namespace dt {

class WalkerCrowd : public WorldController {
 public:
  // Takes over the given walkers (already spawned on sidewalks).
  WalkerCrowd(const Town& town, std::vector<int> walkers, double jaywalkers, uint64_t seed);
  void control(World& world) override;

  enum class Mode { Along, ToPoint, Wait, Cross };
  struct State {
    int id = -1;
    Mode mode = Mode::Along;
    int sidewalk = 0;
    double dir = 1, s = 0;         // along the sidewalk path
    std::vector<Vec2> legs;        // ToPoint / Cross: points still to reach
    std::vector<Vec2> cross_legs;  // after Wait: over the crosswalk and on
    int crosswalk = -1;            // ToPoint / Wait / Cross at a crosswalk; -1 otherwise
    int next_sidewalk = -1;
    double next_dir = 1;
    double speed = 1.3;
    bool jaywalker = false;
    int calm = 0;  // ticks before a jaywalker considers crossing again
    template <class A>
    void state(A& a) {
      a(id, mode, sidewalk, dir, s, legs, cross_legs, crosswalk, next_sidewalk, next_dir, speed,
        jaywalker, calm);
    }
  };
  const std::vector<State>& states() const { return walkers_; }
  int crossings() const { return crossings_; }
  int jaywalks() const { return jaywalks_; }
  void saveState(StateWriter& out) const override { const_cast<WalkerCrowd*>(this)->state(out); }
  void loadState(StateReader& in) override { state(in); }
  template <class A>
  void state(A& a) {
    const size_t n = walkers_.size();
    a(walkers_, rng_, crossings_, jaywalks_, placed_);
    if (walkers_.size() != n) throw StateError("the state is of another crowd of walkers");
    if constexpr (A::kLoading) checkLoaded();
  }

 private:
  struct End {
    int sidewalk, end;  // end 0 = path start, 1 = path end
    JunctionId junction;
    Vec2 p;
  };
  void checkLoaded() const;  // every index of a loaded state is in the town
  void arrive(State& w, const Vec2& pos);
  void startAlong(State& w, int sidewalk, double dir, const Vec2& at);
  bool mayCross(const World& world, const Snapshot& snap, int crosswalk) const;
  static bool vehicleNear(const Snapshot& snap, const Vec2& p, double radius);
  const Town& town_;
  std::vector<End> ends_;
  std::vector<std::vector<int>> road_sides_;  // road -> its sidewalks
  std::vector<State> walkers_;
  std::mt19937_64 rng_;
  int crossings_ = 0, jaywalks_ = 0;
  bool placed_ = false;
};

}  // namespace dt
