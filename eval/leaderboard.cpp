#include "eval/leaderboard.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "world/util/input_error.h"

namespace dt {

const std::vector<std::pair<std::string, double>>& infractionTypes() {
  // Leaderboard 1.0 coefficients.
  static const std::vector<std::pair<std::string, double>> t{{"collision_pedestrian", 0.50},
                                                             {"collision_vehicle", 0.60},
                                                             {"collision_static", 0.65},
                                                             {"red_light", 0.70},
                                                             {"stop_sign", 0.80},
                                                             {"route_deviation", 1.0},
                                                             {"blocked", 1.0},
                                                             {"timeout", 1.0}};
  return t;
}

std::string validInfractionTypes() {
  std::string s;
  for (const auto& [n, c] : infractionTypes()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

RouteScore scoreRoute(const RouteLog& r) {
  RouteScore s;
  s.route_completion =
      r.completed ? 100.0
                  : (r.route_length_m > 0
                         ? std::clamp(100.0 * r.distance_completed_m / r.route_length_m, 0.0, 100.0)
                         : 0.0);
  double penalty = 1.0;
  for (const auto& inf : r.infractions)
    for (const auto& [name, coeff] : infractionTypes())
      if (name == inf.type) penalty *= coeff;
  // Driving outside the route's lanes scales the penalty by the share of the
  // completed route driven there.
  if (r.distance_completed_m > 0)
    penalty *= std::clamp(1.0 - r.outside_lanes_m / r.distance_completed_m, 0.0, 1.0);
  s.infraction_penalty = penalty;
  s.driving_score = std::max(s.route_completion * penalty, 0.0);
  return s;
}

MeanStd meanStd(const std::vector<double>& v) {
  MeanStd m;
  if (v.empty()) return m;
  for (double x : v) m.mean += x;
  m.mean /= static_cast<double>(v.size());
  for (double x : v) m.std += (x - m.mean) * (x - m.mean);
  m.std = std::sqrt(m.std / static_cast<double>(v.size()));
  m.n = v.size();
  std::vector<std::vector<double>> singles;
  for (double x : v) singles.push_back({x});
  m.ci95 = bootstrapMean(singles);
  return m;
}

nlohmann::json meanStdJson(const MeanStd& m) {
  return {{"mean", m.mean}, {"std", m.std}, {"n", m.n}, {"ci95", intervalJson(m.ci95)}};
}

LeaderboardSummary summarise(const std::vector<RouteLog>& routes) {
  LeaderboardSummary s;
  std::vector<double> ds, rc, ip;
  std::map<std::string, int> counts;
  for (const auto& r : routes) {
    s.routes.push_back(scoreRoute(r));
    ds.push_back(s.routes.back().driving_score);
    rc.push_back(s.routes.back().route_completion);
    ip.push_back(s.routes.back().infraction_penalty);
    s.km_driven += r.distance_completed_m / 1000.0;
    for (const auto& inf : r.infractions) counts[inf.type]++;
  }
  s.driving_score = meanStd(ds);
  s.route_completion = meanStd(rc);
  s.infraction_penalty = meanStd(ip);
  for (const auto& [name, c] : infractionTypes())
    s.infractions_per_km[name] = s.km_driven > 0 ? counts[name] / s.km_driven : 0.0;
  return s;
}

std::vector<RouteLog> parseRouteLog(const std::string& text, const std::string& name) {
  std::vector<RouteLog> out;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = name + " line " + std::to_string(n);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const std::exception& e) {
      throw InputError(where + ": not JSON (" + e.what() + ")");
    }
    if (!j.is_object()) throw InputError(where + ": expected a JSON object per line");
    auto number = [&](const char* key) {
      if (!j.contains(key) || !j[key].is_number())
        throw InputError(where + ": '" + key +
                         "' must be a number (keys: route_length_m, distance_completed_m, "
                         "outside_lanes_m, status, infractions)");
      const double v = j[key].get<double>();
      if (!std::isfinite(v) || v < 0)
        throw InputError(where + ": '" + key + "' must be finite and >= 0");
      return v;
    };
    RouteLog r;
    r.route_length_m = number("route_length_m");
    r.distance_completed_m = number("distance_completed_m");
    r.outside_lanes_m = number("outside_lanes_m");
    if (!j.contains("status") || !j["status"].is_string() ||
        (j["status"] != "completed" && j["status"] != "failed"))
      throw InputError(where + ": 'status' must be \"completed\" or \"failed\"");
    r.completed = j["status"] == "completed";
    if (r.route_length_m <= 0) throw InputError(where + ": 'route_length_m' must be > 0");
    if (r.outside_lanes_m > r.distance_completed_m + 1e-9)
      throw InputError(where + ": 'outside_lanes_m' exceeds 'distance_completed_m'");
    if (j.contains("infractions")) {
      if (!j["infractions"].is_array()) throw InputError(where + ": 'infractions' must be a list");
      for (const auto& f : j["infractions"]) {
        if (!f.is_object() || !f.contains("type") || !f["type"].is_string())
          throw InputError(where + ": each infraction needs a 'type'");
        Infraction inf;
        inf.type = f["type"].get<std::string>();
        bool known = false;
        for (const auto& [t, c] : infractionTypes()) known = known || t == inf.type;
        if (!known)
          throw InputError(where + ": unknown infraction type '" + inf.type +
                           "'; valid: " + validInfractionTypes());
        if (f.contains("t")) {
          if (!f["t"].is_number() || !std::isfinite(f["t"].get<double>()))
            throw InputError(where + ": infraction 't' must be a finite number");
          inf.t = f["t"].get<double>();
        }
        r.infractions.push_back(inf);
      }
    }
    out.push_back(std::move(r));
  }
  if (out.empty()) throw InputError(name + ": no routes in the log");
  return out;
}

}  // namespace dt
