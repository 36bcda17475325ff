// The stepping Episode: driven a tick at a time from outside it is the same
// episode as runEpisode's, and it refuses to be driven out of order.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <stdexcept>

#include "agents/episode.h"
#include "agents/expert.h"
#include "agents/monitors.h"
#include "agents/scenario.h"
#include "tests/support.h"

namespace dt {
namespace {

ScenarioSpec busySpec() {
  ScenarioSpec s;
  s.weather = "WetNoon";
  s.route_seed = 7;
  s.min_route_m = 200;
  s.max_route_m = 600;
  s.vehicles = 8;
  s.walkers = 8;
  s.parked_per_km = 2;
  return s;
}

struct Driven {
  Scenario sc;
  Expert expert;
  RouteMonitor mon;
  explicit Driven(const ScenarioSpec& spec)
      : sc(test::harbor(), spec),
        expert(*test::harbor(), sc.route(), sc.expertOptions()),
        mon(*test::harbor(), sc.route()) {}
};

// Every actor's pose and velocity, bit for bit.
void expectSameWorld(const World& a, const World& b) {
  const Snapshot sa = a.snapshot(), sb = b.snapshot();
  EXPECT_EQ(sa.tick, sb.tick);
  ASSERT_EQ(sa.actors.size(), sb.actors.size());
  for (size_t i = 0; i < sa.actors.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(sa.actors[i].position.data(), sb.actors[i].position.data(),
                             3 * sizeof(double)))
        << "actor " << i;
    EXPECT_EQ(sa.actors[i].yaw, sb.actors[i].yaw) << "actor " << i;
    EXPECT_EQ(sa.actors[i].speed, sb.actors[i].speed) << "actor " << i;
  }
}

// Tick by tick, with the ego's agent inside the loop: the episode runEpisode runs.
TEST(Episode, SteppedTickByTickIsTheEpisodeRunEpisodeRuns) {
  const uint64_t ticks = 120;
  Driven whole(busySpec());
  const EpisodeResult r =
      runEpisode(whole.sc.world(), {whole.sc.ego(), &whole.expert}, whole.sc.others(), {&whole.mon},
                 ticks, whole.sc.controllers());
  Driven stepped(busySpec());
  Episode e(stepped.sc.world(), {stepped.sc.ego(), &stepped.expert}, stepped.sc.others(),
            {&stepped.mon}, ticks, stepped.sc.controllers());
  e.begin();
  uint64_t n = 0;
  while (!e.done()) {
    e.step();
    ++n;
  }
  e.end();
  EXPECT_EQ(n, r.ticks);
  EXPECT_EQ(e.result().ticks, r.ticks);
  EXPECT_EQ(e.result().stopped_by_sink, r.stopped_by_sink);
  expectSameWorld(whole.sc.world(), stepped.sc.world());
  EXPECT_EQ(whole.mon.log().distance_completed_m, stepped.mon.log().distance_completed_m);
  EXPECT_GT(stepped.mon.log().distance_completed_m, 10.0);  // the ego really drove
}

// The ego's control handed in from outside (as a Python agent would) drives
// exactly as the same controls from an agent inside the loop.
TEST(Episode, AControlFromOutsideDrivesAsTheSameControlFromAnAgent) {
  auto schedule = [](uint64_t t) {
    const double k = static_cast<double>(t);
    return VehicleControl{0.3 + 0.4 * std::sin(0.05 * k), 0.0, 0.6 * std::sin(0.11 * k)};
  };
  struct Scripted : Agent {
    std::function<VehicleControl(uint64_t)> f;
    std::string name() const override { return "scripted"; }
    VehicleControl act(const World& w, int) override { return f(w.tickIndex()); }
  } inside;
  inside.f = schedule;
  const uint64_t ticks = 80;
  Scenario a(test::harbor(), busySpec()), b(test::harbor(), busySpec());
  runEpisode(a.world(), {a.ego(), &inside}, a.others(), {}, ticks, a.controllers());
  Episode e(b.world(), {b.ego(), nullptr}, b.others(), {}, ticks, b.controllers());
  e.begin();
  while (!e.done()) {
    const VehicleControl c = schedule(b.world().tickIndex());
    const VehicleControl applied = e.step(c);
    EXPECT_EQ(applied.steer, c.clamped().steer);
  }
  e.end();
  expectSameWorld(a.world(), b.world());
  EXPECT_GT(std::abs(b.world().actor(b.ego()).speed), 0.5);  // it moved
}

TEST(Episode, ASinkThatWantsToStopEndsIt) {
  struct StopAt : EpisodeSink {
    uint64_t at, seen = 0;
    explicit StopAt(uint64_t n) : at(n) {}
    void tick(const World&, int, const VehicleControl&) override { ++seen; }
    bool wantsStop() const override { return seen >= at; }
  } stop(5);
  Scenario sc(test::harbor(), busySpec());
  test::Constant hold({0, 1, 0});
  Episode e(sc.world(), {sc.ego(), &hold}, sc.others(), {&stop}, 100, sc.controllers());
  e.begin();
  while (!e.done()) e.step();
  EXPECT_EQ(e.result().ticks, 5u);
  EXPECT_TRUE(e.result().stopped_by_sink);
  EXPECT_THROW(e.step(), std::logic_error);  // over: no more ticks
  e.end();
  EXPECT_TRUE(e.ended());
}

TEST(Episode, RefusesToBeDrivenOutOfOrder) {
  Scenario sc(test::harbor(), busySpec());
  Episode e(sc.world(), {sc.ego(), nullptr}, {}, {}, 10);
  EXPECT_THROW(e.step(VehicleControl{}), std::logic_error);  // not begun
  e.begin();
  EXPECT_THROW(e.begin(), std::logic_error);
  EXPECT_THROW(e.step(), std::logic_error);  // no ego agent: the control must be given
  e.step(VehicleControl{0.5, 0, 0});
  EXPECT_EQ(e.result().ticks, 1u);
  EXPECT_EQ(sc.world().tickIndex(), 1u);
  e.end();
  EXPECT_THROW(e.end(), std::logic_error);
  EXPECT_THROW(e.step(VehicleControl{}), std::logic_error);
}

}  // namespace
}  // namespace dt
