// One evaluation run as `dreamtown eval` makes it, shared with Python's
// dreamtown.evaluate: the agents over a suite through eval/evaluate.h, then
// the summary JSON and, with an output folder, episodes.jsonl, summary.json,
// summary.md and the charts. A run into a folder an interrupted run of the
// same evaluation left resumes it.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/evaluate.h"
#include "world/util/chart.h"

namespace dt {
class MileDriver;
}

namespace dt::app {

// mile:RUN/checkpoints/last.pt[?mode=..&imagine=..]: one loaded model per
// spec, kept for the life of this object (the kinds refer to it).
class MileAgents {
 public:
  MileAgents();
  ~MileAgents();
  LearnedAgents kinds();

 private:
  std::shared_ptr<std::map<std::string, std::unique_ptr<MileDriver>>> drivers_;
};

struct EvalRequest {
  std::vector<std::string> agents;           // parsed specs (parseAgentSpecs)
  std::map<std::string, std::string> names;  // the name a spec gets in the results
  std::string suite, out;
  int repetitions = 3;
  bool video = false, bev_iou = false;
  int shard = 0, shards = 1;  // --shard I/N: the episodes of shard I (episodeShard)
  // --grid: the suite's route settings over the four cells (eval/suites.h),
  // at --traffic, with --parked-per-km when >= 0.
  bool grid = false;
  std::string traffic = "regular";
  int parked_per_km = -1;
  // mpirun: this rank's episodes in, every rank's (merged, in the unsharded
  // order) out on rank 0, nothing on the others, which then write nothing.
  std::function<std::vector<EpisodeRecord>(std::vector<EpisodeRecord>)> gather;
  // Under `out`, each finished episode is appended to this journal as it
  // ends (one per MPI rank: episodes.partial*.jsonl); a rerun with the same
  // `out` resumes from the journals, and a complete run replaces them with
  // episodes.jsonl.
  std::string journal = "episodes.partial.jsonl";
};

// Runs it and returns the summary JSON (`eval --json`); `markdown` gets the
// table. Null on an MPI rank other than 0.
nlohmann::json runEval(const EvalRequest& r, const LearnedAgents& kinds, std::string* markdown);

// The charts of a summary JSON (runEval's, or score --summary's) in `dir`:
// scores (driving score and route completion with their ci95 per grid cell
// or suite), infractions, and imagination when one checkpoint drove at two
// or more imagination ratios.
std::vector<Chart> evalCharts(const nlohmann::json& summary, const std::string& dir);

}  // namespace dt::app
