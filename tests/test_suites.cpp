#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "eval/suites.h"
#include "world/util/input_error.h"
#include "world/util/yaml_keys.h"

using namespace dt;

namespace {
const std::filesystem::path kSuites = std::filesystem::path(DT_SOURCE_DIR) / "configs" / "suites";
}

// The suite files shipped in configs/suites are what docs/results.md scores
// learners on beside `test`: each loads, with `test`'s traffic and 16 routes.
TEST(SuiteFiles, EachShippedSuiteLoadsWithTestsTraffic) {
  const Suite test = loadSuite("test");
  int files = 0;
  for (const auto& f : std::filesystem::directory_iterator(kSuites)) {
    if (f.path().extension() != ".yaml") continue;
    ++files;
    const Suite s = loadSuite(f.path().string());
    EXPECT_EQ(s.name, f.path().stem().string());
    EXPECT_EQ(s.entries.size(), 16u) << s.name;
    EXPECT_EQ(s.scene.vehicles, test.scene.vehicles) << s.name;
    EXPECT_EQ(s.scene.walkers, test.scene.walkers) << s.name;
    EXPECT_DOUBLE_EQ(s.scene.jaywalkers, test.scene.jaywalkers) << s.name;
  }
  EXPECT_GE(files, 3);
}

// test-noparked is `test` with its parked cars taken out, route for route.
TEST(SuiteFiles, TestNoParkedIsTestWithoutItsParkedCars) {
  const Suite test = loadSuite("test");
  const Suite np = loadSuite((kSuites / "test-noparked.yaml").string());
  ASSERT_GT(test.scene.parked_per_km, 0);
  EXPECT_EQ(np.scene.parked_per_km, 0);
  EXPECT_DOUBLE_EQ(np.scene.min_route_m, test.scene.min_route_m);
  EXPECT_DOUBLE_EQ(np.scene.max_route_m, test.scene.max_route_m);
  EXPECT_DOUBLE_EQ(np.max_seconds, test.max_seconds);
  ASSERT_EQ(np.entries.size(), test.entries.size());
  for (size_t i = 0; i < np.entries.size(); ++i) {
    EXPECT_EQ(np.entries[i].town, test.entries[i].town) << i;
    EXPECT_EQ(np.entries[i].weather, test.entries[i].weather) << i;
    EXPECT_EQ(np.entries[i].route_seed, test.entries[i].route_seed) << i;
  }
}

// `mile` is MILE's protocol: held-out towns x test weathers, 0.5-2 km, no
// parked cars, traffic at Town05's density a km of lane.
TEST(BuiltinSuites, MileIsTheThesisProtocol) {
  const Suite test = loadSuite("test"), mile = loadSuite("mile");
  EXPECT_EQ(mile.entries.size(), 16u);
  EXPECT_EQ(mile.scene.parked_per_km, 0);
  EXPECT_DOUBLE_EQ(mile.scene.jaywalkers, 0);
  EXPECT_DOUBLE_EQ(mile.scene.min_route_m, 500);
  EXPECT_DOUBLE_EQ(mile.scene.max_route_m, 2000);
  std::set<std::string> towns, weathers, test_towns, test_weathers;
  for (const auto& e : test.entries) {
    test_towns.insert(e.town);
    test_weathers.insert(e.weather);
  }
  for (const auto& e : mile.entries) {
    towns.insert(e.town);
    weathers.insert(e.weather);
    EXPECT_TRUE(e.per_lane_km);
    EXPECT_NEAR(e.vehicles_per_km, 120 / 18.65, 1e-9);
    EXPECT_NEAR(e.walkers_per_km, 120 / 18.65, 1e-9);
  }
  EXPECT_EQ(towns, test_towns);
  EXPECT_EQ(weathers, test_weathers);
}

TEST(SuiteFiles, DensitiesPerKmOfLaneAreCheckedAndSetOnEveryEntry) {
  const auto dir = std::filesystem::temp_directory_path() / "dt_suite_density";
  std::filesystem::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  const std::string base = "towns: [Harbor, Maple]\nweathers: [ClearNoon]\n";
  const Suite s = loadSuite(write("ok.yaml", base + "vehicles_per_lane_km: 2.5\n"));
  ASSERT_EQ(s.entries.size(), 2u);
  for (const auto& e : s.entries) {
    EXPECT_TRUE(e.per_lane_km);
    EXPECT_DOUBLE_EQ(e.vehicles_per_km, 2.5);
    EXPECT_LT(e.walkers_per_km, 0);  // walkers stay the suite's count
  }
  EXPECT_THROW(loadSuite(write("bad.yaml", base + "walkers_per_lane_km: -1\n")), InputError);
}

namespace {
std::string writeSuite(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::ofstream(p) << text;
  return p.string();
}
std::string loadError(const std::string& spec) {
  try {
    loadSuite(spec);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// A typo is never silently ignored: `vejicles: 10` would have run with no
// traffic. The error names the key, its line, the likely key and the valid ones.
TEST(SuiteFiles, UnknownKeysAreRefusedByName) {
  const std::string base = "towns: [Harbor]\nweathers: [ClearNoon]\n";
  const std::string typo = loadError(writeSuite("dt_typo.yaml", base + "vejicles: 10\n"));
  EXPECT_NE(typo.find("line 3: unknown key 'vejicles' (did you mean 'vehicles'?)"),
            std::string::npos)
      << typo;
  EXPECT_NE(typo.find("valid: name, towns"), std::string::npos) << typo;
  const std::string far = loadError(writeSuite("dt_far.yaml", base + "x_seconds: 2\n"));
  EXPECT_NE(far.find("unknown key 'x_seconds'"), std::string::npos) << far;
  EXPECT_NE(far.find("max_seconds"), std::string::npos) << far;  // in the valid list
  const std::string type = loadError(writeSuite("dt_type.yaml", base + "vehicles: many\n"));
  EXPECT_NE(type.find("vehicles must be an integer (line 3)"), std::string::npos) << type;
  const std::string list = loadError(writeSuite("dt_list.yaml", "- a\n- b\n"));
  EXPECT_NE(list.find("not a mapping"), std::string::npos) << list;
  const std::string dir = loadError(std::filesystem::temp_directory_path().string());
  EXPECT_NE(dir.find("is a folder"), std::string::npos) << dir;
  // Every key the shipped files use is known.
  EXPECT_EQ(loadError(writeSuite("dt_ok.yaml", base + "vehicles: 3\nmax_seconds: 5\n")), "");
}

TEST(SuiteFiles, ClosestKeySuggestsOnlyNearNames) {
  const std::vector<std::string> keys{"vehicles", "walkers", "max_seconds"};
  EXPECT_EQ(closestKey("vejicles", keys), "vehicles");
  EXPECT_EQ(closestKey("walker", keys), "walkers");
  EXPECT_EQ(closestKey("colour", keys), "");
}
