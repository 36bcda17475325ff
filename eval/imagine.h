// `dreamtown imagine`: a world model's imagination scored against the
// futures the simulator drives (docs/evaluation.md, "Imagination against the
// branches"). The agent drives the suite's episodes as in `eval`; every
// `every_s` seconds, just after one of its model steps, the episode is forked
// into branches (own, expert, brake, keep, left, right), each driven
// `horizon` model steps in a copy of the episode; the model imagines the
// same action sequences from the same belief, without observing, and each
// imagined step's BEV is set beside the true one. The main episode goes on
// unchanged: its figures are eval's.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/evaluate.h"

namespace dt {

struct ImagineRequest {
  std::string suite = "test-short";
  std::vector<std::string> agents;  // parsed specs (parseAgentSpecs)
  int repetitions = 1;
  double every_s = 4.0;  // simulated seconds between forks
  int horizon = 10;      // model steps each branch is driven and imagined (<= 4 s)
  std::vector<std::string> branches = {"own", "expert", "brake", "keep", "left", "right"};
  double steer_step = 0.5;  // left / right: the steering held, minus / plus this
  std::string out;          // pictures: IoU against horizon, one fork's BEVs
  // Applies to every episode of the run (names, shards are eval's).
  EvalOutputs eval;
};

// The branch names `--branches` takes.
const std::vector<std::string>& imagineBranches();
// The IoU classes reported: road, lane_marking, vehicle, pedestrian, lights.
const std::vector<std::string>& imagineClasses();

// Throws InputError for a bad request (unknown branch, horizon out of range,
// an agent without a world model: it names the agents that have one).
nlohmann::json runImagine(const ImagineRequest& req, const LearnedAgents& learned);

}  // namespace dt
