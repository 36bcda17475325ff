// dreamtown: the command line. Parses flags, calls a command, maps errors to
// exit codes (0 ok, 2 bad usage or input, 1 runtime failure).
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <memory>
#include <utility>
#include <vector>

#include "app/commands.h"
#include "app/python_run.h"
#include "world/towns/town_map.h"
#include "world/util/input_error.h"
#include "world/util/io.h"

namespace {

// The subcommands parsed: each registers its flags into arguments it owns and
// says what runs when it is the one given.
class Commands {
 public:
  void add(CLI::App* sub, std::function<int()> run) { all_.emplace_back(sub, std::move(run)); }
  // The exit code of the subcommand given; 2 when none matched.
  int runGiven() const {
    for (const auto& [sub, run] : all_)
      if (*sub) return run();
    return 2;
  }

 private:
  std::vector<std::pair<CLI::App*, std::function<int()>>> all_;
};

void addList(CLI::App& app, Commands& cmds) {
  auto* list =
      app.add_subcommand("list", "list towns, weathers, vehicle blueprints and other registries");
  auto a = std::make_shared<std::pair<std::string, std::string>>();
  list->add_option(
          "what", a->first,
          "towns | weathers | styles | blueprints | rigs | planners | agents | suites | presets")
      ->required();
  list->add_option("--json", a->second, "write {\"items\": [...]} to FILE");

  cmds.add(list, [a] { return dt::app::listItems(a->first, a->second); });
}

void addTown(CLI::App& app, Commands& cmds) {
  auto* town =
      app.add_subcommand("town", "generate a town: its figures as JSON and a top-down map PNG");
  struct Args {
    std::string name, seed, map, json, xodr;
    dt::MapOptions map_opt;
  };
  auto a = std::make_shared<Args>();
  town->add_option("--town", a->name,
                   "named town (see `list towns`), a style, STYLE:SEED, or an OpenDRIVE PATH.xodr")
      ->required();
  town->add_option("--seed", a->seed, "generation seed (overrides the named town's own)");
  town->add_option("--map", a->map, "write the map to FILE.png");
  town->add_option("--json", a->json, "write the town's figures to FILE");
  town->add_option("--xodr", a->xodr, "write the town as OpenDRIVE 1.6 to FILE.xodr");
  town->add_option("--map-scale", a->map_opt.pixels_per_metre, "map pixels per metre")
      ->capture_default_str()
      ->check(CLI::Range(0.2, 20.0));
  town->add_option("--map-region", a->map_opt.region, "map window in metres: XMIN YMIN XMAX YMAX")
      ->expected(4);

  cmds.add(town, [a] {
    return dt::app::townCommand(a->name, a->seed, a->map, a->json, a->map_opt, a->xodr);
  });
}

void addBenchSim(CLI::App& bench, Commands& cmds) {
  auto* bsim =
      bench.add_subcommand("sim", "world ticks/s against raw Bullet stepping the same bodies");
  auto bs = std::make_shared<dt::app::BenchSimArgs>();
  bsim->add_option("--town", bs->o.town, "town to drive in")->capture_default_str();
  bsim->add_option("--weather", bs->o.weather, "weather preset (see `list weathers`)")
      ->capture_default_str();
  bsim->add_option("--vehicles", bs->o.vehicles, "traffic vehicles beside the ego")
      ->capture_default_str()
      ->check(CLI::Range(0, 2000));
  bsim->add_option("--walkers", bs->o.walkers, "walkers")
      ->capture_default_str()
      ->check(CLI::Range(0, 5000));
  bsim->add_option("--ticks", bs->o.ticks, "timed ticks")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  bsim->add_option("--substeps", bs->o.substeps, "physics substeps per 0.1 s tick")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  bsim->add_option("--json", bs->json, "write the figures to FILE");

  cmds.add(bsim, [bs] { return dt::app::benchSim(*bs); });
}

void addBenchSoak(CLI::App& bench, Commands& cmds) {
  auto* soak = bench.add_subcommand(
      "soak", "episodes back to back in one process: resident memory and step rate over time");
  auto a = std::make_shared<dt::app::BenchSoakArgs>();
  soak->add_option("--episodes", a->o.episodes,
                   "at least this many (whole suite entries, repetition after repetition)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  soak->add_option("--suite", a->o.suite, "the suite whose entries are driven in turn")
      ->capture_default_str();
  soak->add_option("--agent", a->o.agent, "the agent (as eval's --agent)")->capture_default_str();
  soak->add_option("--max-seconds", a->o.max_seconds,
                   "end every episode after this many simulated seconds (default: the suite's)")
      ->check(CLI::PositiveNumber);
  soak->add_option("--json", a->json, "write the figures to FILE");
  cmds.add(soak, [a] { return dt::app::benchSoak(*a); });
}

void addBenchFork(CLI::App& bench, Commands& cmds) {
  auto* fork = bench.add_subcommand(
      "fork", "time to fork an episode at ticks 10, 300, 1000 against one tick of it");
  auto a = std::make_shared<dt::app::BenchForkArgs>();
  fork->add_option("--suite", a->o.suite, "the suite whose first entry's scene is forked")
      ->capture_default_str();
  fork->add_option("--repeats", a->o.repeats, "forks timed at each tick (the median is kept)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  fork->add_option("--json", a->json, "write the figures to FILE");
  cmds.add(fork, [a] { return dt::app::benchFork(*a); });
}

void addBenchRender(CLI::App& bench, Commands& cmds) {
  auto* brender =
      bench.add_subcommand("render", "rig frames/s against a bare draw of the same triangles");
  auto br = std::make_shared<dt::app::BenchRenderArgs>();
  brender->add_option("--rig", br->rig, "camera rig")->capture_default_str();
  brender->add_option("--town", br->town, "town")->capture_default_str();
  brender->add_option("--weather", br->weather, "weather preset")->capture_default_str();
  brender->add_option("--frames", br->frames, "timed frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  brender->add_option("--json", br->json, "write the figures to FILE");

  cmds.add(brender, [br] { return dt::app::benchRender(*br); });
}

void addBenchPython(CLI::App& bench, Commands& cmds) {
  auto* bpy = bench.add_subcommand(
      "python",
      "Env steps/s from a Python loop against the C++ loop on the same episode "
      "(options: bench python --help)");
  bpy->prefix_command();  // everything after goes to python -m dreamtown.bench
  cmds.add(bpy, [bpy] { return dt::app::runPythonModule("dreamtown.bench", bpy->remaining()); });
}

void addBenchLearning(CLI::App& bench, Commands& cmds) {
  struct Args {
    std::string preset = "tiny", json, precision;
    int threads = 0, infer_threads = 1;
  };
  auto a = std::make_shared<Args>();
  auto* btrain = bench.add_subcommand(
      "train", "training samples/s and model FLOP/s against a large matmul in the same run");
  btrain->add_option("--preset", a->preset, "model preset (see `list presets`)")
      ->capture_default_str();
  btrain->add_option("--json", a->json, "write the figures to FILE");
  btrain->add_option("--threads", a->threads, "torch threads (0: every core)")
      ->check(CLI::NonNegativeNumber);
  btrain->add_option("--precision", a->precision,
                     "fp32 or bf16 (default: the preset's); bf16 also times fp32 in the same run");
  auto* binfer = bench.add_subcommand(
      "infer", "one recurrent step against recomputing the sequence (reset), batch 1");
  binfer->add_option("--preset", a->preset, "model preset (see `list presets`)")
      ->capture_default_str();
  binfer->add_option("--json", a->json, "write the figures to FILE");
  binfer
      ->add_option("--threads", a->infer_threads,
                   "torch threads (0: every core; MilePolicy drives on libtorch's default, one)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  cmds.add(btrain, [a] {
    return dt::app::benchTrainCommand(a->preset, a->json, a->threads, a->precision);
  });
  cmds.add(binfer,
           [a] { return dt::app::benchInferCommand(a->preset, a->json, a->infer_threads); });
}

void addRender(CLI::App& app, Commands& cmds) {
  auto* render =
      app.add_subcommand("render", "render a rig's cameras, BEV labels and route map for one tick");
  auto ra = std::make_shared<dt::app::RenderArgs>();
  render->add_option("--town", ra->town, "town (see `list towns`)")->capture_default_str();
  render->add_option("--weather", ra->weather, "weather preset (see `list weathers`)")
      ->capture_default_str();
  render->add_option("--rig", ra->rig, "camera rig (see `list rigs`) or a rig YAML file")
      ->capture_default_str();
  render->add_option("--seed", ra->seed, "the episode's seed (route, traffic, weather jitter)")
      ->capture_default_str();
  render->add_option("--ticks", ra->ticks, "ticks to simulate before the frame")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  render->add_option("--vehicles", ra->vehicles, "traffic vehicles beside the ego")
      ->capture_default_str()
      ->check(CLI::Range(0, 2000));
  render->add_option("--walkers", ra->walkers, "walkers")
      ->capture_default_str()
      ->check(CLI::Range(0, 5000));
  render->add_option("--out", ra->out, "output directory")->required();
  cmds.add(render, [ra] { return dt::app::renderCommand(*ra); });
}

void addEval(CLI::App& app, Commands& cmds) {
  auto* ev =
      app.add_subcommand("eval", "drive agents over a suite, scored like CARLA's leaderboard");
  auto ea = std::make_shared<dt::app::EvalArgs>();
  ev->add_option("--agent", ea->agents, "agent spec(s), comma separated (see `list agents`)")
      ->required();
  ev->add_option("--suite", ea->r.suite,
                 "smoke, train, test, train-short, test-short, mile, grid or a suite YAML file")
      ->required();
  ev->add_option("--repetitions", ea->r.repetitions, "repetitions per route")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  ev->add_option("--out", ea->r.out, "write episodes.jsonl, summary.json and summary.md to DIR");
  ev->add_flag("--grid", ea->r.grid,
               "run the suite's routes over the generalisation grid: training / held-out towns x "
               "training / test weathers (tt, tn, nt, nn)");
  ev->add_option("--traffic", ea->r.traffic, "with --grid or --suite grid: empty, regular or dense")
      ->capture_default_str();
  ev->add_option("--parked-per-km", ea->r.parked_per_km,
                 "with --grid or --suite grid: parked cars a km of route")
      ->check(CLI::Range(0, 50));
  ev->add_option(
        "--shard", ea->shard,
        "I/N: run only shard I of N, every agent's share of it (merge with score --summary)")
      ->capture_default_str();
  ev->add_option("--json", ea->json, "write the summary JSON to FILE");
  ev->add_flag("--video", ea->r.video,
               "an MP4 per episode in --out DIR/videos (cameras, BEV, belief, route, control)");
  ev->add_flag("--bev-iou", ea->r.bev_iou,
               "learned agents: IoU of the decoded BEV against the ground truth, every tick");

  cmds.add(ev, [ea] { return dt::app::evalCommand(*ea); });
}

void addImagine(CLI::App& app, Commands& cmds) {
  auto* im = app.add_subcommand(
      "imagine", "score a world model's imagined futures against forked, driven branches");
  auto a = std::make_shared<dt::app::ImagineArgs>();
  im->add_option(
        "--agent", a->agents,
        "agent spec(s) with a world model (mile:...), and the reference models oracle:, blind:")
      ->required();
  im->add_option("--suite", a->r.suite, "a suite name or YAML file (as eval's)")
      ->capture_default_str();
  im->add_option("--every", a->r.every_s, "simulated seconds between forks")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  im->add_option("--horizon", a->r.horizon, "model steps each branch is driven and imagined")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  im->add_option("--branches", a->branches, "comma separated: own,expert,brake,keep,left,right")
      ->capture_default_str();
  im->add_option("--repetitions", a->r.repetitions, "repetitions per route")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  im->add_option("--out", a->r.out, "write the IoU chart and one fork's BEVs to DIR");
  im->add_option("--json", a->json, "write the figures to FILE");
  cmds.add(im, [a] { return dt::app::imagineCommand(*a); });
}

void addEvalBev(CLI::App& app, Commands& cmds) {
  auto* evb = app.add_subcommand(
      "eval-bev", "offline BEV IoU of a run: observed frames, then imagined futures");
  struct Args {
    dt::BevEvalOptions opt;
    std::string agent, json;
  };
  auto a = std::make_shared<Args>();
  evb->add_option("--agent", a->agent, "mile:RUN/checkpoints/last.pt")->required();
  evb->add_option("--data", a->opt.data, "a dataset (held-out towns and weathers)")->required();
  evb->add_option("--context", a->opt.context, "observed steps")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  evb->add_option("--horizon", a->opt.horizon, "imagined steps")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  evb->add_option("--sequences", a->opt.max_sequences, "sequences evaluated")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  evb->add_flag("--ceiling", a->opt.ceiling,
                "also score the perfect lift: the cameras' own classes and depth at the model's "
                "image size, splatted into the lifted grid (docs/evaluation.md)");
  evb->add_option("--json", a->json, "write the figures to FILE");

  cmds.add(evb, [a] { return dt::app::evalBevCommand(a->agent, a->opt, a->json); });
}

void addCollect(CLI::App& app, Commands& cmds) {
  auto* col =
      app.add_subcommand("collect", "record expert episodes (cameras, labels, actions) as HDF5");
  auto ca = std::make_shared<dt::app::CollectArgs>();
  col->add_option("--towns", ca->towns,
                  "comma-separated towns (named, a style or STYLE:SEED), or train")
      ->capture_default_str();
  col->add_option("--weathers", ca->weathers, "comma-separated weathers, or train")
      ->capture_default_str();
  col->add_option("--episodes", ca->o.episodes, "episodes in the dataset")
      ->required()
      ->check(CLI::Range(1, 10000000));
  col->add_option("--out", ca->o.out, "dataset directory")->required();
  col->add_option("--rig", ca->o.rig, "camera rig (see `list rigs`)")->capture_default_str();
  col->add_option("--planner", ca->o.planner, "the expert's planner (see `list planners`)")
      ->capture_default_str();
  col->add_option("--seed", ca->o.seed, "dataset seed")->capture_default_str();
  col->add_option("--shard", ca->shard, "I/N: this process takes episodes k with k % N == I")
      ->capture_default_str();
  col->add_option("--max-ticks", ca->o.max_ticks, "ticks per episode at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  col->add_flag("--all-agents", ca->o.all_agents,
                "also record every traffic vehicle (an expert) with its own rig, one file per "
                "route");
  col->add_option("--steer-noise", ca->o.steer_noise,
                  "share of the ego's driving under steering impulses (the recorded action "
                  "stays the expert's; 0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  col->add_option(
      "--learner", ca->o.learner,
      "DAgger: a learned driver (mile:RUN/checkpoints/last.pt) drives part of the time; "
      "the recorded action stays the expert's");
  col->add_option("--learner-share", ca->o.learner_share,
                  "with --learner: expected share of the ego's ticks it drives, in 2-6 s segments")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  col->add_option("--learner-takeover", ca->o.learner_takeover_m,
                  "with --learner: the expert takes over when something in the learner's path "
                  "is nearer than this many metres (plus 1 s at its speed), bumper to bumper; "
                  "0 = never")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 30.0));
  col->add_option("--branches", ca->o.branches,
                  "counterfactual branches at each fork (brake, left, right, keep, then "
                  "sampled), each its own file linked to its parent; 0 = none")
      ->capture_default_str()
      ->check(CLI::Range(0, 16));
  col->add_option("--branch-horizon", ca->o.branch_horizon_s,
                  "with --branches: seconds each branch drives its own actions")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10.0));
  col->add_option("--branch-every", ca->o.branch_every_s,
                  "with --branches: seconds of the episode between forks")
      ->capture_default_str();
  col->add_option("--branch-lead", ca->o.branch_lead_s,
                  "with --branches: seconds of the parent's own driving each branch starts "
                  "with (its first frames are the parent's)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  col->add_option("--vehicles", ca->o.scene.vehicles,
                  "traffic vehicles in every episode (default: 20-40, drawn per episode; the "
                  "test suite has 40)")
      ->check(CLI::Range(0, 300));
  col->add_option("--walkers", ca->o.scene.walkers,
                  "walkers in every episode (default: 20-60, drawn per episode; test: 60)")
      ->check(CLI::Range(0, 500));
  col->add_option("--parked-per-km", ca->o.scene.parked_per_km,
                  "parked cars a km of route in every episode (default: 0-2, drawn per "
                  "episode; test: 2)")
      ->check(CLI::Range(0, 50));
  col->add_option("--parked-every", ca->o.scene.parked_every_m,
                  "instead of --parked-per-km: a parked car about every M metres of route "
                  "(0.75-1.25 M apart), so that short episodes meet several")
      ->check(CLI::Range(10.0, 1000.0));
  col->add_option("--min-usable-s", ca->o.min_usable_s,
                  "discard an episode with fewer usable seconds after cleaning")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  col->add_option("--json", ca->json, "write the figures to FILE");

  cmds.add(col, [ca] { return dt::app::collectCommand(*ca); });
}

void addTrain(CLI::App& app, Commands& cmds) {
  auto* tr = app.add_subcommand("train", "train MILE offline on a collected dataset");
  auto ta = std::make_shared<dt::TrainOptions>();
  tr->add_option("--data", ta->data,
                 "dataset directory (holds manifest.json), or a comma list of them")
      ->required();
  tr->add_option("--preset", ta->preset,
                 "tiny, full, an ablation (single_frame, no_3d, no_kl, no_segmentation), a YAML "
                 "file, or a comma list applied left to right")
      ->capture_default_str();
  tr->add_option("--out", ta->out, "run directory")->required();
  auto* tsteps = tr->add_option("--steps", ta->steps, "optimiser steps (default: the preset's)")
                     ->check(CLI::Range(int64_t{1}, int64_t{1} << 40));
  tr->add_option("--minutes", ta->minutes, "wall-clock budget; the schedule fits it")
      ->check(CLI::PositiveNumber)
      ->excludes(tsteps);
  tr->add_option("--stop-after", ta->stop_after,
                 "checkpoint and stop after this many steps (a time slice; --resume goes on)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 40));
  auto* tresume =
      tr->add_flag("--resume", ta->resume, "continue the run in --out from its last checkpoint");
  tr->add_option("--init", ta->init,
                 "start from the weights of another run (RUN/checkpoints/last.pt, same model "
                 "sizes); the optimiser and the schedule start afresh")
      ->excludes(tresume);
  tr->add_option("--set", ta->overrides, "key=value override of the config (repeatable)");
  tr->add_option("--log-every", ta->log_every, "steps between metrics lines")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  tr->add_option("--checkpoint-every", ta->checkpoint_every, "steps between checkpoints")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  tr->add_option("--picture-every", ta->picture_every, "steps between BEV pictures (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  tr->add_option("--held-out", ta->held_out,
                 "datasets (DIR[,DIR]) never trained on: their loss at every checkpoint, in "
                 "RUN/held_out.jsonl and the curves");
  tr->add_option("--held-out-batches", ta->held_out_batches,
                 "batches of the held-out data measured each time (the same ones)")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  tr->add_option("--threads", ta->threads,
                 "torch threads (0: the machine's cores over the ranks; 1 runs two trainings "
                 "side by side on 2 cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));

  cmds.add(tr, [ta] { return dt::app::trainCommand(*ta); });

  auto* ex = app.add_subcommand(
      "export-model",
      "a run's weights alone (no optimiser state) beside its config.yaml and dataset.json, in "
      "the layout mile: loads (models/ in the repository)");
  auto ck = std::make_shared<std::pair<std::string, std::string>>();
  ex->add_option("--checkpoint", ck->first, "RUN/checkpoints/last.pt")->required();
  ex->add_option("--out", ck->second, "model directory (e.g. models/NAME)")->required();
  cmds.add(ex, [ck] { return dt::app::exportModelCommand(ck->first, ck->second); });
}

void addDataset(CLI::App& app, Commands& cmds) {
  auto* ds = app.add_subcommand("dataset", "check or describe a collected dataset");
  ds->require_subcommand(1);
  struct Args {
    std::string dir, json, plots;
  };
  auto a = std::make_shared<Args>();
  auto* dverify = ds->add_subcommand(
      "verify", "open every episode: hashes, schema, shapes, NaN (exit 1 when any is bad)");
  dverify->add_option("dir", a->dir, "dataset directory (holds manifest.json)")->required();
  dverify->add_option("--json", a->json, "write {ok, episodes, frames, bad} to FILE");
  auto* dstats = ds->add_subcommand(
      "stats", "frames per town / weather, BEV class frequencies, action histograms");
  dstats->add_option("dir", a->dir, "dataset directory (holds manifest.json)")->required();
  dstats->add_option("--json", a->json, "write the figures to FILE");
  dstats->add_option("--plots", a->plots,
                     "charts into DIR: stats.png and stats.svg, with their figures in stats.json");

  cmds.add(dverify, [a] { return dt::app::datasetVerify(a->dir, a->json); });
  cmds.add(dstats, [a] { return dt::app::datasetStatsCommand(a->dir, a->json, a->plots); });
}

void addScore(CLI::App& app, Commands& cmds) {
  auto* score = app.add_subcommand(
      "score", "leaderboard figures recomputed from infraction logs (JSONL); shards merged");
  auto a = std::make_shared<dt::app::ScoreArgs>();
  score->add_option("--log", a->logs, "episodes.jsonl: one route per line (several: shards)")
      ->required();
  score->add_option("--json", a->json, "write the figures to FILE");
  score->add_option("--summary", a->summary,
                    "write eval's summary JSON of the logs' episodes (shards merged: the same "
                    "as one unsharded eval --json)");

  cmds.add(score, [a] { return dt::app::scoreCommand(*a); });
}

void addPlot(CLI::App& app, Commands& cmds) {
  auto* plot = app.add_subcommand(
      "plot",
      "charts (PNG and SVG) drawn again from a run's, an evaluation's or a dataset's files");
  struct Args {
    std::vector<std::string> paths;
    std::string out;
  };
  auto a = std::make_shared<Args>();
  plot->add_option("path", a->paths,
                   "a training run, an eval --out folder, a summary JSON (eval --json, score "
                   "--summary) or a dataset stats JSON")
      ->required();
  plot->add_option("--out", a->out, "write the charts into DIR (default: beside each path)");
  cmds.add(plot, [a] { return dt::app::plotCommand(a->paths, a->out); });
}

void addCompare(CLI::App& app, Commands& cmds) {
  auto* cmp = app.add_subcommand(
      "compare", "two evaluations of the same episodes, paired: differences with ci95 and p");
  auto a = std::make_shared<dt::app::CompareArgs>();
  cmp->add_option("--log", a->logs, "episodes.jsonl of a, then of b (eval --out)")
      ->required()
      ->expected(2);
  cmp->add_option("--agent-a", a->agent_a, "the agent of log a, when it holds several");
  cmp->add_option("--agent-b", a->agent_b, "the agent of log b, when it holds several");
  cmp->add_option("--json", a->json, "write the comparison to FILE");
  cmds.add(cmp, [a] { return dt::app::compareCommand(*a); });
}

void addDemo(CLI::App& app, Commands& cmds) {
  auto* demo = app.add_subcommand("demo",
                                  "the main job on embedded defaults: collect, train MILE tiny, "
                                  "evaluate it against the expert");
  struct Args {
    std::string out = "out/demo", json, reference;
    double minutes = 20;
  };
  auto a = std::make_shared<Args>();
  demo->add_option("--out", a->out, "output directory")->capture_default_str();
  demo->add_option("--minutes", a->minutes, "time budget")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  demo->add_option("--json", a->json, "write the summary JSON to FILE");
  demo->add_option("--reference", a->reference,
                   "a trained checkpoint scored beside the fresh run (default: the shipped "
                   "models/tiny-park10; none: left out)");

  cmds.add(demo, [a] { return dt::app::demo(a->out, a->minutes, a->json, a->reference); });
}

}  // namespace

int main(int argc, char** argv) {
  // glibc serves blocks above its (adaptive) mmap threshold with mmap and
  // gives freed heap tops back to the system, so a model step that frees and
  // reallocates its multi-megabyte activations page-faults them in again on
  // every call (bench train 6.5-7.6 samples/s so, 12.8 with the memory kept;
  // bench infer's reset step 29 Hz, 53-58 Hz; the same minutes, docs/
  // training.md). Keep it: blocks up to 32 MB (glibc's ceiling) from the
  // heap, and up to 1 GB of free heap kept.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{"dreamtown: a headless driving testbed for learning to drive with world models"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(DT_VERSION));
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  Commands cmds;
  addList(app, cmds);
  addTown(app, cmds);
  auto* bench = app.add_subcommand("bench", "benchmarks with a baseline measured in the same run");
  bench->require_subcommand(1);
  addBenchSim(*bench, cmds);
  addBenchSoak(*bench, cmds);
  addBenchFork(*bench, cmds);
  addRender(app, cmds);
  addBenchRender(*bench, cmds);
  addBenchLearning(*bench, cmds);
  addBenchPython(*bench, cmds);
  addEval(app, cmds);
  addImagine(app, cmds);
  addEvalBev(app, cmds);
  addCollect(app, cmds);
  addTrain(app, cmds);
  addDataset(app, cmds);
  addScore(app, cmds);
  addPlot(app, cmds);
  addCompare(app, cmds);
  addDemo(app, cmds);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "dreamtown: " << e.what() << " (see --help)\n";
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  try {
    // Output paths checked before any work: a job must not fail at its end
    // for want of a place to write its figures.
    for (CLI::App* sub = &app;;) {
      const auto given = sub->get_subcommands();
      if (given.empty()) break;
      sub = given.front();
      for (const CLI::Option* o : sub->get_options()) {
        if (o->count() == 0 || o->results().empty()) continue;
        const std::string& value = o->results().front();
        if (o->get_name() == "--json") dt::prepareOutputFile(value, "--json");
        if (o->get_name() == "--out") dt::prepareOutputDir(value, "--out", false);
      }
    }
    return cmds.runGiven();
  } catch (const dt::InputError& e) {
    std::cerr << "dreamtown: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dreamtown: error: " << e.what() << "\n";
    return 1;
  }
}
