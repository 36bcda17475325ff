// Forks (docs/world.md): a World and a whole episode (traffic, walkers,
// experts, monitors) forked, saved and restored bit for bit in busy traffic,
// through crashes, and damaged states refused without harm.
#include <gtest/gtest.h>

#include "agents/driven_scenario.h"
#include "tests/support.h"
#include "world/world.h"

using namespace dt;
using dt::test::harbor;

namespace {

ScenarioSpec busy(uint64_t seed = 3) {
  ScenarioSpec spec;
  spec.route_seed = seed;
  spec.vehicles = 40;
  spec.walkers = 60;
  return spec;
}

// Puts on `twin` what the drivers and walkers of `w` did in its last tick.
void copyInputs(const World& w, World& twin) {
  for (int id : w.actorIds(ActorKind::Vehicle)) twin.applyControl(id, w.actor(id).control);
  for (int id : w.actorIds(ActorKind::Walker)) {
    const ActorState a = w.actor(id);
    twin.setWalkerVelocity(id, Vec2(a.velocity[0], a.velocity[1]));
  }
}

}  // namespace

TEST(WorldFork, SameInputsSameStateEveryTick) {
  DrivenScenario scene(harbor(), busy());
  for (int i = 0; i < 50; ++i) scene.step();
  std::unique_ptr<World> twin = scene.world().fork();
  EXPECT_EQ(twin->stateHash(), scene.world().stateHash());
  int first_bad = -1;
  for (int t = 0; t < 300; ++t) {
    scene.step();
    copyInputs(scene.world(), *twin);
    twin->tick();
    if (first_bad < 0 && twin->stateHash() != scene.world().stateHash()) first_bad = t;
  }
  EXPECT_EQ(first_bad, -1);
}

// Every vehicle at full throttle with a slow weave: they hit buildings, kerbs,
// walkers and each other, and the fork is taken while contacts go on.
TEST(WorldFork, SameStateThroughCrashes) {
  Scenario sc(harbor(), busy(5));
  World& w = sc.world();
  const auto drive = [](World& x) {
    for (int id : x.actorIds(ActorKind::Vehicle)) {
      const double phase = 0.05 * static_cast<double>(x.tickIndex()) + id;
      x.applyControl(id, {1.0, 0.0, 0.6 * std::sin(phase)});
    }
  };
  size_t before = 0;
  for (int i = 0; i < 120; ++i) {
    drive(w);
    w.tick();
    before += w.contacts().size();
  }
  std::unique_ptr<World> twin = w.fork();
  int first_bad = -1;
  size_t touching = 0;
  for (int t = 0; t < 300; ++t) {
    drive(w);
    drive(*twin);
    w.tick();
    twin->tick();
    touching += w.contacts().size();
    if (first_bad < 0 && twin->stateHash() != w.stateHash()) first_bad = t;
  }
  std::printf("contacts before the fork %zu, after %zu\n", before, touching);
  EXPECT_GT(touching, 20u);
  EXPECT_EQ(first_bad, -1);
}

namespace {

std::vector<uint64_t> hashes(DrivenScenario& s, int ticks) {
  std::vector<uint64_t> h;
  for (int t = 0; t < ticks && !s.done(); ++t) {
    s.step();
    h.push_back(s.world().stateHash());
  }
  return h;
}

}  // namespace

// The whole episode forks: the traffic's experts, the walkers' random
// streams, the junction claims, the ego's expert and its monitors.
TEST(EpisodeFork, DrivenAsTheOriginalSameEveryTick) {
  DrivenScenario scene(harbor(), busy(), true);
  DrivenScenario unforked(harbor(), busy(), true);
  for (int i = 0; i < 60; ++i) scene.step(), unforked.step();
  auto twin = scene.fork();
  EXPECT_EQ(twin->world().stateHash(), scene.world().stateHash());
  EXPECT_EQ(twin->saveState(), scene.saveState());
  const auto a = hashes(scene, 300), b = hashes(*twin, 300), c = hashes(unforked, 300);
  ASSERT_EQ(a.size(), 300u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);  // forking changed nothing of the original
  EXPECT_EQ(twin->saveState(), scene.saveState());
}

TEST(EpisodeFork, OtherControlsDivergeAndLeaveTheOriginalAlone) {
  DrivenScenario scene(harbor(), busy(), true);
  DrivenScenario unforked(harbor(), busy(), true);
  for (int i = 0; i < 60; ++i) scene.step(), unforked.step();
  auto twin = scene.fork();
  for (int t = 0; t < 30; ++t) twin->step({0.0, 1.0, 0.0});  // brakes where the expert drives
  EXPECT_NE(twin->world().stateHash(), scene.world().stateHash());
  const auto a = hashes(scene, 200), c = hashes(unforked, 200);
  EXPECT_EQ(a, c);
}

// Unscored, so that the route's end does not end it before tick 1,000.
TEST(EpisodeFork, ForkOfAForkAndSaveRestoreSave) {
  DrivenScenario scene(harbor(), busy(4), false);
  for (int i = 0; i < 1000 && !scene.done(); ++i) scene.step();
  ASSERT_FALSE(scene.done());
  const std::string saved = scene.saveState();
  auto twin = scene.fork();
  auto grandchild = twin->fork();
  EXPECT_EQ(grandchild->saveState(), saved);
  // Restored in place, into a scene that has driven elsewhere since.
  DrivenScenario other(harbor(), busy(4), false);
  for (int i = 0; i < 37; ++i) other.step({1.0, 0.0, 0.4});
  other.loadState(saved);
  EXPECT_EQ(other.saveState(), saved);
  const auto a = hashes(scene, 100), b = hashes(*grandchild, 100), c = hashes(other, 100);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
}

// Driven the same to the end, a fork ends as the original: same reason,
// score figures and infractions.
TEST(EpisodeFork, MonitorsEndTheForkAsTheOriginal) {
  ScenarioSpec spec = busy(6);
  spec.vehicles = 20;
  spec.walkers = 30;
  spec.min_route_m = 150;
  spec.max_route_m = 250;
  DrivenScenario scene(harbor(), spec, true);
  for (int i = 0; i < 40; ++i) scene.step();
  auto twin = scene.fork();
  // Both reckless from here: full throttle, a weave, so that infractions come.
  for (int t = 0; !scene.done() && t < 3000; ++t) {
    const VehicleControl c{0.8, 0.0, 0.5 * std::sin(0.07 * t)};
    scene.step(c);
    twin->step(c);
    ASSERT_EQ(scene.done(), twin->done());
  }
  ASSERT_TRUE(scene.done());
  EXPECT_EQ(scene.monitor()->outcome(), twin->monitor()->outcome());
  const RouteLog &x = scene.monitor()->log(), &y = twin->monitor()->log();
  EXPECT_EQ(x.distance_completed_m, y.distance_completed_m);
  ASSERT_EQ(x.infractions.size(), y.infractions.size());
  for (size_t i = 0; i < x.infractions.size(); ++i) {
    EXPECT_EQ(x.infractions[i].type, y.infractions[i].type);
    EXPECT_EQ(x.infractions[i].t, y.infractions[i].t);
  }
  EXPECT_EQ(scene.reward()->total(), twin->reward()->total());
  EXPECT_EQ(scene.result().ticks, twin->result().ticks);
  std::printf("ended by %s after %llu ticks with %zu infractions\n",
              scene.monitor()->outcome().c_str(),
              static_cast<unsigned long long>(scene.result().ticks), x.infractions.size());
}

TEST(EpisodeFork, DamagedStatesAreOneClearError) {
  DrivenScenario scene(harbor(), busy(), true);
  for (int i = 0; i < 20; ++i) scene.step();
  const std::string s = scene.saveState();
  DrivenScenario other(harbor(), busy(), true);
  const auto fails = [&](const std::string& bytes, const std::string& says) {
    try {
      other.loadState(bytes);
      ADD_FAILURE() << "loaded a bad state (" << says << ")";
    } catch (const StateError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
    }
  };
  fails(s.substr(0, s.size() / 2), "truncated");
  std::string flipped = s;
  flipped[flipped.size() - 10] ^= 0x40;
  fails(flipped, "corrupted");
  fails("hello", "not a dreamtown state");
  ScenarioSpec more = busy();
  more.walkers = 61;
  DrivenScenario bigger(harbor(), more, true);
  try {
    bigger.loadState(s);
    ADD_FAILURE() << "loaded the state of another scene";
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("walkers"), std::string::npos) << e.what();
  }
  // And the scene that refused them is as it was.
  other.loadState(s);
  EXPECT_EQ(other.saveState(), s);
}
