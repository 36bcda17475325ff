// The cleaning rule (agents/dataset/dataset.h): which frames of an episode are kept,
// at any tick rate, and when a whole episode is discarded.
#include <gtest/gtest.h>

#include "agents/dataset/dataset.h"
#include "world/render/version.h"

namespace dt {
namespace {

TEST(Cleaning, CleanEpisodeKeepsEveryFrame) {
  const Cleaning c = cleanEpisode(600, 10.0, {}, "completed");
  EXPECT_TRUE(c.discarded.empty());
  EXPECT_EQ(c.usableFrames(), 600u);
  ASSERT_EQ(c.spans().size(), 1u);
  EXPECT_EQ(c.spans()[0], std::make_pair(uint64_t{0}, uint64_t{600}));
}

TEST(Cleaning, CollisionDropsTheTwelveSecondsBeforeAndTwoAfter) {
  // At t = 30 s, 10 Hz: frame 299. Drop [299 - 120, 299 + 1 + 20).
  const Cleaning c = cleanEpisode(600, 10.0, {{"collision_vehicle", 30.0}}, "tick limit");
  ASSERT_EQ(c.dropped.size(), 1u);
  EXPECT_EQ(c.dropped[0].from, 179u);
  EXPECT_EQ(c.dropped[0].to, 320u);
  EXPECT_EQ(c.dropped[0].reason, "collision_vehicle");
  EXPECT_EQ(c.usableFrames(), 600u - 141u);
  EXPECT_EQ(c.usable[178], 1);
  EXPECT_EQ(c.usable[179], 0);
  EXPECT_EQ(c.usable[319], 0);
  EXPECT_EQ(c.usable[320], 1);
  ASSERT_EQ(c.spans().size(), 2u);
  EXPECT_EQ(c.spans()[1], std::make_pair(uint64_t{320}, uint64_t{600}));
}

TEST(Cleaning, TheRuleIsInSecondsSoItScalesWithTheTickRate) {
  // Roach's 300 frames at 25 Hz are 12 s: 300 frames at 25 Hz, 240 at 20 Hz.
  const Cleaning a = cleanEpisode(1500, 25.0, {{"red_light", 40.0}}, "tick limit");
  const Cleaning b = cleanEpisode(1200, 20.0, {{"red_light", 40.0}}, "tick limit");
  ASSERT_EQ(a.dropped.size(), 1u);
  ASSERT_EQ(b.dropped.size(), 1u);
  EXPECT_EQ(a.dropped[0].from, 999u - 300u);
  EXPECT_EQ(b.dropped[0].from, 799u - 240u);
}

TEST(Cleaning, ViolationNearTheStartClampsAtFrameZero) {
  const Cleaning c = cleanEpisode(400, 10.0, {{"stop_sign", 3.0}}, "tick limit");
  ASSERT_EQ(c.dropped.size(), 1u);
  EXPECT_EQ(c.dropped[0].from, 0u);
  EXPECT_EQ(c.dropped[0].to, 50u);
}

TEST(Cleaning, BlockedDropsTheLastTwentyFourSeconds) {
  const Cleaning c = cleanEpisode(2000, 10.0, {{"blocked", 200.0}}, "blocked");
  ASSERT_EQ(c.dropped.size(), 1u);
  EXPECT_EQ(c.dropped[0].from, 1760u);
  EXPECT_EQ(c.dropped[0].to, 2000u);
  EXPECT_TRUE(c.discarded.empty());
}

TEST(Cleaning, RouteDeviationDiscardsTheEpisode) {
  const Cleaning c = cleanEpisode(900, 10.0, {{"route_deviation", 90.0}}, "route deviation");
  EXPECT_EQ(c.discarded, "route deviation");
  EXPECT_EQ(c.usableFrames(), 0u);
  EXPECT_TRUE(c.spans().empty());
}

TEST(Cleaning, TooFewUsableFramesDiscardsTheEpisode) {
  const Cleaning short_ep = cleanEpisode(100, 10.0, {}, "tick limit");
  EXPECT_EQ(short_ep.discarded, "too few usable frames (100 < 120)");
  // Enough frames, but a collision leaves too few.
  const Cleaning crashed = cleanEpisode(200, 10.0, {{"collision_static", 15.0}}, "tick limit");
  EXPECT_FALSE(crashed.discarded.empty());
  CleaningRule lenient;
  lenient.min_usable_s = 1.0;
  EXPECT_TRUE(cleanEpisode(100, 10.0, {}, "tick limit", lenient).discarded.empty());
}

TEST(Cleaning, OutsideLanesAndTimeoutFollowTheirOwnRules) {
  // Not rule violations: nothing dropped around them.
  const Cleaning c = cleanEpisode(600, 10.0, {{"outside_lanes", 20.0}}, "tick limit");
  EXPECT_TRUE(c.dropped.empty());
  const Cleaning t = cleanEpisode(600, 10.0, {{"timeout", 60.0}}, "timeout");
  ASSERT_EQ(t.dropped.size(), 1u);
  EXPECT_EQ(t.dropped[0].from, 360u);
}

TEST(Manifest, RendererVersionsOfOneOrSeveralDatasets) {
  Manifest one;
  one.settings = {{"rig", "front"}};  // collected before the look was recorded
  EXPECT_EQ(rendererVersions(one), std::vector<int>{1});
  one.settings["renderer_version"] = kRendererVersion;
  EXPECT_EQ(rendererVersions(one), std::vector<int>{kRendererVersion});
  Manifest several;
  several.settings = nlohmann::json::array({one.settings, {{"rig", "front"}}, one.settings});
  EXPECT_EQ(rendererVersions(several), (std::vector<int>{kRendererVersion, 1}));
}

}  // namespace
}  // namespace dt
