#include "eval/leaderboard_export.h"

#include <cctype>
#include <cstdio>
#include <filesystem>
#include <map>

#include "agents/monitors.h"
#include "world/util/io.h"
#include "world/world.h"

namespace dt {

namespace {

// Our infraction types as the leaderboard's record keys.
const char* recordKey(const std::string& type) {
  if (type == "collision_pedestrian") return "collisions_pedestrian";
  if (type == "collision_vehicle") return "collisions_vehicle";
  if (type == "collision_static") return "collisions_layout";
  if (type == "red_light") return "red_light";
  if (type == "stop_sign") return "stop_infraction";
  if (type == "route_deviation") return "route_dev";
  if (type == "timeout") return "route_timeout";
  if (type == "blocked") return "vehicle_blocked";
  return nullptr;
}

const std::vector<std::string>& recordKeys() {
  static const std::vector<std::string> k{
      "collisions_pedestrian", "collisions_vehicle",  "collisions_layout", "red_light",
      "stop_infraction",       "outside_route_lanes", "route_dev",         "route_timeout",
      "vehicle_blocked"};
  return k;
}

std::string fmt(const char* f, double a, double b = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b);
  return buf;
}

nlohmann::json record(const EpisodeRecord& e, size_t index) {
  nlohmann::json inf = nlohmann::json::object();
  for (const std::string& k : recordKeys()) inf[k] = nlohmann::json::array();
  for (const Infraction& i : e.log.infractions) {
    const char* key = recordKey(i.type);
    if (!key) continue;
    std::string msg = i.type + " at t=" + fmt("%.1f s", i.t);
    if (!i.with.empty()) msg += " with " + i.with;
    inf[key].push_back(msg);
  }
  if (e.log.outside_lanes_m > 0 && e.log.distance_completed_m > 0)
    inf["outside_route_lanes"].push_back(
        fmt("Agent went outside its route lanes for about %.3f meters (%.2f%% of the completed "
            "route)",
            e.log.outside_lanes_m, 100 * e.log.outside_lanes_m / e.log.distance_completed_m));
  std::string status = e.log.completed ? "Completed" : "Failed";
  if (!e.log.completed) {
    if (e.end_reason == "route deviation") status += " - Agent deviated from the route";
    if (e.end_reason == "blocked") status += " - Agent got blocked";
    if (e.end_reason == "timeout" || e.end_reason == kTickLimitReason)
      status += " - Agent timed out";
    if (e.end_reason == "agent error") status += " - Agent crashed: " + e.error;
  }
  return {{"route_id", e.town + "_" + e.weather + "_" + std::to_string(e.route_seed)},
          {"index", index},
          {"status", status},
          {"infractions", inf},
          {"scores",
           {{"score_route", e.score.route_completion},
            {"score_penalty", e.score.infraction_penalty},
            {"score_composed", e.score.driving_score}}},
          {"meta",
           {{"route_length", e.log.route_length_m},
            {"duration_game", static_cast<double>(e.ticks) * WorldConfig{}.tick_s},
            {"duration_system", e.wall_s},
            {"town", e.town},
            {"weather", e.weather},
            {"repetition", e.repetition},
            {"route_seed", e.route_seed}}}};
}

}  // namespace

nlohmann::json leaderboardResults(const std::vector<EpisodeRecord>& eps, const AgentSummary& s) {
  nlohmann::json records = nlohmann::json::array();
  std::map<std::string, double> counts;
  double km = 0;
  bool all_completed = true;
  for (const EpisodeRecord& e : eps) {
    if (e.agent != s.agent) continue;
    records.push_back(record(e, records.size()));
    for (const auto& [k, v] : records.back()["infractions"].items()) counts[k] += v.size();
    km += e.log.distance_completed_m / 1000;
    all_completed = all_completed && e.log.completed;
  }
  // Infractions per km driven, as our summary's (off-road: metres per km).
  nlohmann::json per_km = nlohmann::json::object();
  for (const std::string& k : recordKeys())
    per_km[k] = k == "outside_route_lanes" ? s.infractions_per_km.at("off_road")
                                           : counts[k] / std::max(km, 1e-9);
  const nlohmann::json global = {
      {"route_id", -1},
      {"index", -1},
      {"status", all_completed ? "Completed" : "Failed"},
      {"infractions", per_km},
      {"scores",
       {{"score_route", s.route_completion.mean},
        {"score_penalty", s.infraction_penalty.mean},
        {"score_composed", s.driving_score.mean}}},
      {"scores_std_dev",
       {{"score_route", s.route_completion.std},
        {"score_penalty", s.infraction_penalty.std},
        {"score_composed", s.driving_score.std}}},
      {"meta", {{"agent", s.agent}, {"episodes", s.episodes}, {"km_driven", s.km_driven}}}};
  const std::vector<std::string> labels{"Avg. driving score",       "Avg. route completion",
                                        "Avg. infraction penalty",  "Collisions with pedestrians",
                                        "Collisions with vehicles", "Collisions with layout",
                                        "Red lights infractions",   "Stop sign infractions",
                                        "Off-road infractions",     "Route deviations",
                                        "Route timeouts",           "Agent blocked"};
  nlohmann::json values = nlohmann::json::array({fmt("%.3f", s.driving_score.mean),
                                                 fmt("%.3f", s.route_completion.mean),
                                                 fmt("%.3f", s.infraction_penalty.mean)});
  for (const std::string& k : recordKeys()) values.push_back(fmt("%.3f", per_km[k].get<double>()));
  return {{"_checkpoint",
           {{"global_record", global},
            {"progress", {records.size(), records.size()}},
            {"records", records}}},
          {"entry_status", "Finished"},
          {"eligible", true},
          {"sensors", nlohmann::json::array()},
          {"labels", labels},
          {"values", values}};
}

void writeLeaderboardResults(const std::string& dir, const std::vector<EpisodeRecord>& eps,
                             const std::vector<AgentSummary>& summaries) {
  namespace fs = std::filesystem;
  const fs::path out = fs::path(dir) / "leaderboard";
  fs::create_directories(out);
  for (size_t k = 0; k < summaries.size(); ++k) {
    std::string name = summaries[k].agent;
    for (char& c : name)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '.') c = '_';
    const fs::path file = out / (std::to_string(k) + "_" + name + ".json");
    writeFileAtomic(file.string(), leaderboardResults(eps, summaries[k]).dump(2) + "\n");
  }
}

}  // namespace dt
