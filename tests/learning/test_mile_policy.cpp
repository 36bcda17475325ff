// MilePolicy on a micro checkpoint trained here (by the dreamtown binary):
// recurrent and reset deployments choose the same first action from the same
// state, and the agent drives a few seconds closed loop with finite controls
// while its view holds the futures it imagined for each moment.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "agents/episode.h"
#include "agents/scenario.h"
#include "learning/mile_policy.h"
#include "tests/learning/shell.h"
#include "world/town_catalog.h"

using namespace dt;
namespace fs = std::filesystem;

namespace {

using dt::test::sh;

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("dt_milepolicy_" + std::to_string(getpid()));
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
    fs::remove(path.string() + ".log", ec);
  }
};

// One micro run per test process.
const std::string& microCheckpoint() {
  static TempDir tmp;
  static const std::string ck = [] {
    const fs::path dir = tmp.path;
    fs::remove_all(dir);
    const std::string d = dir.string(), bin = DT_BINARY;
    const std::string micro =
        " --preset tiny --set image.height=40 --set image.width=104 --set sequence.length=3"
        " --set batch_size=2 --set encoder.widths=[8,8,16,16] --set encoder.features=8"
        " --set route.widths=[4,4,8,8] --set route.features=4 --set compress.widths=[8,8,16,16]"
        " --set embedding=16 --set rssm.hidden=16 --set rssm.state=8 --set rssm.action_latent=4"
        " --set bev_decoder.widths=[16,16,8,8,8,8,8] --set policy.widths=[16,16,16]"
        " --picture-every 0";
    if (sh(bin + " collect --towns Maple --weathers ClearNoon --episodes 1 --max-ticks 30" +
           " --min-usable-s 1 --out " + d + "/data > " + d + ".log 2>&1") != 0 ||
        sh(bin + " train --data " + d + "/data --out " + d + "/run --steps 3" + micro + " >> " + d +
           ".log 2>&1") != 0)
      return std::string();
    return d + "/run/checkpoints/last.pt";
  }();
  return ck;
}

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
