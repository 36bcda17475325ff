#include <gtest/gtest.h>

#include <filesystem>

#include "eval/suites.h"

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
