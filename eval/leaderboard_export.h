// Evaluation results in the CARLA Leaderboard 1.0's own results-JSON layout
// (what its statistics manager writes: `_checkpoint` with one record per
// route and the global record, `values` and `labels`), so that tools that
// read leaderboard results read ours. One file per agent.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace dt {

// The results of `agent`'s episodes (in `eps`), and its summary for the
// global record (scores: DS, RC, IP; infractions per km driven).
nlohmann::json leaderboardResults(const std::vector<EpisodeRecord>& eps, const AgentSummary& s);

// Writes DIR/leaderboard/<k>_<agent>.json for each agent k of `summaries`
// (characters other than letters, digits, '-' and '.' in the name become '_').
void writeLeaderboardResults(const std::string& dir, const std::vector<EpisodeRecord>& eps,
                             const std::vector<AgentSummary>& summaries);

}  // namespace dt
