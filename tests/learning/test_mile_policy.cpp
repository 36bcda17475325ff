// MilePolicy on the micro checkpoint (tests/learning/micro_run.h):
// recurrent and reset deployments choose the same first action from the same
// state, the next step reads the control the agent is told drove the car, and the agent drives a
// few seconds closed loop with finite controls while its view holds the futures it imagined for
// each moment.
#include <gtest/gtest.h>

#include <cmath>

#include "agents/episode.h"
#include "agents/scenario.h"
#include "learning/agent/mile_policy.h"
#include "tests/learning/micro_run.h"
#include "world/towns/town_catalog.h"

using namespace dt;

namespace {

using dt::test::microCheckpoint;

struct Controls : EpisodeSink {
  std::vector<VehicleControl> applied;
  void tick(const World&, int, const VehicleControl& c) override { applied.push_back(c); }
};

// What the agent believes after each tick: how many imagined futures, how old.
struct Beliefs : EpisodeSink {
  const Agent* agent = nullptr;
  std::vector<std::pair<size_t, double>> futures;
  bool sizes_match = true;
  void tick(const World&, int, const VehicleControl&) override {
    const AgentView* v = agent->belief();
    if (!v) return;
    futures.emplace_back(v->futures.size(), v->future_age_s);
    for (const auto& f : v->futures)
      sizes_match = sizes_match && f.size() == static_cast<size_t>(v->bev_size * v->bev_size);
  }
};

ScenarioSpec shortRoute() {
  ScenarioSpec ss;
  ss.route_seed = 3;
  ss.min_route_m = 100;
  ss.max_route_m = 300;
  return ss;
}

}  // namespace

TEST(MilePolicy, RecurrentAndResetChooseTheSameFirstAction) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  MileDriver recurrent(parseMileSpec("mile:" + ck)),
      reset(parseMileSpec("mile:" + ck + "?mode=reset"));
  const TownPtr town = makeTown("Harbor");
  Scenario sc(town, shortRoute());
  auto a = recurrent.agent(town, sc.route()), b = reset.agent(town, sc.route());
  const VehicleControl ca = a->act(sc.world(), sc.ego()), cb = b->act(sc.world(), sc.ego());
  EXPECT_NEAR(ca.throttle, cb.throttle, 1e-5);
  EXPECT_NEAR(ca.brake, cb.brake, 1e-5);
  EXPECT_NEAR(ca.steer, cb.steer, 1e-5);
  EXPECT_EQ(a->name(), "mile:" + ck);
}

// DAgger's expert segments tell the learner what drove the car
// (Agent::drove): its next model step reads that control, not its own.
TEST(MilePolicy, ReadsTheControlItIsToldDroveTheCar) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  for (const std::string mode : {"", "?mode=reset"}) {
    MileDriver driver(parseMileSpec("mile:" + ck + mode));
    const TownPtr town = makeTown("Harbor");
    Scenario sc(town, shortRoute());
    auto told = driver.agent(town, sc.route()), untold = driver.agent(town, sc.route()),
         odd = driver.agent(town, sc.route());
    VehicleControl a, b, c;
    for (int tick = 0; tick < 3; ++tick) {  // model steps at ticks 0 and 2 (5 Hz at 10 Hz)
      a = told->act(sc.world(), sc.ego());
      b = untold->act(sc.world(), sc.ego());
      c = odd->act(sc.world(), sc.ego());
      if (tick == 0) told->drove(VehicleControl{0.0, 1.0, 0.6});
      if (tick == 1) odd->drove(VehicleControl{0.0, 1.0, 0.6});  // no model step: ignored
    }
    EXPECT_GT(std::abs(a.steer - b.steer) + std::abs(a.acceleration() - b.acceleration()), 1e-6)
        << mode;
    EXPECT_NEAR(c.steer, b.steer, 1e-6) << mode;
    EXPECT_NEAR(c.acceleration(), b.acceleration(), 1e-6) << mode;
  }
}

TEST(MilePolicy, DrivesClosedLoopWithFiniteControls) {
  const std::string ck = microCheckpoint();
  ASSERT_FALSE(ck.empty()) << "collect or train failed";
  MileDriver driver(parseMileSpec("mile:" + ck + "?imagine=0.5"));
  const TownPtr town = makeTown("Harbor");
  Scenario sc(town, shortRoute());
  auto agent = driver.agent(town, sc.route());
  agent->keepView();
  Controls sink;
  Beliefs beliefs;
  beliefs.agent = agent.get();
  const EpisodeResult r = runEpisode(sc.world(), {sc.ego(), agent.get()}, sc.others(),
                                     {&sink, &beliefs}, 30, sc.controllers());
  EXPECT_EQ(r.ticks, 30u);
  // Imagined futures (3 samples of 10 steps, rolled out every 2 s): none after
  // the first model step, then the prediction for the present, 0.2 s older
  // each 5 Hz step, until the next roll-out.
  ASSERT_EQ(beliefs.futures.size(), 30u);
  EXPECT_TRUE(beliefs.sizes_match);
  EXPECT_EQ(beliefs.futures[0].first, 0u);
  EXPECT_EQ(beliefs.futures[2].first, 3u);
  EXPECT_NEAR(beliefs.futures[2].second, 0.2, 1e-9);
  EXPECT_NEAR(beliefs.futures[20].second, 2.0, 1e-9);
  EXPECT_NEAR(beliefs.futures[22].second, 0.2, 1e-9);
  ASSERT_EQ(sink.applied.size(), 30u);
  for (const VehicleControl& c : sink.applied) {
    EXPECT_TRUE(std::isfinite(c.throttle) && std::isfinite(c.brake) && std::isfinite(c.steer));
    EXPECT_LE(std::abs(c.steer), 1.0);
    EXPECT_TRUE(c.throttle >= 0 && c.throttle <= 1 && c.brake >= 0 && c.brake <= 1);
  }
  // The model acts at 5 Hz in a 10 Hz World: each control is held for two ticks.
  for (size_t i = 0; i + 1 < sink.applied.size(); i += 2)
    EXPECT_EQ(sink.applied[i].steer, sink.applied[i + 1].steer);
}

TEST(MilePolicy, BadSpecsAreNamed) {
  EXPECT_THROW(parseMileSpec("mile:/nonexistent/checkpoints/last.pt"), InputError);
  EXPECT_THROW(parseMileSpec("expert:rrtconnect"), InputError);
}
