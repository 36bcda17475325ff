#include <gtest/gtest.h>

#include "eval/leaderboard.h"
#include "world/util/input_error.h"

using namespace dt;

namespace {

RouteLog route(double length, double done, bool completed,
               std::vector<std::string> infractions = {}, double outside = 0) {
  RouteLog r;
  r.route_length_m = length;
  r.distance_completed_m = done;
  r.completed = completed;
  r.outside_lanes_m = outside;
  for (auto& t : infractions) r.infractions.push_back({t, 1.0});
  return r;
}

}  // namespace

TEST(Leaderboard, EachInfractionTypeHasItsCoefficient) {
  const std::pair<const char*, double> expect[] = {{"collision_pedestrian", 50},
                                                   {"collision_vehicle", 60},
                                                   {"collision_static", 65},
                                                   {"red_light", 70},
                                                   {"stop_sign", 80},
                                                   {"route_deviation", 100},
                                                   {"blocked", 100},
                                                   {"timeout", 100}};
  for (const auto& [type, ip] : expect) {
    const RouteScore s = scoreRoute(route(500, 500, true, {type}));
    EXPECT_NEAR(s.infraction_penalty, ip / 100.0, 1e-9) << type;
    EXPECT_NEAR(s.route_completion, 100, 1e-12);
    EXPECT_NEAR(s.driving_score, ip, 1e-9) << type;
  }
}

TEST(Leaderboard, PenaltiesMultiply) {
  // Pedestrian, vehicle, static, two red lights: 0.5 * 0.6 * 0.65 * 0.7^2 = 0.09555.
  const RouteScore s = scoreRoute(route(
      1000, 1000, true,
      {"collision_pedestrian", "collision_vehicle", "collision_static", "red_light", "red_light"}));
  EXPECT_NEAR(s.infraction_penalty, 0.09555, 1e-9);
  EXPECT_NEAR(s.driving_score, 9.555, 1e-9);
}

TEST(Leaderboard, OutsideLanesScalesByTheShareOfTheCompletedRoute) {
  // 30 m of 200 m completed outside lanes: factor 0.85; with a stop sign 0.8 -> 0.68.
  const RouteScore s = scoreRoute(route(400, 200, false, {"stop_sign"}, 30));
  EXPECT_NEAR(s.route_completion, 50, 1e-12);
  EXPECT_NEAR(s.infraction_penalty, 0.68, 1e-9);
  EXPECT_NEAR(s.driving_score, 34, 1e-9);
}

TEST(Leaderboard, TerminationsEndTheRouteWithoutAPenalty) {
  // Deviation after 300 of 1200 m: RC 25 %, no coefficient; timeout likewise.
  for (const char* t : {"route_deviation", "timeout", "blocked"}) {
    const RouteScore s = scoreRoute(route(1200, 300, false, {t}));
    EXPECT_NEAR(s.route_completion, 25, 1e-12) << t;
    EXPECT_NEAR(s.infraction_penalty, 1.0, 1e-12) << t;
    EXPECT_NEAR(s.driving_score, 25, 1e-12) << t;
  }
  // Completion is capped at 100 % even when the logged distance over-runs the route.
  EXPECT_NEAR(scoreRoute(route(100, 130, false)).route_completion, 100, 1e-12);
  EXPECT_NEAR(scoreRoute(route(100, 0, false)).driving_score, 0, 1e-12);
}

TEST(Leaderboard, DrivingScoreIsTheMeanOfPerRouteProducts) {
  // Not the product of the means: (100*0.6 + 50*1) / 2 = 55, whereas 75 * 0.8 = 60.
  const auto s = summarise({route(100, 100, true, {"collision_vehicle"}), route(100, 50, false)});
  EXPECT_NEAR(s.driving_score.mean, 55, 1e-9);
  EXPECT_NEAR(s.driving_score.std, 5, 1e-9);
  EXPECT_NEAR(s.route_completion.mean, 75, 1e-9);
  EXPECT_NEAR(s.infraction_penalty.mean, 0.8, 1e-9);
  EXPECT_NEAR(s.km_driven, 0.15, 1e-12);
  EXPECT_NEAR(s.infractions_per_km.at("collision_vehicle"), 1 / 0.15, 1e-9);
  EXPECT_NEAR(s.infractions_per_km.at("red_light"), 0, 1e-12);
}

TEST(Leaderboard, LogParsingRejectsBadInputByLine) {
  const std::string good =
      R"({"route_length_m": 100, "distance_completed_m": 100, "outside_lanes_m": 0, "status": "completed", "infractions": []})";
  EXPECT_EQ(parseRouteLog(good + "\n\n" + good, "x").size(), 2u);
  auto bad = [](const std::string& text, const std::string& needle) {
    try {
      parseRouteLog(text, "log");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  bad("{", "line 1: not JSON");
  bad(good + "\n" +
          R"({"route_length_m": 100, "distance_completed_m": 10, "outside_lanes_m": 0, "status": "done"})",
      "line 2: 'status'");
  bad(R"({"route_length_m": -5, "distance_completed_m": 10, "outside_lanes_m": 0, "status": "failed"})",
      "'route_length_m' must be finite and >= 0");
  bad(R"({"route_length_m": 100, "distance_completed_m": 10, "outside_lanes_m": 20, "status": "failed"})",
      "exceeds");
  bad(R"({"route_length_m": 100, "distance_completed_m": 10, "outside_lanes_m": 0, "status": "failed", "infractions": [{"type": "speeding"}]})",
      "valid: collision_pedestrian");
  bad("", "no routes");
}
