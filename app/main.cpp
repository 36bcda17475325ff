// dreamtown: the command line. Parses flags, calls a command, maps errors to
// exit codes (0 ok, 2 bad usage or input, 1 runtime failure).
#include <malloc.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <iostream>

#include "app/commands.h"
#include "world/town_catalog.h"
#include "world/town_map.h"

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

  // list
  auto* list =
      app.add_subcommand("list", "list towns, weathers, vehicle blueprints and other registries");
  std::string what, list_json;
  list->add_option(
          "what", what,
          "towns | weathers | styles | blueprints | rigs | planners | agents | suites | presets")
      ->required();
  list->add_option("--json", list_json, "write {\"items\": [...]} to FILE");

  // town
  auto* town =
      app.add_subcommand("town", "generate a town: its figures as JSON and a top-down map PNG");
  std::string town_name, town_seed, town_map, town_json;
  town->add_option("--town", town_name, "named town (see `list towns`), a style, or STYLE:SEED")
      ->required();
  town->add_option("--seed", town_seed, "generation seed (overrides the named town's own)");
  town->add_option("--map", town_map, "write the map to FILE.png");
  town->add_option("--json", town_json, "write the town's figures to FILE");
  dt::MapOptions map_opt;
  town->add_option("--map-scale", map_opt.pixels_per_metre, "map pixels per metre")
      ->capture_default_str()
      ->check(CLI::Range(0.2, 20.0));
  town->add_option("--map-region", map_opt.region, "map window in metres: XMIN YMIN XMAX YMAX")
      ->expected(4);

  // bench
  auto* bench = app.add_subcommand("bench", "benchmarks with a baseline measured in the same run");
  bench->require_subcommand(1);
  auto* bsim =
      bench->add_subcommand("sim", "world ticks/s against raw Bullet stepping the same bodies");
  dt::app::BenchSimArgs bs;
  bsim->add_option("--town", bs.town, "town to drive in")->capture_default_str();
  bsim->add_option("--weather", bs.weather, "weather preset (see `list weathers`)")
      ->capture_default_str();
  bsim->add_option("--vehicles", bs.vehicles, "vehicles driving")
      ->capture_default_str()
      ->check(CLI::Range(0, 2000));
  bsim->add_option("--walkers", bs.walkers, "walkers")
      ->capture_default_str()
      ->check(CLI::Range(0, 5000));
  bsim->add_option("--ticks", bs.ticks, "timed ticks")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  bsim->add_option("--substeps", bs.substeps, "physics substeps per 0.1 s tick")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  bsim->add_option("--json", bs.json, "write the figures to FILE");

  // render
  auto* render =
      app.add_subcommand("render", "render a rig's cameras, BEV labels and route map for one tick");
  dt::app::RenderArgs ra;
  render->add_option("--town", ra.town, "town (see `list towns`)")->capture_default_str();
  render->add_option("--weather", ra.weather, "weather preset (see `list weathers`)")
      ->capture_default_str();
  render->add_option("--rig", ra.rig, "camera rig (see `list rigs`) or a rig YAML file")
      ->capture_default_str();
  render->add_option("--seed", ra.seed, "traffic seed")->capture_default_str();
  render->add_option("--ticks", ra.ticks, "ticks to simulate before the frame")
      ->capture_default_str()
      ->check(CLI::Range(0, 100000));
  render->add_option("--vehicles", ra.vehicles, "vehicles")
      ->capture_default_str()
      ->check(CLI::Range(1, 2000));
  render->add_option("--walkers", ra.walkers, "walkers")
      ->capture_default_str()
      ->check(CLI::Range(0, 5000));
  render->add_option("--out", ra.out, "output directory")->required();
  auto* brender =
      bench->add_subcommand("render", "rig frames/s against a bare draw of the same triangles");
  dt::app::BenchRenderArgs br;
  brender->add_option("--rig", br.rig, "camera rig")->capture_default_str();
  brender->add_option("--town", br.town, "town")->capture_default_str();
  brender->add_option("--weather", br.weather, "weather preset")->capture_default_str();
  brender->add_option("--frames", br.frames, "timed frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  brender->add_option("--json", br.json, "write the figures to FILE");

  std::string bl_preset = "tiny", bl_json;
  int bl_threads = 0, bl_infer_threads = 1;
  auto* btrain = bench->add_subcommand(
      "train", "training samples/s and model FLOP/s against a large matmul in the same run");
  btrain->add_option("--preset", bl_preset, "model preset (see `list presets`)")
      ->capture_default_str();
  btrain->add_option("--json", bl_json, "write the figures to FILE");
  btrain->add_option("--threads", bl_threads, "torch threads (0: every core)")
      ->check(CLI::NonNegativeNumber);
  std::string bl_precision;
  btrain->add_option("--precision", bl_precision,
                     "fp32 or bf16 (default: the preset's); bf16 also times fp32 in the same run");
  auto* binfer = bench->add_subcommand(
      "infer", "one recurrent step against recomputing the sequence (reset), batch 1");
  binfer->add_option("--preset", bl_preset, "model preset (see `list presets`)")
      ->capture_default_str();
  binfer->add_option("--json", bl_json, "write the figures to FILE");
  binfer
      ->add_option("--threads", bl_infer_threads,
                   "torch threads (0: every core; MilePolicy drives on libtorch's default, one)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);

  // eval
  auto* ev =
      app.add_subcommand("eval", "drive agents over a suite, scored like CARLA's leaderboard");
  dt::app::EvalArgs ea;
  ev->add_option("--agent", ea.agents, "agent spec(s), comma separated (see `list agents`)")
      ->required();
  ev->add_option("--suite", ea.suite,
                 "smoke, train, test, train-short, test-short or a suite YAML file")
      ->required();
  ev->add_option("--repetitions", ea.repetitions, "repetitions per route")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  ev->add_option("--out", ea.out, "write episodes.jsonl, summary.json and summary.md to DIR");
  ev->add_option("--json", ea.json, "write the summary JSON to FILE");
  ev->add_flag("--video", ea.video,
               "an MP4 per episode in --out DIR/videos (cameras, BEV, belief, route, control)");
  ev->add_flag("--bev-iou", ea.bev_iou,
               "learned agents: IoU of the decoded BEV against the ground truth, every tick");

  // eval-bev
  auto* evb = app.add_subcommand(
      "eval-bev", "offline BEV IoU of a run: observed frames, then imagined futures");
  dt::BevEvalOptions bo;
  std::string bo_agent, bo_json;
  evb->add_option("--agent", bo_agent, "mile:RUN/checkpoints/last.pt")->required();
  evb->add_option("--data", bo.data, "a dataset (held-out towns and weathers)")->required();
  evb->add_option("--context", bo.context, "observed steps")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  evb->add_option("--horizon", bo.horizon, "imagined steps")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  evb->add_option("--sequences", bo.max_sequences, "sequences evaluated")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  evb->add_flag("--ceiling", bo.ceiling,
                "also score the perfect lift: the cameras' own classes and depth at the model's "
                "image size, splatted into the lifted grid (docs/evaluation.md)");
  evb->add_option("--json", bo_json, "write the figures to FILE");

  // collect
  auto* col =
      app.add_subcommand("collect", "record expert episodes (cameras, labels, actions) as HDF5");
  dt::app::CollectArgs ca;
  col->add_option("--towns", ca.towns,
                  "comma-separated towns (named, a style or STYLE:SEED), or train")
      ->capture_default_str();
  col->add_option("--weathers", ca.weathers, "comma-separated weathers, or train")
      ->capture_default_str();
  col->add_option("--episodes", ca.episodes, "episodes in the dataset")
      ->required()
      ->check(CLI::Range(1, 10000000));
  col->add_option("--out", ca.out, "dataset directory")->required();
  col->add_option("--rig", ca.rig, "camera rig (see `list rigs`)")->capture_default_str();
  col->add_option("--planner", ca.planner, "the expert's planner (see `list planners`)")
      ->capture_default_str();
  col->add_option("--seed", ca.seed, "dataset seed")->capture_default_str();
  col->add_option("--shard", ca.shard, "I/N: this process takes episodes k with k % N == I")
      ->capture_default_str();
  col->add_option("--max-ticks", ca.max_ticks, "ticks per episode at most")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000000));
  col->add_flag("--all-agents", ca.all_agents,
                "also record every traffic vehicle (an expert) with its own rig, one file per "
                "route");
  col->add_option("--steer-noise", ca.steer_noise,
                  "share of the ego's driving under steering impulses (the recorded action "
                  "stays the expert's; 0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.9));
  col->add_option(
      "--learner", ca.learner,
      "DAgger: a learned driver (mile:RUN/checkpoints/last.pt) drives part of the time; "
      "the recorded action stays the expert's");
  col->add_option("--learner-share", ca.learner_share,
                  "with --learner: expected share of the ego's ticks it drives, in 2-6 s segments")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  col->add_option("--learner-takeover", ca.learner_takeover_m,
                  "with --learner: the expert takes over when something in the learner's path "
                  "is nearer than this many metres (plus 1 s at its speed), bumper to bumper; "
                  "0 = never")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 30.0));
  col->add_option("--vehicles", ca.vehicles,
                  "traffic vehicles in every episode (default: 20-40, drawn per episode; the "
                  "test suite has 40)")
      ->check(CLI::Range(0, 300));
  col->add_option("--walkers", ca.walkers,
                  "walkers in every episode (default: 20-60, drawn per episode; test: 60)")
      ->check(CLI::Range(0, 500));
  col->add_option("--parked-per-km", ca.parked_per_km,
                  "parked cars a km of route in every episode (default: 0-2, drawn per "
                  "episode; test: 2)")
      ->check(CLI::Range(0, 50));
  col->add_option("--parked-every", ca.parked_every_m,
                  "instead of --parked-per-km: a parked car about every M metres of route "
                  "(0.75-1.25 M apart), so that short episodes meet several")
      ->check(CLI::Range(10.0, 1000.0));
  col->add_option("--min-usable-s", ca.min_usable_s,
                  "discard an episode with fewer usable seconds after cleaning")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1e6));
  col->add_option("--json", ca.json, "write the figures to FILE");

  // train
  auto* tr = app.add_subcommand("train", "train MILE offline on a collected dataset");
  dt::TrainOptions ta;
  tr->add_option("--data", ta.data,
                 "dataset directory (holds manifest.json), or a comma list of them")
      ->required();
  tr->add_option("--preset", ta.preset,
                 "tiny, full, an ablation (single_frame, no_3d, no_kl, no_segmentation), a YAML "
                 "file, or a comma list applied left to right")
      ->capture_default_str();
  tr->add_option("--out", ta.out, "run directory")->required();
  auto* tsteps = tr->add_option("--steps", ta.steps, "optimiser steps (default: the preset's)")
                     ->check(CLI::Range(int64_t{1}, int64_t{1} << 40));
  tr->add_option("--minutes", ta.minutes, "wall-clock budget; the schedule fits it")
      ->check(CLI::PositiveNumber)
      ->excludes(tsteps);
  tr->add_option("--stop-after", ta.stop_after,
                 "checkpoint and stop after this many steps (a time slice; --resume goes on)")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 40));
  auto* tresume =
      tr->add_flag("--resume", ta.resume, "continue the run in --out from its last checkpoint");
  tr->add_option("--init", ta.init,
                 "start from the weights of another run (RUN/checkpoints/last.pt, same model "
                 "sizes); the optimiser and the schedule start afresh")
      ->excludes(tresume);
  tr->add_option("--set", ta.overrides, "key=value override of the config (repeatable)");
  tr->add_option("--log-every", ta.log_every, "steps between metrics lines")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  tr->add_option("--checkpoint-every", ta.checkpoint_every, "steps between checkpoints")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  tr->add_option("--picture-every", ta.picture_every, "steps between BEV pictures (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000000));
  tr->add_option("--threads", ta.threads,
                 "torch threads (0: the machine's cores over the ranks; 1 runs two trainings "
                 "side by side on 2 cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));

  // dataset
  auto* ds = app.add_subcommand("dataset", "check or describe a collected dataset");
  ds->require_subcommand(1);
  std::string ds_dir, ds_json, ds_plots;
  auto* dverify = ds->add_subcommand(
      "verify", "open every episode: hashes, schema, shapes, NaN (exit 1 when any is bad)");
  dverify->add_option("dir", ds_dir, "dataset directory (holds manifest.json)")->required();
  dverify->add_option("--json", ds_json, "write {ok, episodes, frames, bad} to FILE");
  auto* dstats = ds->add_subcommand(
      "stats", "frames per town / weather, BEV class frequencies, action histograms");
  dstats->add_option("dir", ds_dir, "dataset directory (holds manifest.json)")->required();
  dstats->add_option("--json", ds_json, "write the figures to FILE");
  dstats->add_option("--plots", ds_plots, "write stats.png into DIR");

  // score
  auto* score =
      app.add_subcommand("score", "leaderboard figures recomputed from an infraction log (JSONL)");
  std::string score_log, score_json;
  score->add_option("--log", score_log, "episodes.jsonl: one route per line")->required();
  score->add_option("--json", score_json, "write the figures to FILE");

  // demo
  auto* demo = app.add_subcommand("demo",
                                  "the main job on embedded defaults: collect, train MILE tiny, "
                                  "evaluate it against the expert");
  std::string demo_out = "out/demo", demo_json;
  double demo_minutes = 20;
  demo->add_option("--out", demo_out, "output directory")->capture_default_str();
  demo->add_option("--minutes", demo_minutes, "time budget")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  demo->add_option("--json", demo_json, "write the summary JSON to FILE");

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
    if (*list) return dt::app::listItems(what, list_json);
    if (*town) return dt::app::townCommand(town_name, town_seed, town_map, town_json, map_opt);
    if (*bsim) return dt::app::benchSim(bs);
    if (*brender) return dt::app::benchRender(br);
    if (*btrain) return dt::app::benchTrainCommand(bl_preset, bl_json, bl_threads, bl_precision);
    if (*binfer) return dt::app::benchInferCommand(bl_preset, bl_json, bl_infer_threads);
    if (*render) return dt::app::renderCommand(ra);
    if (*score) return dt::app::scoreCommand(score_log, score_json);
    if (*ev) return dt::app::evalCommand(ea);
    if (*evb) return dt::app::evalBevCommand(bo_agent, bo, bo_json);
    if (*col) return dt::app::collectCommand(ca);
    if (*tr) return dt::app::trainCommand(ta);
    if (*dverify) return dt::app::datasetVerify(ds_dir, ds_json);
    if (*dstats) return dt::app::datasetStatsCommand(ds_dir, ds_json, ds_plots);
    if (*demo) return dt::app::demo(demo_out, demo_minutes, demo_json);
  } catch (const dt::InputError& e) {
    std::cerr << "dreamtown: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "dreamtown: error: " << e.what() << "\n";
    return 1;
  }
  return 2;
}
