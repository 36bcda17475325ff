// CARLA Leaderboard 1.0 arithmetic: per-route route completion, infraction
// penalty and driving score from an infraction log, and their aggregation.
// Percentages throughout (0-100), as the papers print them.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "agents/route_log.h"

namespace dt {

// Infraction types of a route log, with their penalty coefficient (1 = none:
// route_deviation, blocked and timeout end a route instead of penalising it).
const std::vector<std::pair<std::string, double>>& infractionTypes();
std::string validInfractionTypes();

struct RouteScore {
  double route_completion = 0;    // %
  double infraction_penalty = 0;  // %: 100 x product of coefficient^count x outside-lanes factor
  double driving_score = 0;       // % = max(RC x IP / 100, 0)
};

struct MeanStd {
  double mean = 0, std = 0;  // population standard deviation over routes
};
MeanStd meanStd(const std::vector<double>& v);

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
