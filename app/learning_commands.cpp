// The learning side of the CLI: train, bench train|infer, eval-bev, and the
// demo that chains collection, training and evaluation.
#include <spdlog/fmt/fmt.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "agents/monitors.h"
#include "app/commands.h"
#include "eval/evaluate.h"
#include "learning/agent/mile_policy.h"
#include "learning/bench_learning.h"
#include "learning/bev_eval.h"
#include "learning/model_export.h"
#include "learning/trainer.h"
#include "world/util/input_error.h"
#include "world/util/io.h"

namespace dt::app {

using nlohmann::json;

namespace {

// eval-bev's table of BEV IoU per class: the observed frames, each imagined
// step and their mean, the near range, the lifted grid's head and the perfect
// lift where there are, then the vehicles' VPQ.
void printBevTable(const std::string& agent, const BevEvalOptions& o, const BevEvalResult& r) {
  std::printf(
      "BEV IoU of %s on %s: %d sequences, %d observed then %d imagined steps at %.0f Hz, "
      "%.1f m grid\n",
      agent.c_str(), o.data.c_str(), r.sequences, o.context, o.horizon, r.model_hz, r.metres);
  std::printf("| | %s |\n|---|",
              [&] {
                std::string h;
                for (const auto& c : r.classes) h += (h.empty() ? "" : " | ") + c;
                return h;
              }()
                  .c_str());
  for (size_t k = 0; k < r.classes.size(); ++k) std::printf("---|");
  auto row = [&](const std::string& name, const std::vector<double>& v) {
    std::printf("\n| %s |", name.c_str());
    for (double x : v) std::printf(" %.3f |", x);
  };
  row("observed", r.observed);
  for (size_t s = 0; s < r.future.size(); ++s) {
    char name[32];
    std::snprintf(name, sizeof name, "+%.1f s", (s + 1) / r.model_hz);
    row(name, r.future[s]);
  }
  row("imagined mean", r.future_mean);
  row("own actions (no truth)", r.future_own_actions);
  char near[48];
  std::snprintf(near, sizeof near, "observed, %.0f m", r.near_m);
  row(near, r.observed_near);
  std::snprintf(near, sizeof near, "imagined mean, %.0f m", r.near_m);
  row(near, r.future_mean_near);
  if (!r.lifted.empty()) {
    row("lifted grid's head, observed", r.lifted);
    std::snprintf(near, sizeof near, "lifted grid's head, %.0f m", r.near_m);
    row(near, r.lifted_near);
  }
  if (!r.ceiling.empty()) {
    row("perfect lift, observed", r.ceiling);
    std::snprintf(near, sizeof near, "perfect lift, %.0f m", r.near_m);
    row(near, r.ceiling_near);
    row("perfect lift, cells in view", r.ceiling_in_view);
    row("observed, cells in view", r.observed_in_view);
    row("perfect lift: label cells reached", r.ceiling_reach);
  }
  std::printf(
      "\nvehicles' VPQ (last observed step and %d imagined): %.3f, within %.0f m: %.3f (%.0f "
      "ground-truth instances over the steps)\n",
      o.horizon, r.vpq, r.near_m, r.vpq_near, r.vpq_ground_truth_instances);
}

// eval-bev's lines on the policy: against the expert over the observed
// frames, those with an obstacle ahead (and the gap head), those where the
// expert pulls away, fed its own actions, and its edited read of the lifted head.
void printPolicy(const BevEvalResult& r) {
  std::printf(
      "policy on the observed frames: |acceleration error| %.3f, |steering error| %.3f; "
      "mean acceleration %.3f (expert %.3f)\n",
      r.action_l1_acceleration, r.action_l1_steering, r.mean_acceleration,
      r.expert_mean_acceleration);
  std::printf(
      "frames with a vehicle or walker in the lane ahead (%d, %.1f %%): |acceleration error| "
      "%.3f, |steering error| %.3f; mean acceleration %.3f (expert %.3f)\n",
      r.obstacle_frames, 100 * r.obstacle_share, r.obstacle_l1_acceleration, r.obstacle_l1_steering,
      r.obstacle_mean_acceleration, r.obstacle_expert_mean_acceleration);
  if (r.gap_head)
    std::printf(
        "gap head: finds %.1f %% of the frames with an obstacle in the lane ahead, and one in "
        "%.1f %% of the others; its distance errs by %.2f m\n",
        100 * r.gap_recall, 100 * r.gap_false_alarm, r.gap_l1_m);
  std::printf(
      "frames where the expert pulls away (slower than %.1f m/s, accelerating; %d, %.1f %%): "
      "|acceleration error| %.3f; mean acceleration %.3f, fed its own actions %.3f (expert "
      "%.3f)\n",
      r.standstill_speed, r.pull_away_frames, 100 * r.pull_away_share, r.pull_away_l1_acceleration,
      r.pull_away_mean_acceleration, r.pull_away_own_mean_acceleration,
      r.pull_away_expert_mean_acceleration);
  std::printf(
      "fed its own actions: |acceleration error| %.3f, |steering error| %.3f; without images, "
      "steering 0 errs by %.3f and repeating the expert's last action by %.3f\n",
      r.own_l1_acceleration, r.own_l1_steering, r.expert_mean_abs_steering, r.repeat_l1_steering);
  if (r.reads_lifted)
    std::printf(
        "its read of the lifted head edited: a car put 3.2-12.8 m ahead in its lane moves "
        "acceleration by %+.4f (|steering| by %.4f); no vehicles by %+.4f (%.4f)\n",
        r.read_car_acceleration, r.read_car_steering, r.read_clear_acceleration,
        r.read_clear_steering);
}

// eval-bev's figures on the policy for --json.
json policyJson(const std::string& agent, const BevEvalOptions& o, const BevEvalResult& r) {
  json j = {
      {"agent", agent},
      {"data", o.data},
      {"sequences", r.sequences},
      {"context", o.context},
      {"horizon", o.horizon},
      {"model_hz", r.model_hz},
      {"bev", r.bev},
      {"action_l1",
       {{"acceleration", r.action_l1_acceleration}, {"steering", r.action_l1_steering}}},
      {"mean_acceleration", r.mean_acceleration},
      {"expert_mean_acceleration", r.expert_mean_acceleration},
      {"obstacle_ahead",
       {{"frames", r.obstacle_frames},
        {"share", r.obstacle_share},
        {"action_l1",
         {{"acceleration", r.obstacle_l1_acceleration}, {"steering", r.obstacle_l1_steering}}},
        {"mean_acceleration", r.obstacle_mean_acceleration},
        {"expert_mean_acceleration", r.obstacle_expert_mean_acceleration}}},
      {"pull_away",
       {{"frames", r.pull_away_frames},
        {"share", r.pull_away_share},
        {"below_mps", r.standstill_speed},
        {"action_l1", {{"acceleration", r.pull_away_l1_acceleration}}},
        {"mean_acceleration", r.pull_away_mean_acceleration},
        {"own_actions_mean_acceleration", r.pull_away_own_mean_acceleration},
        {"expert_mean_acceleration", r.pull_away_expert_mean_acceleration}}},
      {"own_actions_l1",
       {{"acceleration", r.own_l1_acceleration}, {"steering", r.own_l1_steering}}},
      {"baseline_l1_steering",
       {{"zero", r.expert_mean_abs_steering}, {"repeat_last", r.repeat_l1_steering}}}};
  if (r.gap_head)
    j["gap_head"] = {
        {"recall", r.gap_recall}, {"false_alarm", r.gap_false_alarm}, {"l1_m", r.gap_l1_m}};
  if (r.reads_lifted)
    j["lifted_read_response"] = {
        {"car_ahead",
         {{"acceleration", r.read_car_acceleration}, {"steering", r.read_car_steering}}},
        {"no_vehicles",
         {{"acceleration", r.read_clear_acceleration}, {"steering", r.read_clear_steering}}}};
  return j;
}

// eval-bev's BEV figures added to its --json.
void addBevJson(const BevEvalResult& r, json& j) {
  j["grid_m"] = r.metres;
  j["classes"] = r.classes;
  j["observed"] = r.observed;
  j["future"] = r.future;
  j["future_mean"] = r.future_mean;
  j["future_own_actions"] = r.future_own_actions;
  j["near"] = {{"metres", r.near_m},
               {"observed", r.observed_near},
               {"future_mean", r.future_mean_near},
               {"vpq_vehicle", r.vpq_near}};
  if (!r.lifted.empty()) {
    j["lifted"] = r.lifted;
    j["near"]["lifted"] = r.lifted_near;
  }
  if (!r.ceiling.empty()) {
    j["ceiling"] = {{"share", r.ceiling_share},
                    {"iou", r.ceiling},
                    {"reach", r.ceiling_reach},
                    {"in_view", r.ceiling_in_view}};
    j["observed_in_view"] = r.observed_in_view;
    j["near"]["ceiling"] = r.ceiling_near;
  }
  j["vpq_vehicle"] = r.vpq;
  j["vpq_vehicle_steps"] = r.vpq_steps;
  j["vpq_ground_truth_instances"] = r.vpq_ground_truth_instances;
}

}  // namespace

int evalBevCommand(const std::string& agent, BevEvalOptions o, const std::string& json_path) {
  o.checkpoint = parseMileSpec(agent).checkpoint;
  const BevEvalResult r = evaluateBev(o);
  if (r.bev) {
    printBevTable(agent, o, r);
  } else {
    std::printf(
        "%s has no imagined BEV (no RSSM or no BEV decoder): its policy on %s, %d sequences, "
        "%d observed steps at %.0f Hz\n",
        agent.c_str(), o.data.c_str(), r.sequences, o.context, r.model_hz);
  }
  if (!r.camera.empty()) {
    std::printf("camera head, observed frames' pixels, IoU:");
    for (size_t k = 0; k < r.camera.size(); ++k)
      std::printf("%s %s %.3f", k ? "," : "", r.camera_classes[k].c_str(), r.camera[k]);
    std::printf("\n");
  }
  printPolicy(r);
  json j = policyJson(agent, o, r);
  if (r.bev) addBevJson(r, j);
  if (!r.camera.empty()) j["camera"] = {{"classes", r.camera_classes}, {"iou", r.camera}};
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

int benchTrainCommand(const std::string& preset, const std::string& json_path, int threads,
                      const std::string& precision) {
  const TrainBench r = benchTrain(preset, 6, threads, precision);
  std::printf(
      "bench train %s (%s): %.2f samples/s (batch %d x %d frames, %.2f M parameters); model %.2f "
      "GFLOP/s (3 x %.2f GFLOP forward a batch) against a 2048^3 matmul at %.2f GFLOP/s: ratio "
      "%.3f\n",
      preset.c_str(), r.precision.c_str(), r.samples_per_s, r.batch, r.length, r.parameters / 1e6,
      r.model_flops_per_s / 1e9, r.forward_flops / 1e9, r.gemm_flops_per_s / 1e9, r.ratio);
  if (r.fp32_samples_per_s > 0)
    std::printf("  fp32 in the same run: %.2f samples/s; %s / fp32 = %.2f\n", r.fp32_samples_per_s,
                r.precision.c_str(), r.samples_per_s / r.fp32_samples_per_s);
  nlohmann::json j = {{"preset", preset},
                      {"precision", r.precision},
                      {"samples_per_s", r.samples_per_s},
                      {"model_flops_per_s", r.model_flops_per_s},
                      {"gemm_flops_per_s", r.gemm_flops_per_s},
                      {"ratio", r.ratio},
                      {"forward_flops_per_batch", r.forward_flops},
                      {"batch", r.batch},
                      {"sequence_length", r.length},
                      {"parameters", r.parameters},
                      {"threads", r.threads}};
  if (r.fp32_samples_per_s > 0) {
    j["fp32_samples_per_s"] = r.fp32_samples_per_s;
    j["speedup_over_fp32"] = r.samples_per_s / r.fp32_samples_per_s;
  }
  if (!json_path.empty()) writeJson(json_path, j);
  return 0;
}

int benchInferCommand(const std::string& preset, const std::string& json_path, int threads) {
  const InferBench r = benchInfer(preset, 30, threads);
  std::printf(
      "bench infer %s (%d threads): recurrent step %.1f Hz, reset (recompute %d frames) %.1f "
      "Hz, speedup %.1fx\n",
      preset.c_str(), r.threads, r.recurrent_hz, r.length, r.reset_hz, r.speedup);
  if (!json_path.empty())
    writeJson(json_path, {{"preset", preset},
                          {"recurrent_hz", r.recurrent_hz},
                          {"reset_hz", r.reset_hz},
                          {"speedup", r.speedup},
                          {"sequence_length", r.length},
                          {"threads", r.threads}});
  return 0;
}

int trainCommand(const TrainOptions& o) {
  const TrainResult r = train(o);
  std::printf("trained %lld of %lld steps in %.1f s (%.1f samples/s), last loss %.4f -> %s\n",
              static_cast<long long>(r.steps), static_cast<long long>(r.total_steps), r.wall_s,
              r.samples_per_s, r.loss, r.checkpoint.c_str());
  return 0;
}

int exportModelCommand(const std::string& checkpoint, const std::string& out) {
  const ExportResult r = exportModel(checkpoint, out);
  std::printf("exported the weights of step %lld (%.1f MB) -> %s\n", static_cast<long long>(r.step),
              static_cast<double>(r.bytes) / 1e6, r.checkpoint.c_str());
  return 0;
}

// The demo's route: long enough to pass lights and junctions, short enough
// for the expert to finish within the 150 s a 20-minute demo gives it.
constexpr int kDemoRouteM[2] = {200, 400};

const char* const kReferenceModel = DT_MODELS_DIR "/tiny-park10/checkpoints/last.pt";

int demo(const std::string& out_dir, double minutes, const std::string& json_path,
         std::string reference) {
  namespace fs = std::filesystem;
  if (!(minutes >= 1 && minutes <= 24 * 60)) throw InputError("--minutes must be in [1, 1440]");
  if (reference.empty()) reference = kReferenceModel;
  if (reference != "none" && !fs::is_regular_file(reference))
    throw InputError("demo --reference " + reference +
                     ": no such checkpoint (the repository ships models/tiny-park10; "
                     "--reference none leaves it out)");
  fs::create_directories(out_dir);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 60;
  };
  // The budget: about 15 % collecting, 60 % training, the rest evaluating.
  const int episodes = std::clamp(static_cast<int>(std::lround(0.4 * minutes)), 2, 16);
  const uint64_t ticks = minutes >= 10 ? 600 : 150;
  std::printf(
      "dreamtown demo (%.0f min): collect %d expert episodes in the training towns and weathers, "
      "train MILE tiny, then drive it%s and the expert in a held-out town (Metro) in a test "
      "weather (WetSunset)\n\n",
      minutes, episodes,
      reference == "none"
          ? ""
          : ", the reference model (models/tiny-park10, 5,000 steps of the project's recipe)");
  CollectArgs ca;
  ca.o.episodes = episodes;
  ca.o.max_ticks = ticks;
  ca.o.min_usable_s = std::min(12.0, 0.08 * static_cast<double>(ticks));
  ca.o.out = (fs::path(out_dir) / ("data_" + std::to_string(ticks))).string();
  collectCommand(ca);
  std::printf("[%.1f min] dataset: %s\n\n", elapsed(), ca.o.out.c_str());

  TrainOptions to;
  to.data = ca.o.out;
  to.out = (fs::path(out_dir) / "run").string();
  fs::remove_all(to.out);  // the demo trains afresh each time
  to.minutes = std::max(0.5, 0.6 * minutes - elapsed());
  to.picture_every = 100;
  to.log_every = 20;
  trainCommand(to);
  std::printf("[%.1f min] run: %s (curves.png, pictures/)\n\n", elapsed(), to.out.c_str());

  // A route the expert drives to its end within the limit of a demo of 20
  // minutes or more (it completes Metro's at 101 s, waiting at its lights); a
  // shorter demo's limit may cut it, and says so below.
  const double max_s = std::clamp(7.5 * minutes, 10.0, 150.0);
  const std::string suite_file = (fs::path(out_dir) / "demo_suite.yaml").string();
  writeFileAtomic(suite_file, fmt::format("name: demo\ntowns: [Metro]\nweathers: [WetSunset]\n"
                                          "routes_per_pair: 1\nroute_length_m: [{}, {}]\nseed: 3\n"
                                          "vehicles: 15\nwalkers: 20\nmax_seconds: {:.0f}\n",
                                          kDemoRouteM[0], kDemoRouteM[1], max_s));
  EvalArgs ea;
  ea.agents = "mile:" + to.out + "/checkpoints/last.pt," +
              (reference == "none" ? "" : "mile:" + reference + ",") + "expert:rrtconnect";
  ea.r.suite = suite_file;
  ea.r.repetitions = 1;
  ea.r.out = (fs::path(out_dir) / "eval").string();
  ea.r.video = true;
  ea.r.bev_iou = true;
  ea.json = json_path;
  evalCommand(ea);
  // An episode the demo's own time limit ended was cut, not finished or failed.
  const std::string log = (fs::path(ea.r.out) / "episodes.jsonl").string();
  for (const EpisodeRecord& e : episodesFromJsonl(readFile(log), log))
    if (e.end_reason == kTickLimitReason)
      std::printf("(%s: cut at %.0f %% of its route by the demo's limit of %.0f s)\n",
                  e.agent.c_str(), e.score.route_completion, max_s);
  std::printf(
      "\n[%.1f min] table: %s/summary.md, episodes: %s/episodes.jsonl, videos: %s/videos/\n"
      "A few minutes of training on 2 cores teach the road's layout, not yet driving. The "
      "reference model is the project's recipe trained for 5,000 steps on 32 expert episodes: "
      "docs/results.md has its scores and the commands that made it.\n",
      elapsed(), ea.r.out.c_str(), ea.r.out.c_str(), ea.r.out.c_str());
  return 0;
}

}  // namespace dt::app
