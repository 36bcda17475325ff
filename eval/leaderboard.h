// CARLA Leaderboard 1.0 arithmetic: per-route route completion, infraction
// penalty and driving score from an infraction log, and their aggregation.
// Route completion and driving score in % (0-100), the infraction penalty as
// the leaderboard's own factor in [0, 1] (LB 1.0: "0.63"), so that figures sit
// beside published tables.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "agents/dataset/route_log.h"
#include "eval/stats.h"

namespace dt {

// Infraction types of a route log, with their penalty coefficient (1 = none:
// route_deviation, blocked and timeout end a route instead of penalising it).
const std::vector<std::pair<std::string, double>>& infractionTypes();
std::string validInfractionTypes();

struct RouteScore {
  double route_completion = 0;    // %
  double infraction_penalty = 0;  // [0, 1]: product of coefficient^count x outside-lanes factor
  double driving_score = 0;       // % = max(RC x IP, 0)
};

struct MeanStd {
  double mean = 0, std = 0;  // population standard deviation of the values
  size_t n = 0;              // the values (episodes) behind the mean
  Interval ci95;             // 95 % bootstrap interval of the mean (eval/stats.h)
};
// Of independent values: the interval resamples them one by one.
MeanStd meanStd(const std::vector<double>& v);
// {"mean", "std", "n", "ci95": [lo, hi]}
nlohmann::json meanStdJson(const MeanStd& m);

struct LeaderboardSummary {
  MeanStd driving_score, route_completion, infraction_penalty;
  std::vector<RouteScore> routes;
  double km_driven = 0;
  std::map<std::string, double> infractions_per_km;  // by type
};

RouteScore scoreRoute(const RouteLog& r);
LeaderboardSummary summarise(const std::vector<RouteLog>& routes);

// Parses a JSONL log (one route object per line; blank lines skipped). Throws
// InputError naming the line and what is wrong.
std::vector<RouteLog> parseRouteLog(const std::string& text, const std::string& name = "log");

}  // namespace dt
