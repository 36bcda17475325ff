// `dreamtown compare`: two evaluations of the same episodes, paired. Each
// episode of one log is matched with the episode of the other on the same
// (town, weather, route seed, repetition); the mean difference of each figure
// comes with its 95 % bootstrap interval and a paired permutation p-value
// (eval/stats.h).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/stats.h"

namespace dt {

// One line of episodes.jsonl, as far as comparing needs.
struct EpisodeFigures {
  std::string agent, town, weather;
  uint64_t route_seed = 0;
  int repetition = 0;
  std::map<std::string, double> figures;  // driving_score, route_completion, ...
};

// The figures compared, in the order they are reported.
const std::vector<std::string>& comparedFigures();

// Parses episodes.jsonl (`eval --out`); throws InputError naming the file,
// the line and the field that is missing or wrong.
std::vector<EpisodeFigures> parseEpisodes(const std::string& text, const std::string& name);

struct Comparison {
  std::string agent_a, agent_b;
  size_t pairs = 0;
  std::map<std::string, PairedDifference> figures;  // b - a
};

// `agent_a` / `agent_b` pick an agent of a log holding several (empty: the
// log must hold one); a pooled agent's episodes go by their member (one
// checkpoint of the pool: `--agent-a mile:A --agent-b mile:B` compares two
// seeds of one pooled run). Throws InputError when the logs' episodes do not pair
// one to one, naming an episode that has no partner, or an agent that is not
// there.
Comparison compareEpisodes(const std::vector<EpisodeFigures>& a,
                           const std::vector<EpisodeFigures>& b, const std::string& agent_a = "",
                           const std::string& agent_b = "");

nlohmann::json comparisonJson(const Comparison& c);
std::string comparisonMarkdown(const Comparison& c);

}  // namespace dt
