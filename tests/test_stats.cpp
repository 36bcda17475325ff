#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "eval/compare.h"
#include "eval/leaderboard.h"
#include "eval/stats.h"
#include "world/util/input_error.h"

using namespace dt;

TEST(Stats, AConstantHasAZeroWidthInterval) {
  const Interval i = bootstrapMean({{70, 70}, {70}, {70, 70, 70}});
  EXPECT_EQ(i.lo, 70.0);
  EXPECT_EQ(i.hi, 70.0);
  const MeanStd m = meanStd({55, 55, 55, 55});
  EXPECT_EQ(m.n, 4u);
  EXPECT_EQ(m.ci95.lo, 55.0);
  EXPECT_EQ(m.ci95.hi, 55.0);
}

TEST(Stats, KnownSamplesGiveTheNormalIntervalOfTheMean) {
  // 400 draws of N(50, 10): the mean's 95 % interval is about mean +- 1.96 x 10 / 20.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(50, 10);
  std::vector<std::vector<double>> g;
  double sum = 0;
  for (int i = 0; i < 400; ++i) {
    g.push_back({n(rng)});
    sum += g.back()[0];
  }
  const double mean = sum / 400;
  const Interval i = bootstrapMean(g);
  EXPECT_NEAR(i.lo, mean - 0.98, 0.15);
  EXPECT_NEAR(i.hi, mean + 0.98, 0.15);
  // Seeded: the same values give the same interval; another seed another one.
  const Interval again = bootstrapMean(g);
  EXPECT_EQ(i.lo, again.lo);
  EXPECT_EQ(i.hi, again.hi);
  EXPECT_NE(bootstrapMean(g, 4000, 1).lo, i.lo);
}

TEST(Stats, RoutesAreTheUnitOfResampling) {
  // Two routes, one always 0 and one always 100, over 10 repetitions: which
  // route is drawn is all the uncertainty, so the interval spans nearly 0-100
  // (a resample draws two routes: both easy, one of each, or both hard).
  const std::vector<double> zeros(10, 0.0), hundreds(10, 100.0);
  const Interval grouped = bootstrapMean({zeros, hundreds});
  EXPECT_EQ(grouped.lo, 0.0);
  EXPECT_EQ(grouped.hi, 100.0);
  // The same 20 values as independent episodes: a far narrower interval.
  std::vector<std::vector<double>> singles;
  for (int k = 0; k < 10; ++k) singles.push_back({0.0}), singles.push_back({100.0});
  const Interval flat = bootstrapMean(singles);
  EXPECT_GT(flat.lo, 20.0);  // about 50 +- 1.96 x 50 / sqrt(20)
  EXPECT_LT(flat.hi, 80.0);
}

TEST(Stats, AComparisonWithItselfIsZeroWithPOne) {
  const std::vector<double> a{10, 30, 55, 80, 99, 12};
  const PairedDifference d = comparePaired(a, a, {0, 1, 2, 3, 4, 5});
  EXPECT_EQ(d.diff, 0.0);
  EXPECT_EQ(d.ci95.lo, 0.0);
  EXPECT_EQ(d.ci95.hi, 0.0);
  EXPECT_EQ(d.p, 1.0);
}

TEST(Stats, APlantedTenPointDifferenceOver64EpisodesIsSignificant) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, 15);
  std::vector<double> a, b, none;
  std::vector<int> route;
  for (int i = 0; i < 64; ++i) {
    const double base = 40 + noise(rng);
    a.push_back(base + noise(rng) * 0.5);
    b.push_back(base + 10 + noise(rng) * 0.5);
    none.push_back(base + noise(rng) * 0.5);
    route.push_back(i / 2);  // 32 routes, 2 repetitions
  }
  const PairedDifference d = comparePaired(a, b, route);
  EXPECT_NEAR(d.diff, 10.0, 2.5);
  EXPECT_GT(d.ci95.lo, 0.0);
  EXPECT_LT(d.p, 0.001);
  const PairedDifference same = comparePaired(a, none, route);
  EXPECT_LT(same.ci95.lo, 0.0);
  EXPECT_GT(same.ci95.hi, 0.0);
  EXPECT_GT(same.p, 0.05);
}

// compare's reader: integer fields must be JSON integers within range (the
// fuzzer's route_seed of 5.7e21 was undefined behaviour in get<uint64_t>()).
TEST(Compare, IntegerFieldsMustBeIntegersInRange) {
  nlohmann::json j = {{"agent", "expert:rrtconnect"},
                      {"town", "Harbor"},
                      {"weather", "ClearNoon"},
                      {"route_seed", 7},
                      {"repetition", 1}};
  for (const std::string& f : comparedFigures()) j[f] = 1.5;
  EXPECT_EQ(parseEpisodes(j.dump(), "ok.jsonl").at(0).route_seed, 7u);
  auto message = [&](const nlohmann::json& bad) {
    try {
      parseEpisodes(bad.dump(), "bad.jsonl");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  nlohmann::json big = j, half = j, neg = j;
  big["route_seed"] = 5.7e21;
  half["repetition"] = 2.5;
  neg["route_seed"] = -3;
  EXPECT_NE(message(big).find("bad.jsonl:1: 'route_seed' has the wrong type (an integer is needed"),
            std::string::npos)
      << message(big);
  EXPECT_NE(message(half).find("'repetition' has the wrong type"), std::string::npos);
  EXPECT_NE(message(neg).find("'route_seed' is out of range: -3"), std::string::npos)
      << message(neg);
}
