#include "learning/trainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "learning/autocast.h"
#include "learning/checkpoint.h"
#include "learning/config/mile_config.h"
#include "learning/data/sequences.h"
#include "learning/distributed.h"
#include "learning/distributed_impl.h"
#include "learning/losses.h"
#include "learning/model/mile_model.h"
#include "learning/tensors.h"
#include "learning/train_pictures.h"
#include "world/util/input_error.h"
#include "world/util/io.h"
#include "world/util/progress.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;
using clk = std::chrono::steady_clock;
using mile::Batch;
using mile::Checkpoint;
using mile::Tensor;
using mile::toTensors;

namespace {

double since(clk::time_point t0) { return std::chrono::duration<double>(clk::now() - t0).count(); }

// PyTorch's OneCycleLR (cosine, div_factor 25, final_div_factor 1e4).
double oneCycle(double max_lr, double pct_start, int64_t step, int64_t total) {
  const double initial = max_lr / 25.0, final_lr = initial / 1e4;
  const double warm = std::max(1.0, pct_start * static_cast<double>(total) - 1.0);
  const double s = static_cast<double>(step);
  auto cosine = [](double a, double b, double pct) {
    return b + (a - b) / 2.0 * (std::cos(M_PI * std::clamp(pct, 0.0, 1.0)) + 1.0);
  };
  if (s <= warm) return cosine(initial, max_lr, s / warm);
  return cosine(max_lr, final_lr,
                (s - warm) / std::max(1.0, static_cast<double>(total) - 1 - warm));
}

// --data as absolute paths: "DIR" or "DIR1,DIR2,..." (agents/dataset/dataset.h).
std::string absoluteDataPaths(const std::string& data) {
  std::string out;
  for (const std::string& dir : datasetDirs(data))
    out += (out.empty() ? "" : ",") + fs::absolute(dir).string();
  return out;
}

// Keeps the metrics lines up to `step` (a resumed run logs the rest again).
void truncateMetrics(const std::string& path, int64_t step) {
  std::ifstream in(path);
  std::string line, kept;
  while (std::getline(in, line))
    if (!line.empty() && json::parse(line).at("step").get<int64_t>() <= step) kept += line + "\n";
  writeFileAtomic(path, kept);
}

// The preset with its --set values; the options that contradict each other refused.
MileConfig resolvedConfig(const TrainOptions& opt) {
  MileConfig cfg;
  try {
    cfg = loadMileConfig(opt.preset, opt.overrides);
  } catch (const std::invalid_argument& e) {
    throw InputError(e.what());
  }
  if (opt.steps < 0) throw InputError("--steps must be positive");
  if (opt.resume && !opt.init.empty())
    throw InputError(
        "--init starts a new run; --resume continues one (its checkpoint holds the "
        "weights it started from)");
  return cfg;
}

// The run directory's files, and the settings as config.yaml holds them.
struct RunFiles {
  std::string config, checkpoint, metrics, held_out, yaml;
};

// Creates --out; refuses a run to resume that is missing or was made with
// other settings, and a new run where one already is.
RunFiles openRunDir(const TrainOptions& opt, const MileConfig& cfg) {
  fs::create_directories(opt.out);
  RunFiles f;
  f.config = (fs::path(opt.out) / "config.yaml").string();
  f.checkpoint = (fs::path(opt.out) / "checkpoints" / "last.pt").string();
  f.metrics = (fs::path(opt.out) / "metrics.jsonl").string();
  f.held_out = (fs::path(opt.out) / "held_out.jsonl").string();
  f.yaml = mileConfigYaml(cfg);
  if (opt.resume) {
    if (!fs::exists(f.checkpoint))
      throw InputError(opt.out + ": nothing to resume (no checkpoints/last.pt)");
    std::ifstream in(f.config);
    std::stringstream ss;
    ss << in.rdbuf();
    if (ss.str() != f.yaml)
      throw InputError(opt.out + "/config.yaml differs from --preset " + opt.preset +
                       " with these --set values: resume with the run's own settings");
  } else if (fs::exists(f.checkpoint)) {
    throw InputError(opt.out +
                     " already holds a run: pass --resume to continue it, or another --out");
  }
  return f;
}

// Data-parallel ranks (env or mpirun): connected when there are several.
std::unique_ptr<mile::DataParallel> joinRanks(const mile::WorldInfo& world) {
  if (world.size <= 1) return nullptr;
  spdlog::info("rank {} of {}: rendezvous at {}:{}", world.rank, world.size, world.master_addr,
               world.master_port);
  return std::make_unique<mile::DataParallel>(world);
}

}  // namespace

SequenceSpec sequenceSpec(const MileConfig& cfg) {
  SequenceSpec spec;
  spec.length = cfg.sequence.length;
  spec.frequency_hz = cfg.sequence.frequency_hz;
  spec.standstill_keep = cfg.sequence.standstill_keep;
  spec.standstill_speed = cfg.sequence.standstill_speed;
  spec.height = cfg.image.height;
  spec.width = cfg.image.width;
  spec.depth = cfg.supervisesDepth();
  spec.semantic = cfg.supervisesCamera();
  return spec;
}

namespace {

std::unique_ptr<SequenceLoader> openLoader(const TrainOptions& opt, const MileConfig& cfg,
                                           const SequenceSpec& spec, const mile::WorldInfo& world) {
  try {
    return std::make_unique<SequenceLoader>(opt.data, spec, cfg.batch_size,
                                            static_cast<uint64_t>(cfg.seed), opt.loader_workers, 3,
                                            world.rank, world.size);
  } catch (const std::invalid_argument& e) {
    throw InputError(opt.data + ": " + e.what());
  }
}

torch::optim::AdamWOptions adamOptions(const MileConfig& cfg) {
  return torch::optim::AdamWOptions(cfg.optimiser.lr)
      .betas({cfg.optimiser.beta1, cfg.optimiser.beta2})
      .eps(cfg.optimiser.eps)
      .weight_decay(cfg.optimiser.weight_decay);
}

// The same initial weights on every rank (they are seeded alike; this makes
// it so whatever the seed), then each rank its own noise, and batch norm's
// statistics over every rank's batch.
void alignRanks(mile::DataParallel& dp, mile::MileModel& model, const MileConfig& cfg, int rank) {
  dp.impl().broadcast(model->parameters());
  dp.impl().broadcast(model->buffers());
  torch::manual_seed(static_cast<uint64_t>(cfg.seed) + 1000003ull * rank);
  mile::setBatchNormSync([&dp](const Tensor& t) { return dp.impl().sumAcrossRanks(t); });
}

// The run's step and schedule: afresh with an empty metrics log, or with
// --resume from its checkpoint (weights, optimiser, sampler, RNG).
Checkpoint startOrResume(const TrainOptions& opt, const MileConfig& cfg, const RunFiles& files,
                         int rank, mile::MileModel& model, torch::optim::AdamW& adam,
                         SequenceLoader& loader) {
  Checkpoint state;
  state.total = opt.steps > 0 ? opt.steps : cfg.optimiser.steps;
  if (opt.resume) {
    state = mile::loadCheckpoint(files.checkpoint, model, adam);
    if (rank != 0) mile::loadRankRng(files.checkpoint, rank);
    if (opt.steps > 0) state.total = opt.steps;  // extend (or cut short) the run's schedule
    loader.restore(state.sampler);
    if (rank == 0) truncateMetrics(files.metrics, state.step);
    if (rank == 0 && fs::exists(files.held_out)) truncateMetrics(files.held_out, state.step);
    spdlog::info("resuming {} at step {} of {}", opt.out, state.step, state.total);
  } else if (rank == 0) {
    writeFileAtomic(files.metrics, "");
    fs::remove(files.held_out);
  }
  return state;
}

// --held-out: the loss of datasets the run never trains on, at every
// checkpoint. The same sequences each time (a loader opened afresh with one
// seed), the model in eval mode without gradients, torch's RNG as it was.
class HeldOut {
 public:
  HeldOut(const TrainOptions& opt, const MileConfig& cfg, const SequenceSpec& spec,
          const SequenceLoader& train)
      : opt_(opt), cfg_(cfg), spec_(spec) {
    if (opt.held_out_batches < 1) throw InputError("--held-out-batches must be >= 1");
    const std::unique_ptr<SequenceLoader> l = open();
    const auto rigs = [](const Manifest& m) {
      std::set<std::string> r;
      for (const ManifestEpisode& e : m.episodes)
        if (e.discarded.empty()) r.insert(e.rig);
      return r;
    };
    if (rigs(l->manifest()) != rigs(train.manifest()))
      throw InputError("--held-out " + opt.held_out + ": its episodes are of rig(s) " +
                       join(rigs(l->manifest())) + ", the training data's of " +
                       join(rigs(train.manifest())) + "; the model sees one rig");
    for (const auto& [name, f] : train.fieldShapes()) {
      const auto it = l->fieldShapes().find(name);
      if (it == l->fieldShapes().end() || it->second.frame != f.frame || it->second.type != f.type)
        throw InputError("--held-out " + opt.held_out + ": its '" + name +
                         "' frames differ from the training data's");
    }
    for (const std::string& d : datasetDirs(opt.held_out))
      for (const std::string& t : datasetDirs(opt.data))
        if (fs::weakly_canonical(d) == fs::weakly_canonical(t))
          spdlog::warn("--held-out {} is also --data: its loss is not a held-out figure", d);
    windows_ = l->windows();
    spdlog::info("held out: {} ({} windows), {} batches of {} at every checkpoint", opt.held_out,
                 windows_, opt.held_out_batches, cfg.batch_size);
  }

  // One line of held_out.jsonl: the mean total loss and terms over the batches.
  json measure(mile::MileModel& model, int64_t step) {
    const auto t0 = clk::now();
    const mile::RngFork fork;
    torch::NoGradGuard no_grad;
    model->eval();
    const std::unique_ptr<SequenceLoader> l = open();
    double total = 0;
    std::map<std::string, double> terms;
    for (int b = 0; b < opt_.held_out_batches; ++b) {
      const Batch batch = toTensors(l->next());
      const mile::MileOutput out = [&] {
        const mile::AutocastScope autocast(cfg_.precision);
        return model->forward(batch.obs, batch.applied);
      }();
      const mile::Losses losses = mile::mileLosses(cfg_, out, batch.targets);
      total += losses.total.item<double>();
      for (const mile::LossTerm& t : losses.terms) terms[t.name] += t.value.item<double>();
    }
    model->train();
    const double n = opt_.held_out_batches;
    json j = {{"step", step},
              {"loss", total / n},
              {"terms", json::object()},
              {"sequences", static_cast<int64_t>(n) * cfg_.batch_size},
              {"windows", windows_},
              {"wall_s", std::chrono::duration<double>(clk::now() - t0).count()}};
    for (const auto& [k, v] : terms) j["terms"][k] = v / n;
    if (!std::isfinite(j["loss"].get<double>()))
      throw std::runtime_error("the held-out loss is not finite at step " + std::to_string(step));
    spdlog::info("held out at step {}: loss {:.4f} ({} sequences, {:.1f} s)", step,
                 j["loss"].get<double>(), j["sequences"].get<int64_t>(), j["wall_s"].get<double>());
    return j;
  }

 private:
  std::unique_ptr<SequenceLoader> open() const {
    try {
      return std::make_unique<SequenceLoader>(opt_.held_out, spec_, cfg_.batch_size, kSeed, 1, 2);
    } catch (const InputError& e) {
      throw InputError("--held-out " + opt_.held_out + ": " + e.what());
    } catch (const std::invalid_argument& e) {
      throw InputError("--held-out " + opt_.held_out + ": " + e.what());
    }
  }
  static std::string join(const std::set<std::string>& s) {
    std::string out;
    for (const std::string& x : s) out += (out.empty() ? "" : ", ") + x;
    return out.empty() ? "none" : out;
  }
  static constexpr uint64_t kSeed = 0;  // the held-out sequences, whatever the run's seed
  const TrainOptions& opt_;
  const MileConfig& cfg_;
  const SequenceSpec spec_;
  size_t windows_ = 0;
};

// RUN/dataset.json, what the run learnt from: MilePolicy drives with the same
// rig. Refuses a dataset of several rigs.
void writeDatasetJson(const TrainOptions& opt, const Manifest& m) {
  std::set<std::string> towns, weathers, rigs;
  double hz = 0;
  for (const ManifestEpisode& e : m.episodes)
    if (e.discarded.empty()) {
      towns.insert(e.town), weathers.insert(e.weather), rigs.insert(e.rig);
      hz = e.hz;
    }
  if (rigs.size() != 1)
    throw InputError(opt.data + ": episodes of " + std::to_string(rigs.size()) +
                     " camera rigs; train on one rig at a time");
  writeFileAtomic(
      (fs::path(opt.out) / "dataset.json").string(),
      json{{"data", absoluteDataPaths(opt.data)},
           {"init",
            opt.init.empty() ? std::string() : fs::absolute(opt.init).lexically_normal().string()},
           {"rig", *rigs.begin()},
           {"hz", hz},
           {"towns", towns},
           {"weathers", weathers},
           {"frames", m.frames},
           {"renderer_versions", rendererVersions(m)}}
          .dump(2));
}

// What the run is about to do, and the settings that change what it learns from.
void logPlan(const TrainOptions& opt, const MileConfig& cfg, const SequenceSpec& spec,
             SequenceLoader& loader, int64_t total, bool fit_to_time, int ranks) {
  spdlog::info("training {} on {} ({} windows of {} frames, {} camera(s)): {} steps of {}{}{}",
               opt.preset, opt.data, loader.windows(), spec.length, loader.cameras(),
               fit_to_time ? std::string("as many as fit") : std::to_string(total),
               static_cast<int64_t>(cfg.batch_size) * ranks,
               ranks > 1 ? fmt::format(" ({} ranks of {})", ranks, cfg.batch_size) : std::string(),
               cfg.precision == "fp32" ? std::string() : ", forward pass in " + cfg.precision);
  if (cfg.precision == "bf16" && !mile::cpuHasBf16())
    spdlog::warn(
        "precision bf16: this CPU has no AVX512-BF16 or AMX, so bfloat16 is emulated and the "
        "forward pass runs about 10x slower than fp32 (docs/training.md)");
  if (cfg.loss.action_obstacle_weight != 1)
    spdlog::info(
        "action loss: frames with a vehicle or pedestrian in the lane ahead ({}-{} m, {} m either "
        "side) weigh {}",
        mile::kObstacleAheadFrom, mile::kObstacleAheadTo, mile::kObstacleHalfWidth,
        cfg.loss.action_obstacle_weight);
  if (spec.standstill_keep < 1)
    spdlog::info(
        "standstill: kept {} of {} windows with the ego at rest and the expert not accelerating "
        "throughout (keep {})",
        loader.sampler().standstillKept(), loader.sampler().standstillWindows(),
        spec.standstill_keep);
}

// One step's losses as logged: every rank's mean of the total, of each term
// and (with loss.action_obstacle_weight) of the share of frames it weighed.
struct StepLosses {
  Tensor logged;  // float64: total, terms..., [obstacle share]
  std::vector<std::string> terms;
  bool obstacles = false;
};

// The training loop from the run's first step to its last (or the clock's,
// or --stop-after's), with what it keeps between steps.
class TrainingLoop {
 public:
  TrainingLoop(const TrainOptions& opt, const MileConfig& cfg, const RunFiles& files,
               const mile::WorldInfo& world, mile::DataParallel* dp, SequenceLoader& loader,
               mile::MileModel& model, torch::optim::AdamW& adam, Checkpoint& state,
               bool fit_to_time, HeldOut* held_out)
      : opt_(opt),
        cfg_(cfg),
        files_(files),
        world_(world),
        dp_(dp),
        loader_(loader),
        model_(model),
        adam_(adam),
        state_(state),
        lead_(world.rank == 0),
        fit_to_time_(fit_to_time),
        first_step_(state.step),
        held_out_(held_out) {
    if (lead_) log_.open(files.metrics, std::ios::app);
  }

  TrainResult run();

 private:
  bool timeUp();
  StepLosses step(const Batch& batch, int64_t samples, double lr);
  bool replanDue() const;
  void replan();
  void logStep(const StepLosses& losses, double lr);
  void picture(const Batch& batch, const std::string& name);
  void checkpoint();

  const TrainOptions& opt_;
  const MileConfig& cfg_;
  const RunFiles& files_;
  const mile::WorldInfo& world_;
  mile::DataParallel* dp_;
  SequenceLoader& loader_;
  mile::MileModel& model_;
  torch::optim::AdamW& adam_;
  Checkpoint& state_;
  const bool lead_, fit_to_time_;
  const int64_t first_step_;
  HeldOut* held_out_;  // null without --held-out (and on every rank but 0)
  int64_t held_out_step_ = -1;
  const clk::time_point t_start_ = clk::now();
  clk::time_point t_log_ = clk::now();
  int64_t logged_samples_ = 0;
  double loss_value_ = 0;
  std::ofstream log_;
  // --minutes: when and at which step the schedule was last planned; after
  // step 20 it is planned again every kReplanSteps steps from the speed since.
  double plan_s_ = 0;
  int64_t plan_step_ = 0, shown_total_ = 0;  // shown_total_: the end the log last showed
  static constexpr int64_t kReplanSteps = 100;
  ProgressBar bar_{1, "step", "samples/s"};  // this process's steps (rank 0 draws it)
};

TrainResult TrainingLoop::run() {
  std::optional<Batch> last_batch;
  // The last step's losses when it was not logged: a run the clock ends
  // before log_every steps (a loaded machine) still has a line, and curves.
  // (A run --stop-after slices is logged as the whole run would be.)
  std::optional<std::pair<StepLosses, double>> unlogged;
  bool clock_ended = false;
  while (state_.step < state_.total) {
    if (timeUp()) {
      clock_ended = true;
      break;
    }
    if (opt_.stop_after > 0 && state_.step - first_step_ >= opt_.stop_after) break;
    const SequenceBatch sb = loader_.next();
    const Batch batch = toTensors(sb);
    const double lr =
        oneCycle(cfg_.optimiser.lr, cfg_.optimiser.pct_start, state_.step, state_.total);
    const StepLosses losses = step(batch, static_cast<int64_t>(sb.B) * world_.size, lr);
    if (fit_to_time_ && replanDue()) replan();
    if (lead_) {
      const auto done = static_cast<double>(state_.step - first_step_);
      bar_.setTotal(static_cast<double>(state_.total - first_step_));
      bar_.update(done, done * cfg_.batch_size * world_.size);
    }
    if (state_.step % opt_.log_every == 0 || state_.step == state_.total) {
      logStep(losses, lr);
      unlogged.reset();
    } else {
      unlogged.emplace(losses, lr);
    }
    if (opt_.picture_every > 0 && state_.step % opt_.picture_every == 0)
      picture(batch, "bev_" + std::to_string(state_.step) + ".png");
    if (state_.step % opt_.checkpoint_every == 0) checkpoint();
    if (opt_.picture_every > 0) last_batch = batch;
  }
  if (clock_ended && unlogged) logStep(unlogged->first, unlogged->second);
  // The last batch's pictures, however the run ended (steps done, time up, sliced).
  if (opt_.picture_every > 0 && last_batch) picture(*last_batch, "last.png");
  checkpoint();
  if (dp_) dp_->impl().barrier();  // rank 0's checkpoint is complete when any rank returns
  TrainResult res;
  res.steps = state_.step;
  res.total_steps = state_.total;
  res.wall_s = since(t_start_);
  res.samples_per_s = static_cast<double>(res.steps - first_step_) *
                      (static_cast<int64_t>(cfg_.batch_size) * world_.size) /
                      std::max(res.wall_s, 1e-9);
  res.loss = loss_value_;
  res.checkpoint = files_.checkpoint;
  // The curves once, at the end: drawing is not training's time.
  if (lead_) {
    const Chart curves = curvesChart(opt_.out);
    if (!curves.panels.empty())
      drawChartsOrWarn({curves}, "draw them later with `dreamtown plot " + opt_.out + "`");
  }
  return res;
}

// --minutes: rank 0's clock decides for every rank.
bool TrainingLoop::timeUp() {
  bool time_up = opt_.minutes > 0 && since(t_start_) > opt_.minutes * 60;
  if (dp_ && opt_.minutes > 0) {
    Tensor flag = torch::tensor({lead_ && time_up ? static_cast<float>(world_.size) : 0.0f});
    dp_->impl().average(flag);
    time_up = flag.item<float>() > 0.5f;
  }
  return time_up;
}

// Forward (under the run's precision), backward, gradients averaged across
// ranks, clipped, and the update; then the step's losses as logged (one small
// allreduce). Throws once the loss is not finite.
StepLosses TrainingLoop::step(const Batch& batch, int64_t samples, double lr) {
  for (auto& g : adam_.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
  const mile::MileOutput out = [&] {
    const mile::AutocastScope autocast(cfg_.precision);  // the forward pass only
    return model_->forward(batch.obs, batch.applied);
  }();
  const mile::Losses losses = mile::mileLosses(cfg_, out, batch.targets);
  adam_.zero_grad();
  losses.total.backward();
  if (dp_) dp_->impl().averageGradients(model_->parameters());
  if (cfg_.optimiser.grad_clip > 0)
    torch::nn::utils::clip_grad_norm_(model_->parameters(), cfg_.optimiser.grad_clip);
  adam_.step();
  ++state_.step;
  logged_samples_ += samples;
  StepLosses r;
  std::vector<Tensor> values{losses.total.detach()};
  for (const mile::LossTerm& t : losses.terms) {
    values.push_back(t.value.detach());
    r.terms.push_back(t.name);
  }
  r.obstacles = losses.obstacle_frames.defined();
  if (r.obstacles) values.push_back(losses.obstacle_frames.detach().to(losses.total.dtype()));
  r.logged = torch::stack(values).to(torch::kFloat64);
  if (dp_) dp_->impl().average(r.logged);
  loss_value_ = r.logged[0].item<double>();
  if (!std::isfinite(loss_value_))
    throw std::runtime_error("the loss is " + std::to_string(loss_value_) + " at step " +
                             std::to_string(state_.step) + " (lower optimiser.lr?)");
  return r;
}

bool TrainingLoop::replanDue() const {
  return state_.step == 3 || state_.step == 20 ||
         (state_.step > 20 && state_.step - plan_step_ >= kReplanSteps);
}

// The schedule over the steps that fit the time budget: first from steps
// 1-3, which include the loader's warm-up and so plan too few, then again
// from steps 4-20 for the time that is left, and from then on every
// kReplanSteps steps from the speed since the last plan, so that a
// machine that slows down (or speeds up) mid-run still ends its schedule
// on the clock. The first plan reaches step 20 at least, so that the
// second always comes (the clock still stops a run that has no time for it).
void TrainingLoop::replan() {
  const double elapsed = since(t_start_);
  const double per_step = (elapsed - plan_s_) / static_cast<double>(state_.step - plan_step_);
  const double left = std::max(0.0, opt_.minutes * 60 - elapsed);
  state_.total = std::max<int64_t>(std::max<int64_t>(state_.step == 3 ? 21 : 10, state_.step),
                                   state_.step + static_cast<int64_t>(left / per_step));
  plan_s_ = elapsed;
  plan_step_ = state_.step;
  if (dp_) {  // rank 0's estimate for every rank
    Tensor t = torch::tensor({lead_ ? static_cast<double>(state_.total) * world_.size : 0.0});
    dp_->impl().average(t);
    state_.total = static_cast<int64_t>(std::llround(t.item<double>()));
  }
  // The first two plans always; later ones when the end has moved by 1 %
  // or more since the log last showed it.
  if (state_.step <= 20 || std::abs(state_.total - shown_total_) * 100 >= shown_total_) {
    spdlog::info("{:.2f} s a step: {} steps fit {:.1f} minutes", per_step, state_.total,
                 opt_.minutes);
    shown_total_ = state_.total;
  }
}

// A line of metrics.jsonl (rank 0) and of the log.
void TrainingLoop::logStep(const StepLosses& losses, double lr) {
  json terms = json::object();
  for (size_t i = 0; i < losses.terms.size(); ++i)
    terms[losses.terms[i]] = losses.logged[static_cast<int64_t>(i) + 1].item<double>();
  const double sps = logged_samples_ / std::max(since(t_log_), 1e-9);
  json line{{"step", state_.step},  {"loss", loss_value_},      {"terms", terms}, {"lr", lr},
            {"samples_per_s", sps}, {"wall_s", since(t_start_)}};
  // loss.action_obstacle_weight: the share of this step's frames it weighed.
  if (losses.obstacles)
    line["obstacle_frames"] =
        losses.logged[static_cast<int64_t>(losses.terms.size()) + 1].item<double>();
  if (lead_) log_ << line.dump() << "\n";
  log_.flush();
  bar_.clear();
  std::string parts;  // the terms as a person reads them: "bev 0.0123, speed 0.0045"
  for (const auto& [name, v] : terms.items())
    parts += fmt::format("{}{} {:.4f}", parts.empty() ? "" : ", ", name, v.get<double>());
  spdlog::info("step {}/{}: loss {:.4f} ({}), lr {:.2e}, {:.1f} samples/s, ETA {}", state_.step,
               state_.total, loss_value_, parts, lr, sps, bar_.eta());
  t_log_ = clk::now();
  logged_samples_ = 0;
}

// RUN/pictures/`name` (rank 0).
void TrainingLoop::picture(const Batch& batch, const std::string& name) {
  if (lead_) mile::writePictures(model_, batch, (fs::path(opt_.out) / "pictures" / name).string());
}

// Rank 0 the run's checkpoint, every other rank its RNG state.
void TrainingLoop::checkpoint() {
  state_.sampler = loader_.state();
  if (lead_) {
    mile::saveCheckpoint(files_.checkpoint, model_, adam_, state_);
    if (held_out_ && held_out_step_ != state_.step) {
      appendLine(files_.held_out, held_out_->measure(model_, state_.step).dump());
      held_out_step_ = state_.step;
    }
  } else {
    mile::saveRankRng(files_.checkpoint, world_.rank);
  }
}

}  // namespace

TrainResult train(const TrainOptions& opt) {
  const MileConfig cfg = resolvedConfig(opt);
  const RunFiles files = openRunDir(opt, cfg);
  // Data-parallel ranks (env or mpirun); rank 0 alone writes the run's files.
  const mile::WorldInfo world = mile::worldFromEnv();
  const std::unique_ptr<mile::DataParallel> dp = joinRanks(world);
  const bool lead = world.rank == 0;
  if (!lead) spdlog::set_level(spdlog::level::warn);  // one log: rank 0's
  if (lead) writeFileAtomic(files.config, files.yaml);

  torch::manual_seed(static_cast<uint64_t>(cfg.seed));
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(opt.threads > 0 ? opt.threads : std::max(1, cores / world.size));
  const SequenceSpec spec = sequenceSpec(cfg);
  const std::unique_ptr<SequenceLoader> loader = openLoader(opt, cfg, spec, world);
  std::unique_ptr<HeldOut> held_out;  // checked before any work
  if (lead && !opt.held_out.empty()) held_out = std::make_unique<HeldOut>(opt, cfg, spec, *loader);

  mile::MileModel model(cfg);
  model->train();
  if (!opt.init.empty()) {
    mile::initFrom(opt.init, cfg, model);
    spdlog::info("weights from {}", opt.init);
  }
  torch::optim::AdamW adam(model->parameters(), adamOptions(cfg));
  if (dp) alignRanks(*dp, model, cfg, world.rank);
  struct SyncOff {  // before dp goes
    ~SyncOff() { mile::setBatchNormSync({}); }
  } sync_off;
  Checkpoint state = startOrResume(opt, cfg, files, world.rank, model, adam, *loader);
  const bool fit_to_time = opt.minutes > 0 && opt.steps == 0 && !opt.resume;
  if (lead) writeDatasetJson(opt, loader->manifest());
  logPlan(opt, cfg, spec, *loader, state.total, fit_to_time, world.size);
  return TrainingLoop(opt, cfg, files, world, dp.get(), *loader, model, adam, state, fit_to_time,
                      held_out.get())
      .run();
}

}  // namespace dt
