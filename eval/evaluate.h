// Runs agents over a suite: every (town, weather, route) entry, each
// repetition, every agent on the identical episode (same route, same seeds),
// through the one Episode loop with the route monitor and the reward as sinks.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/leaderboard.h"
#include "eval/suites.h"

namespace dt {

struct EpisodeRecord {
  std::string agent, town, weather;
  int repetition = 0;
  uint64_t route_seed = 0;
  RouteLog log;
  RouteScore score;
  double reward = 0, normalized_reward = 0;
  uint64_t ticks = 0;
  double wall_s = 0;
  std::string end_reason;
  int parked = 0;                  // standing cars placed on the route
  int vehicles = 0, walkers = 0;   // traffic
  std::vector<double> plan_times;  // s, each OMPL plan the agent made
};

struct AgentSummary {
  std::string agent;
  int episodes = 0;
  MeanStd driving_score, route_completion, infraction_penalty, reward,
      normalized_reward;  // over repetitions
  std::map<std::string, double> infractions_per_km;
  double km_driven = 0, step_hz = 0;
};

// Agent specs: expert:<planner>. Throws InputError for unknown specs.
std::vector<std::string> parseAgentSpecs(const std::string& specs);
std::vector<EpisodeRecord> evaluate(const Suite& suite, const std::vector<std::string>& agents,
                                    int repetitions);
std::vector<AgentSummary> summariseAgents(const std::vector<EpisodeRecord>& eps, int repetitions);

nlohmann::json episodeJson(const EpisodeRecord& e);
nlohmann::json summaryJson(const std::string& suite, const std::vector<AgentSummary>& s);
std::string summaryMarkdown(const std::string& suite, const std::vector<AgentSummary>& s);

}  // namespace dt
