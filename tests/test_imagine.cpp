// `imagine` against models whose answers are known: an oracle that drives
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
#include "tests/support.h"
#include "world/util/input_error.h"

using namespace dt;

namespace {

// Drives as the expert does (privileged, at 10 Hz with a model step every
// second tick); imagines by asking the simulator (oracle) or by asking it
// for braking whatever the actions (blind).
class TestModel : public Agent, public WorldModel {
 public:
  TestModel(const Town& town, const Route& route, Scenario* sc, bool blind)
      : expert_(town, route, sc->expertOptions()), blind_(blind) {}
  std::string name() const override { return blind_ ? "blind" : "oracle"; }
  VehicleControl act(const World& w, int v) override {
    stepped_ = ticks_++ % 2 == 0;
    if (stepped_)
      last_ = expert_.act(w, v);
    else
      expert_.act(w, v);
    return last_;
  }
  WorldModel* worldModel() override { return this; }
  double modelHz() const override { return 5.0; }
  int bevSize() const override { return 96; }
  bool stepped() const override { return stepped_; }
  void offerSimulator(const Simulate& s) override { simulate_ = s; }
  std::vector<ClassMap> imagine(const std::vector<ModelAction>& actions) override {
    std::vector<ClassMap> m = simulate_(
        blind_ ? std::vector<ModelAction>(actions.size(), ModelAction{-1.0, 0.0}) : actions);
    m.resize(actions.size(), m.empty() ? ClassMap(96 * 96, 0) : m.back());  // a branch cut short
    return m;
  }
  std::vector<ModelAction> plan(int steps) override {
    return std::vector<ModelAction>(static_cast<size_t>(steps), ModelAction{0.4, 0.1});
  }

 private:
  Expert expert_;
  bool blind_;
  Simulate simulate_;
  uint64_t ticks_ = 0;
  bool stepped_ = false;
  VehicleControl last_;
};

LearnedAgents testKinds() {
  AgentKind k;
  k.usage = "oracle: or blind:";
  k.matches = [](const std::string& s) { return s == "oracle:" || s == "blind:"; };
  k.check = [](const std::string&) {};
  k.make = [](const std::string& s, const TownPtr& town, const Route& route, Scenario* sc) {
    return std::make_unique<TestModel>(*town, route, sc, s == "blind:");
  };
  return {{k}};
}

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
  EXPECT_GT(a["action_sensitivity"]["mean"].get<double>(), 0.05);
  EXPECT_GT(a["action_sensitivity"]["ci95"][0].get<double>(), 0.0);
  // The own plan's outcome against what the oracle imagined: they agree.
  EXPECT_DOUBLE_EQ(a["own_plan"]["collision_agrees"]["mean"].get<double>(), 1.0);
  EXPECT_TRUE(std::filesystem::exists(a["fork_sheet"].get<std::string>()));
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
