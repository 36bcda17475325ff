// The subcommands of `dreamtown`. Each returns the process exit code.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "agents/collect/collect.h"
#include "app/bridge/eval_run.h"
#include "bench/fork_bench.h"
#include "bench/sim_bench.h"
#include "bench/soak.h"
#include "eval/imagine.h"
#include "learning/bev_eval.h"
#include "learning/trainer.h"
#include "world/towns/town_map.h"

namespace dt::app {

int listItems(const std::string& what, const std::string& json_path);
int townCommand(const std::string& town, const std::string& seed, const std::string& map_path,
                const std::string& json_path, const MapOptions& map,
                const std::string& xodr_path = "");
// Each command's flags bind straight into the options or request of the layer
// that does the work (`o`, `r`); what is left is the command's own (files to
// write, specs parsed into the request).
struct BenchSimArgs {
  SimBenchOptions o;
  std::string json;
};
int benchSim(const BenchSimArgs& a);
struct BenchSoakArgs {
  SoakOptions o;
  std::string json;
};
int benchSoak(const BenchSoakArgs& a);
struct BenchForkArgs {
  ForkBenchOptions o;
  std::string json;
};
int benchFork(const BenchForkArgs& a);
struct RenderArgs {
  std::string town = "Harbor", weather = "ClearNoon", rig = "front", seed = "1", out;
  int ticks = 20, vehicles = 30, walkers = 30;
};
int renderCommand(const RenderArgs& a);
struct BenchRenderArgs {
  std::string rig = "front", town = "Harbor", weather = "ClearNoon", json;
  int frames = 200;
};
int benchRender(const BenchRenderArgs& a);
struct EvalArgs {
  EvalRequest r;  // but its agents and shard, parsed from these
  std::string agents, shard = "0/1", json;
};
int evalCommand(const EvalArgs& a);
struct ImagineArgs {
  ImagineRequest r;  // but its agents and branches, parsed from these
  std::string agents, branches = "own,expert,brake,keep,left,right", json;
};
int imagineCommand(const ImagineArgs& a);
int evalBevCommand(const std::string& agent, BevEvalOptions o, const std::string& json_path);
struct CollectArgs {
  CollectOptions o;  // but its towns, weathers and shard, parsed from these
  std::string towns = "train", weathers = "train", shard = "0/1", json;
};
int collectCommand(const CollectArgs& a);
int datasetVerify(const std::string& dir, const std::string& json_path);
int datasetStatsCommand(const std::string& dir, const std::string& json_path,
                        const std::string& plots_dir);
int trainCommand(const TrainOptions& o);
int exportModelCommand(const std::string& checkpoint, const std::string& out);
int benchTrainCommand(const std::string& preset, const std::string& json_path, int threads = 0,
                      const std::string& precision = "");
int benchInferCommand(const std::string& preset, const std::string& json_path, int threads = 0);
struct ScoreArgs {
  std::vector<std::string> logs;
  std::string json, summary;
};
int scoreCommand(const ScoreArgs& a);

// `plot PATH... [--out DIR]`: the charts of training runs, evaluations and
// dataset statistics drawn again from their files (PNG and SVG).
int plotCommand(const std::vector<std::string>& paths, const std::string& out);
struct CompareArgs {
  std::vector<std::string> logs;  // a, b
  std::string agent_a, agent_b, json;
};
int compareCommand(const CompareArgs& a);
// `reference`: a checkpoint scored beside the fresh run (empty: the shipped
// models/tiny-park10; "none": left out).
int demo(const std::string& out_dir, double minutes, const std::string& json_path,
         std::string reference = "");

// Writes pretty JSON atomically (X.partial, then rename).
void writeJson(const std::string& path, const nlohmann::json& j);

}  // namespace dt::app
