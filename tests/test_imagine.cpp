// `imagine` against models whose answers are known (its reference models,
// eval/imagine_baselines.h): an oracle that drives
// the simulator for its imagination must score IoU 1 and a clear action
// sensitivity; a model that imagines the same future whatever the actions
// must score a sensitivity of 0; and the forks must change nothing of the
// episodes they were taken from.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "agents/expert.h"
#include "agents/world_model.h"
#include "eval/evaluate.h"
#include "eval/imagine.h"
#include "eval/imagine_baselines.h"
#include "eval/imagine_vpq.h"
#include "tests/support.h"
#include "world/util/input_error.h"

using namespace dt;

namespace {

LearnedAgents testKinds() { return {{imagineBaselines()}}; }

std::string smallSuite() {
  const auto dir = std::filesystem::temp_directory_path() / "dt_test_imagine";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "tiny.yaml").string();
  std::ofstream(path) << "name: tiny\ntowns: [Harbor]\nweathers: [ClearNoon]\n"
                         "routes_per_pair: 1\nroute_length_m: [150, 300]\nseed: 5\n"
                         "vehicles: 12\nwalkers: 12\nmax_seconds: 16\n";
  return path;
}

nlohmann::json run(const std::string& agent, const std::vector<std::string>& branches,
                   std::string out = "") {
  ImagineRequest r;
  r.suite = smallSuite();
  r.agents = {agent};
  r.every_s = 3;
  r.horizon = 5;
  r.branches = branches;
  r.out = std::move(out);
  return runImagine(r, testKinds());
}

}  // namespace

TEST(Imagine, AnOracleScoresOneAndFollowsItsActions) {
  const auto out = std::filesystem::temp_directory_path() / "dt_test_imagine" / "pictures";
  const auto j = run("oracle:", {"own", "expert", "brake", "keep", "left", "right"}, out.string());
  const auto& a = j["agents"][0];
  ASSERT_GE(a["forks"].get<int>(), 3);
  for (const auto& [b, v] : a["branches"].items())
    for (const auto& [cls, steps] : v["iou"].items()) {
      ASSERT_EQ(steps.size(), 5u);
      for (const auto& s : steps) {
        if (s["n"].get<int>() > 0) {
          EXPECT_DOUBLE_EQ(s["mean"].get<double>(), 1.0) << b << " " << cls;
        }
      }
    }
  EXPECT_GT(a["branches"]["brake"]["iou"]["road"][4]["n"].get<int>(), 0);
  // Vehicles' VPQ: its instances (the connected components of its vehicle
  // pixels, the truth's) are the label's own, one per car, where cars do not
  // touch (TrueVehiclesAreOnePerCarEvenWhereTheyTouch).
  double instances = 0;
  for (const auto& [b, v] : a["branches"].items()) {
    ASSERT_EQ(v["vpq_vehicle"].size(), 5u) << b;
    for (const auto& s : v["vpq_vehicle"]) {
      instances += s["instances"].get<double>();
      // Cars queued nose to tail touch and are one component: not quite 1.
      if (!s["mean"].is_null()) {
        EXPECT_GE(s["mean"].get<double>(), 0.75) << b;
      }
    }
  }
  EXPECT_GT(instances, 10.0);
  EXPECT_GT(a["action_sensitivity"]["mean"].get<double>(), 0.05);
  EXPECT_GT(a["action_sensitivity"]["ci95"][0].get<double>(), 0.0);
  // The own plan's outcome against what the oracle imagined: they agree.
  EXPECT_DOUBLE_EQ(a["own_plan"]["collision_agrees"]["mean"].get<double>(), 1.0);
  EXPECT_TRUE(std::filesystem::exists(a["fork_sheet"].get<std::string>()));
}

TEST(Imagine, TrueVehiclesAreOnePerCarEvenWhereTheyTouch) {
  const BevRenderer bev(dt::test::harbor());
  const Pose2 ego{{100, -50}, 0.7};
  const auto car = [&](int id, const Vec2& e) {
    ActorState a;
    a.id = id;
    a.kind = ActorKind::Vehicle;
    const Vec2 p = ego.p + unitFromHeading(ego.yaw) * e.x() + leftNormal(ego.yaw) * e.y();
    a.position = {p.x(), p.y(), 0.7};
    a.yaw = ego.yaw;
    a.extent = {2.4, 0.9, 0.7};
    return a;
  };
  Snapshot now;
  // Two cars nose to tail, 0.2 m apart, and one alone; the ego (0) is left out.
  now.actors = {car(0, {0, 0}), car(3, {10, 0}), car(4, {15, 0}), car(6, {8, -12})};
  const BevLabel label = bev.label(now, ego, 0);
  const BevInstances inst = bev.instances(now, nullptr, ego, 0);
  const InstanceMap truth = trueVehicles(label, inst, 96);
  ASSERT_EQ(truth.centres.size(), 3u);
  // Centres where the cars are: 10 and 15 m ahead are 20 and 30 pixels up at 96.
  std::vector<double> rows;
  for (const auto& c : truth.centres) rows.push_back(c[0]);
  std::sort(rows.begin(), rows.end());
  const BevPoint at = egoToBev(Vec2(15, 0)), mid = egoToBev(Vec2(10, 0));
  EXPECT_NEAR(rows[0], at.row / 2, 1.5);
  EXPECT_NEAR(rows[1], mid.row / 2, 1.5);
  // The class map alone merges the touching pair.
  const ClassMap classes = bevClassMap(label, 96);
  EXPECT_EQ(imaginedVehicles(classes, nullptr, 96).centres.size(), 2u);
}

TEST(Imagine, AModelBlindToActionsHasNoSensitivity) {
  const auto j = run("blind:", {"brake", "keep", "left", "right"});
  const auto& s = j["agents"][0]["action_sensitivity"];
  ASSERT_GE(s["n"].get<int>(), 3);
  EXPECT_NEAR(s["mean"].get<double>(), 0.0, 1e-12);
  EXPECT_LE(s["ci95"][0].get<double>(), 1e-12);
  EXPECT_GE(s["ci95"][1].get<double>(), -1e-12);
  // Its braking branch is the one future it imagines: that one is exact.
  EXPECT_DOUBLE_EQ(j["agents"][0]["branches"]["brake"]["iou"]["road"][4]["mean"].get<double>(),
                   1.0);
}

TEST(Imagine, TheForksChangeNothingOfTheMainEpisodes) {
  const auto j = run("oracle:", {"own", "expert", "brake", "left"});
  const Suite suite = loadSuite(smallSuite());
  const auto eps = evaluate(suite, {"oracle:"}, 1, testKinds());
  auto plain = summaryJson(suite.name, summariseAgents(eps, 1));
  auto forked = j["driving"];
  plain["agents"][0].erase("step_hz");  // wall time
  forked["agents"][0].erase("step_hz");
  EXPECT_EQ(forked, plain);
  ASSERT_EQ(eps.size(), 1u);
  EXPECT_GT(eps[0].ticks, 100u);
}

TEST(Imagine, BadRequestsNameTheValidChoices) {
  try {
    run("oracle:", {"own", "sideways"});
    ADD_FAILURE() << "an unknown branch ran";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brake"), std::string::npos) << e.what();
  }
  ImagineRequest r;
  r.suite = smallSuite();
  r.agents = {"oracle:"};
  r.horizon = 30;  // 6 s at 5 Hz
  EXPECT_THROW(runImagine(r, testKinds()), InputError);
  r.horizon = 5;
  r.agents = {"expert:rrtconnect"};
  try {
    runImagine(r, testKinds());
    ADD_FAILURE() << "an expert imagined";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("world model"), std::string::npos) << e.what();
  }
}
