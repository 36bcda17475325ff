#include "learning/trainer.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <set>
#include <thread>

#include "learning/autocast.h"
#include "learning/distributed.h"
#include "learning/distributed_impl.h"
#include "learning/losses.h"
#include "learning/mile_config.h"
#include "learning/mile_model.h"
#include "learning/run_model.h"
#include "learning/sequences.h"
#include "learning/tensors.h"
#include "world/bev.h"
#include "world/io.h"
#include "world/plot.h"
#include "world/render/semantic.h"
#include "world/town_catalog.h"

namespace dt {

namespace fs = std::filesystem;
using json = nlohmann::json;
using clk = std::chrono::steady_clock;
using mile::Batch;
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

cv::Mat classImage(const Tensor& cls /* (S, S) int64 */) {
  const Tensor c = cls.to(torch::kInt64).contiguous();
  const int S = static_cast<int>(c.size(0));
  cv::Mat img(S, S, CV_8UC3);
  const int64_t* p = c.data_ptr<int64_t>();
  for (int y = 0; y < S; ++y)
    for (int x = 0; x < S; ++x) {
      const BevColour col = bevPalette(static_cast<int>(std::clamp<int64_t>(p[y * S + x], 0, 7)));
      img.at<cv::Vec3b>(y, x) = {col.b, col.g, col.r};
    }
  return img;
}

void label(cv::Mat& img, const std::string& s) {
  cv::putText(img, s, {4, 14}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
}

// Ground truth, prediction (posterior) and imagination (prior + own actions from
// the middle of the sequence) for the first sequence of a batch.
// Restores torch's RNG when it goes out of scope: pictures (imagination
// samples the prior) must not change what training draws next.
struct RngFork {
  Tensor saved;
  RngFork() {
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    saved = gen.get_state();
  }
  ~RngFork() {
    at::Generator gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(saved);
  }
};

// Depth in metres (h, w) as a colour map over [0, max] at (rows, cols); NaN black.
cv::Mat depthImage(const Tensor& metres, double max, int rows, int cols) {
  const Tensor m = metres.to(torch::kFloat32).contiguous();
  const Tensor unknown = m.isnan().to(torch::kUInt8).contiguous();
  const int h = static_cast<int>(m.size(0)), w = static_cast<int>(m.size(1));
  const cv::Mat d(h, w, CV_32F, m.data_ptr<float>()),
      mask(h, w, CV_8U, unknown.data_ptr<uint8_t>());
  cv::Mat u8, colour, out;
  d.convertTo(u8, CV_8U, 255.0 / max);
  cv::applyColorMap(u8, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), mask);
  cv::resize(colour, out, cv::Size(cols, rows), 0, 0, cv::INTER_NEAREST);
  return out;
}

// A tile of S x S: camera 0 of sequence 0 at step t on top, `mid` and
// `bottom` (each S x S / 3) below it.
cv::Mat cameraTile(const Batch& batch, int64_t t, int S, const cv::Mat& mid,
                   const cv::Mat& bottom) {
  const int h = S / 3;
  const Tensor rgb =
      batch.obs.image[0][t][0].permute({1, 2, 0}).mul(255).to(torch::kUInt8).contiguous();
  const cv::Mat img(static_cast<int>(rgb.size(0)), static_cast<int>(rgb.size(1)), CV_8UC3,
                    rgb.data_ptr<uint8_t>());
  cv::Mat bgr, top;
  cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
  cv::resize(bgr, top, cv::Size(S, h), 0, 0, cv::INTER_AREA);
  cv::Mat tile(S, S, CV_8UC3, cv::Scalar(0, 0, 0));
  top.copyTo(tile(cv::Rect(0, 0, S, h)));
  mid.copyTo(tile(cv::Rect(0, h, S, h)));
  bottom.copyTo(tile(cv::Rect(0, 2 * h, S, h)));
  return tile;
}

// With loss.depth: camera 0 of sequence 0 at step t over its depth (bins'
// range only) and the lifting's expected depth, a tile of S x S.
cv::Mat depthTile(const MileConfig& c, const Batch& batch, const mile::MileOutput& out, int64_t t,
                  int S) {
  const int h = S / 3;
  const double half = c.depth.step() / 2;
  Tensor gt = batch.targets.depth[0][t][0].clone();
  gt.masked_fill_(gt.lt(c.depth.min - half) | gt.ge(c.depth.max - half), NAN);
  const Tensor probs = out.depth[0][t][0].to(torch::kFloat32).softmax(0);  // (D, Hf, Wf)
  const Tensor pred = (probs * mile::depthBins(c).to(torch::kFloat32).view({-1, 1, 1})).sum(0);
  cv::Mat mid = depthImage(gt, c.depth.max, h, S), bottom = depthImage(pred, c.depth.max, h, S);
  label(mid, "depth");
  label(bottom, "lifted");
  return cameraTile(batch, t, S, mid, bottom);
}

// Camera classes (H, W) int64 as the semantic camera's colours of each
// group's main class, at (rows, cols).
cv::Mat cameraClassImage(const Tensor& classes, int rows, int cols) {
  static const SemanticClass shown[kCameraClasses] = {
      SemanticClass::Building,    SemanticClass::Road,    SemanticClass::RoadLine,
      SemanticClass::Sidewalk,    SemanticClass::Vehicle, SemanticClass::Pedestrian,
      SemanticClass::TrafficLight};
  const Tensor c = classes.to(torch::kInt64).contiguous();
  const int h = static_cast<int>(c.size(0)), w = static_cast<int>(c.size(1));
  const int64_t* p = c.data_ptr<int64_t>();
  cv::Mat img(h, w, CV_8UC3), out;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int k = static_cast<int>(std::clamp<int64_t>(p[y * w + x], 0, kCameraClasses - 1));
      const auto& col = semanticPalette()[static_cast<size_t>(shown[k])];
      img.at<cv::Vec3b>(y, x) = {col[2], col[1], col[0]};
    }
  cv::resize(img, out, cv::Size(cols, rows), 0, 0, cv::INTER_NEAREST);
  return out;
}

// With loss.camera_segmentation: camera 0 of sequence 0 at step t over its
// camera classes and the head's (upsampled as the loss does), a tile of S x S.
cv::Mat cameraClassTile(const Batch& batch, const mile::MileOutput& out, int64_t t, int S) {
  const int h = S / 3;
  const Tensor gt = batch.targets.semantic[0][t][0];
  namespace F = torch::nn::functional;
  const Tensor pred = F::interpolate(out.camera[0][t][0].to(torch::kFloat32).unsqueeze(0),
                                     F::InterpolateFuncOptions()
                                         .size(std::vector<int64_t>{gt.size(0), gt.size(1)})
                                         .mode(torch::kBilinear)
                                         .align_corners(false))
                          .squeeze(0)
                          .argmax(0);
  cv::Mat mid = cameraClassImage(gt, h, S), bottom = cameraClassImage(pred, h, S);
  label(mid, "camera classes");
  label(bottom, "camera head");
  return cameraTile(batch, t, S, mid, bottom);
}

void writePictures(mile::MileModel& model, const Batch& batch, const std::string& path) {
  fs::create_directories(fs::path(path).parent_path());
  const RngFork fork;
  torch::NoGradGuard ng;
  model->eval();
  const mile::MileOutput out = model->forward(batch.obs, batch.applied);
  model->train();
  if (!out.bev.logits.defined()) return;
  const int64_t T = out.bev.logits.size(1);
  const int64_t S = batch.targets.bev.size(2);
  auto up = [&](const Tensor& logits /* (C, s, s) */) {
    Tensor cls = logits.argmax(0);
    if (cls.size(0) != S)
      cls = torch::nn::functional::interpolate(cls.to(torch::kFloat32).unsqueeze(0).unsqueeze(0),
                                               torch::nn::functional::InterpolateFuncOptions()
                                                   .size(std::vector<int64_t>{S, S})
                                                   .mode(torch::kNearest))
                .squeeze()
                .to(torch::kInt64);
    return classImage(cls);
  };
  std::vector<cv::Mat> row_gt, row_pred, row_imag, row_depth, row_lifted, row_camera;
  const bool depth = out.depth.defined() && batch.targets.depth.defined();
  const bool camera = out.camera.defined() && batch.targets.semantic.defined();
  const int64_t t0 = std::max<int64_t>(0, T / 2 - 1);
  mile::Imagination im;
  bool imagined = false;
  if (out.h.defined() && T > 1) {
    im = model->imagine(out.h.select(1, t0).slice(0, 0, 1), out.s.select(1, t0).slice(0, 0, 1),
                        static_cast<int>(T - 1 - t0), 1,
                        out.read.defined() ? out.read.select(1, t0).slice(0, 0, 1) : out.read);
    imagined = true;
  }
  for (int64_t t = 0; t < T; ++t) {
    cv::Mat gt = classImage(batch.targets.bev[0][t]), pr = up(out.bev.logits[0][t]);
    label(gt, "GT t" + std::to_string(t));
    label(pr, "pred");
    row_gt.push_back(gt);
    row_pred.push_back(pr);
    cv::Mat ig(static_cast<int>(S), static_cast<int>(S), CV_8UC3, cv::Scalar(0, 0, 0));
    if (imagined && t > t0) {
      ig = up(im.bev.logits[0][0][t - t0 - 1]);
      label(ig, "imagined");
    }
    row_imag.push_back(ig);
    if (depth) row_depth.push_back(depthTile(model->config(), batch, out, t, static_cast<int>(S)));
    if (camera) row_camera.push_back(cameraClassTile(batch, out, t, static_cast<int>(S)));
    if (out.lifted.defined()) {
      row_lifted.push_back(up(out.lifted[0][t]));
      label(row_lifted.back(), "lifted head");
    }
  }
  cv::Mat a, b, c, d, e, sheet;
  cv::hconcat(row_gt, a);
  cv::hconcat(row_pred, b);
  cv::hconcat(row_imag, c);
  std::vector<cv::Mat> rows{a, b, c};
  if (!row_lifted.empty()) {
    cv::hconcat(row_lifted, e);
    rows.push_back(e);
  }
  if (depth) {
    cv::hconcat(row_depth, d);
    rows.push_back(d);
  }
  if (camera) {
    cv::Mat f;
    cv::hconcat(row_camera, f);
    rows.push_back(f);
  }
  cv::vconcat(rows, sheet);
  std::vector<uchar> png;
  cv::imencode(".png", sheet, png);
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

void writeCurves(const std::string& run) {
  std::ifstream in((fs::path(run) / "metrics.jsonl").string());
  std::map<std::string, PlotSeries> terms;
  PlotSeries lr{"lr", {}, {}}, total{"loss", {}, {}};
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const json j = json::parse(line);
    const double step = j.at("step").get<double>();
    total.x.push_back(step);
    total.y.push_back(j.at("loss").get<double>());
    lr.x.push_back(step);
    lr.y.push_back(j.at("lr").get<double>());
    for (const auto& [k, v] : j.at("terms").items()) {
      PlotSeries& s = terms[k];
      s.name = k;
      s.x.push_back(step);
      s.y.push_back(v.get<double>());
    }
  }
  if (total.x.empty()) return;
  PlotPanel p1{PlotPanel::Kind::Lines, "total loss (weighted)", "step", "loss", {total}, {}, true};
  PlotPanel p2{PlotPanel::Kind::Lines, "loss terms (unweighted)", "step", "value", {}, {}, true};
  for (auto& [k, s] : terms) p2.series.push_back(s);
  PlotPanel p3{PlotPanel::Kind::Lines, "learning rate (OneCycle)", "step", "lr", {lr}, {}, false};
  writePlots((fs::path(run) / "curves.png").string(), {p1, p2, p3}, 3);
}

struct Checkpoint {
  int64_t step = 0, total = 0;
  SequenceSampler::State sampler;
};

Tensor rngState() {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void setRngState(const Tensor& t) {
  at::Generator gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(t);
}

// --data as absolute paths: "DIR" or "DIR1,DIR2,..." (agents/dataset.h).
std::string absoluteDataPaths(const std::string& data) {
  std::string out;
  for (const std::string& dir : datasetDirs(data))
    out += (out.empty() ? "" : ",") + fs::absolute(dir).string();
  return out;
}

// Data-parallel ranks draw their own noise: rank r > 0 keeps its RNG state
// beside the checkpoint (rank 0's is inside it).
std::string rankRngPath(const std::string& ckpt, int rank) {
  return (fs::path(ckpt).parent_path() / ("rng.rank" + std::to_string(rank) + ".pt")).string();
}

void saveRankRng(const std::string& ckpt, int rank) {
  torch::serialize::OutputArchive a;
  a.write("rng", rngState());
  const std::string path = rankRngPath(ckpt, rank), partial = path + ".partial";
  fs::create_directories(fs::path(path).parent_path());
  a.save_to(partial);
  fs::rename(partial, path);
}

void loadRankRng(const std::string& ckpt, int rank) {
  torch::serialize::InputArchive a;
  const std::string path = rankRngPath(ckpt, rank);
  try {
    a.load_from(path);
  } catch (const std::exception& e) {
    throw InputError(
        path + ": rank " + std::to_string(rank) +
        "'s RNG state is missing or unreadable: resume with the run's number of ranks");
  }
  Tensor t;
  a.read("rng", t);
  setRngState(t);
}

void saveCheckpoint(const std::string& path, mile::MileModel& model, torch::optim::AdamW& opt,
                    const Checkpoint& c) {
  torch::serialize::OutputArchive root, m, o;
  model->save(m);
  opt.save(o);
  root.write("model", m);
  root.write("optimiser", o);
  root.write("step", torch::tensor(c.step, torch::kInt64));
  root.write("total_steps", torch::tensor(c.total, torch::kInt64));
  root.write("sampler_epoch", torch::tensor(static_cast<int64_t>(c.sampler.epoch), torch::kInt64));
  root.write("sampler_cursor",
             torch::tensor(static_cast<int64_t>(c.sampler.cursor), torch::kInt64));
  root.write("rng", rngState());
  fs::create_directories(fs::path(path).parent_path());
  const std::string partial = path + ".partial";
  root.save_to(partial);
  fs::rename(partial, path);
}

Checkpoint loadCheckpoint(const std::string& path, mile::MileModel& model,
                          torch::optim::AdamW& opt) {
  torch::serialize::InputArchive root, m, o;
  try {
    root.load_from(path);
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable checkpoint (" + std::string(e.what()).substr(0, 200) +
                     ")");
  }
  root.read("model", m);
  root.read("optimiser", o);
  model->load(m);
  opt.load(o);
  auto number = [&](const char* key) {
    Tensor t;  // a fresh tensor each time: read() fills the one it is given
    root.read(key, t);
    return t.item<int64_t>();
  };
  Checkpoint c;
  c.step = number("step");
  c.total = number("total_steps");
  c.sampler.epoch = static_cast<uint64_t>(number("sampler_epoch"));
  c.sampler.cursor = static_cast<uint64_t>(number("sampler_cursor"));
  Tensor t;
  root.read("rng", t);
  setRngState(t);
  return c;
}

std::string shapeText(const Tensor& t) {
  std::string s;
  for (int64_t d : t.sizes()) s += (s.empty() ? "" : "x") + std::to_string(d);
  return s;
}

// What the policy reads beside [h_t, s_t], in the order of its input.
std::vector<std::string> policyReads(const MileConfig& c) {
  std::vector<std::string> r;
  if (c.readsEmbedding()) r.push_back("x_t");
  if (c.readsLifted()) r.push_back("lifted");
  return r;
}

// --init: another run's weights as the starting point. Every parameter and
// buffer is copied by name and must have this config's shape, but for one
// case: where this config's policy reads more beside [h_t, s_t] than the
// other's, appended after what that one reads (e.g. policy.reads_lifted
// added), the policy's first layer takes the other's columns and zeros for
// the new inputs, so the run starts from the other's actions. The optimiser
// and the schedule start afresh.
void initFrom(const std::string& checkpoint, const MileConfig& cfg, mile::MileModel& model) {
  if (!fs::is_regular_file(checkpoint))
    throw InputError("--init " + checkpoint + ": no such checkpoint (RUN/checkpoints/last.pt)");
  const mile::RunModel src = mile::loadRunModel(checkpoint);
  const std::vector<std::string> reads = policyReads(cfg), src_reads = policyReads(src.cfg);
  const bool grows = reads.size() > src_reads.size() &&
                     std::equal(src_reads.begin(), src_reads.end(), reads.begin());
  torch::NoGradGuard no_grad;
  const auto copy = [&](const torch::OrderedDict<std::string, Tensor>& to,
                        const torch::OrderedDict<std::string, Tensor>& from, const char* what) {
    for (const auto& item : to) {
      const Tensor* f = from.find(item.key());
      if (!f)
        throw InputError("--init " + checkpoint + ": has no " + what + " " + item.key() +
                         ": a model of another structure (its config.yaml)");
      Tensor dst = item.value();
      if (grows && item.key() == "policy.net.0.weight" && f->dim() == 2 &&
          f->size(0) == dst.size(0) && f->size(1) == src.cfg.policyInputSize() &&
          dst.size(1) == cfg.policyInputSize()) {
        dst.zero_();
        dst.slice(1, 0, f->size(1)).copy_(*f);
        spdlog::info(
            "--init: the policy's first layer takes {} input columns from {}, {} new ones "
            "start at zero",
            f->size(1), checkpoint, dst.size(1) - f->size(1));
        continue;
      }
      if (!f->sizes().equals(item.value().sizes()))
        throw InputError("--init " + checkpoint + ": " + what + " " + item.key() + " is " +
                         shapeText(*f) + ", this config's is " + shapeText(item.value()) +
                         ": a model of other sizes (its config.yaml)");
      dst.copy_(*f);
    }
    if (from.size() != to.size())
      throw InputError("--init " + checkpoint + ": " + std::to_string(from.size()) + " " + what +
                       "s, this config has " + std::to_string(to.size()));
  };
  copy(model->named_parameters(), src.model->named_parameters(), "parameter");
  copy(model->named_buffers(), src.model->named_buffers(), "buffer");
  model->train();
}

// Keeps the metrics lines up to `step` (a resumed run logs the rest again).
void truncateMetrics(const std::string& path, int64_t step) {
  std::ifstream in(path);
  std::string line, kept;
  while (std::getline(in, line))
    if (!line.empty() && json::parse(line).at("step").get<int64_t>() <= step) kept += line + "\n";
  writeFileAtomic(path, kept);
}

}  // namespace

TrainResult train(const TrainOptions& opt) {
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
  fs::create_directories(opt.out);
  const std::string config_path = (fs::path(opt.out) / "config.yaml").string();
  const std::string ckpt = (fs::path(opt.out) / "checkpoints" / "last.pt").string();
  const std::string metrics = (fs::path(opt.out) / "metrics.jsonl").string();
  const std::string yaml = mileConfigYaml(cfg);
  if (opt.resume) {
    if (!fs::exists(ckpt))
      throw InputError(opt.out + ": nothing to resume (no checkpoints/last.pt)");
    std::ifstream f(config_path);
    std::stringstream ss;
    ss << f.rdbuf();
    if (ss.str() != yaml)
      throw InputError(opt.out + "/config.yaml differs from --preset " + opt.preset +
                       " with these --set values: resume with the run's own settings");
  } else if (fs::exists(ckpt)) {
    throw InputError(opt.out +
                     " already holds a run: pass --resume to continue it, or another --out");
  }
  // Data-parallel ranks (env or mpirun); rank 0 alone writes the run's files.
  const mile::WorldInfo world = mile::worldFromEnv();
  std::unique_ptr<mile::DataParallel> dp;
  if (world.size > 1) {
    spdlog::info("rank {} of {}: rendezvous at {}:{}", world.rank, world.size, world.master_addr,
                 world.master_port);
    dp = std::make_unique<mile::DataParallel>(world);
  }
  const bool lead = world.rank == 0;
  if (!lead) spdlog::set_level(spdlog::level::warn);  // one log: rank 0's
  if (lead) writeFileAtomic(config_path, yaml);

  torch::manual_seed(static_cast<uint64_t>(cfg.seed));
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  torch::set_num_threads(opt.threads > 0 ? opt.threads : std::max(1, cores / world.size));
  SequenceSpec spec;
  spec.length = cfg.sequence.length;
  spec.frequency_hz = cfg.sequence.frequency_hz;
  spec.standstill_keep = cfg.sequence.standstill_keep;
  spec.standstill_speed = cfg.sequence.standstill_speed;
  spec.height = cfg.image.height;
  spec.width = cfg.image.width;
  spec.depth = cfg.supervisesDepth();
  spec.semantic = cfg.supervisesCamera();
  std::unique_ptr<SequenceLoader> loader_ptr;
  try {
    loader_ptr = std::make_unique<SequenceLoader>(opt.data, spec, cfg.batch_size,
                                                  static_cast<uint64_t>(cfg.seed),
                                                  opt.loader_workers, 3, world.rank, world.size);
  } catch (const std::invalid_argument& e) {
    throw InputError(opt.data + ": " + e.what());
  }
  SequenceLoader& loader = *loader_ptr;

  mile::MileModel model(cfg);
  model->train();
  if (!opt.init.empty()) {
    initFrom(opt.init, cfg, model);
    spdlog::info("weights from {}", opt.init);
  }
  torch::optim::AdamW adam(model->parameters(),
                           torch::optim::AdamWOptions(cfg.optimiser.lr)
                               .betas({cfg.optimiser.beta1, cfg.optimiser.beta2})
                               .eps(cfg.optimiser.eps)
                               .weight_decay(cfg.optimiser.weight_decay));
  if (dp) {
    // The same initial weights everywhere (they are seeded alike; this makes
    // it so whatever the seed), then each rank its own noise.
    dp->impl().broadcast(model->parameters());
    dp->impl().broadcast(model->buffers());
    torch::manual_seed(static_cast<uint64_t>(cfg.seed) + 1000003ull * world.rank);
    mile::setBatchNormSync([&dp](const Tensor& t) { return dp->impl().sumAcrossRanks(t); });
  }
  struct SyncOff {  // before dp goes
    ~SyncOff() { mile::setBatchNormSync({}); }
  } sync_off;
  Checkpoint state;
  state.total = opt.steps > 0 ? opt.steps : cfg.optimiser.steps;
  if (opt.resume) {
    state = loadCheckpoint(ckpt, model, adam);
    if (!lead) loadRankRng(ckpt, world.rank);
    if (opt.steps > 0) state.total = opt.steps;  // extend (or cut short) the run's schedule
    loader.restore(state.sampler);
    if (lead) truncateMetrics(metrics, state.step);
    spdlog::info("resuming {} at step {} of {}", opt.out, state.step, state.total);
  } else if (lead) {
    writeFileAtomic(metrics, "");
  }
  const bool fit_to_time = opt.minutes > 0 && opt.steps == 0 && !opt.resume;
  if (lead) {  // what the run learnt from: MilePolicy drives with the same rig
    const Manifest& m = loader.manifest();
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
             {"init", opt.init.empty() ? std::string()
                                       : fs::absolute(opt.init).lexically_normal().string()},
             {"rig", *rigs.begin()},
             {"hz", hz},
             {"towns", towns},
             {"weathers", weathers},
             {"frames", m.frames}}
            .dump(2));
  }
  const int64_t global_batch = static_cast<int64_t>(cfg.batch_size) * world.size;
  spdlog::info("training {} on {} ({} windows of {} frames, {} camera(s)): {} steps of {}{}{}",
               opt.preset, opt.data, loader.windows(), spec.length, loader.cameras(),
               fit_to_time ? std::string("as many as fit") : std::to_string(state.total),
               global_batch,
               dp ? fmt::format(" ({} ranks of {})", world.size, cfg.batch_size) : std::string(),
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

  TrainResult res;
  const auto t_start = clk::now();
  auto t_log = clk::now();
  int64_t logged_samples = 0;
  double loss_value = 0;
  std::ofstream log;
  if (lead) log.open(metrics, std::ios::app);
  std::optional<Batch> last_batch;
  const int64_t first_step = state.step;
  // --minutes: when and at which step the schedule was last planned; after
  // step 20 it is planned again every kReplanSteps steps from the speed since.
  double plan_s = 0;
  int64_t plan_step = 0, shown_total = 0;  // shown_total: the end the log last showed
  constexpr int64_t kReplanSteps = 100;
  // Rank 0 the run's checkpoint and curves, every other rank its RNG state.
  const auto checkpoint = [&] {
    state.sampler = loader.state();
    if (lead) {
      saveCheckpoint(ckpt, model, adam, state);
      writeCurves(opt.out);
    } else {
      saveRankRng(ckpt, world.rank);
    }
  };
  while (state.step < state.total) {
    bool time_up = opt.minutes > 0 && since(t_start) > opt.minutes * 60;
    if (dp && opt.minutes > 0) {  // rank 0's clock decides for every rank
      Tensor flag = torch::tensor({lead && time_up ? static_cast<float>(world.size) : 0.0f});
      dp->impl().average(flag);
      time_up = flag.item<float>() > 0.5f;
    }
    if (time_up) break;
    if (opt.stop_after > 0 && state.step - first_step >= opt.stop_after) break;
    const SequenceBatch sb = loader.next();
    const Batch batch = toTensors(sb);
    const double lr = oneCycle(cfg.optimiser.lr, cfg.optimiser.pct_start, state.step, state.total);
    for (auto& g : adam.param_groups())
      static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    const mile::MileOutput out = [&] {
      const mile::AutocastScope autocast(cfg.precision);  // the forward pass only
      return model->forward(batch.obs, batch.applied);
    }();
    const mile::Losses losses = mile::mileLosses(cfg, out, batch.targets);
    adam.zero_grad();
    losses.total.backward();
    if (dp) dp->impl().averageGradients(model->parameters());
    if (cfg.optimiser.grad_clip > 0)
      torch::nn::utils::clip_grad_norm_(model->parameters(), cfg.optimiser.grad_clip);
    adam.step();
    ++state.step;
    logged_samples += static_cast<int64_t>(sb.B) * world.size;
    // The logged losses: every rank's mean (one small allreduce).
    std::vector<Tensor> values{losses.total.detach()};
    for (const mile::LossTerm& t : losses.terms) values.push_back(t.value.detach());
    const bool obstacles = losses.obstacle_frames.defined();
    if (obstacles) values.push_back(losses.obstacle_frames.detach().to(losses.total.dtype()));
    Tensor logged = torch::stack(values).to(torch::kFloat64);
    if (dp) dp->impl().average(logged);
    loss_value = logged[0].item<double>();
    if (!std::isfinite(loss_value))
      throw std::runtime_error("the loss is " + std::to_string(loss_value) + " at step " +
                               std::to_string(state.step) + " (lower optimiser.lr?)");
    if (fit_to_time && (state.step == 3 || state.step == 20 ||
                        (state.step > 20 && state.step - plan_step >= kReplanSteps))) {
      // The schedule over the steps that fit the time budget: first from steps
      // 1-3, which include the loader's warm-up and so plan too few, then again
      // from steps 4-20 for the time that is left, and from then on every
      // kReplanSteps steps from the speed since the last plan, so that a
      // machine that slows down (or speeds up) mid-run still ends its schedule
      // on the clock. The first plan reaches step 20 at least, so that the
      // second always comes (the clock still stops a run that has no time for it).
      const double elapsed = since(t_start);
      const double per_step = (elapsed - plan_s) / static_cast<double>(state.step - plan_step);
      const double left = std::max(0.0, opt.minutes * 60 - elapsed);
      state.total = std::max<int64_t>(std::max<int64_t>(state.step == 3 ? 21 : 10, state.step),
                                      state.step + static_cast<int64_t>(left / per_step));
      plan_s = elapsed;
      plan_step = state.step;
      if (dp) {  // rank 0's estimate for every rank
        Tensor t = torch::tensor({lead ? static_cast<double>(state.total) * world.size : 0.0});
        dp->impl().average(t);
        state.total = static_cast<int64_t>(std::llround(t.item<double>()));
      }
      // The first two plans always; later ones when the end has moved by 1 %
      // or more since the log last showed it.
      if (state.step <= 20 || std::abs(state.total - shown_total) * 100 >= shown_total) {
        spdlog::info("{:.2f} s a step: {} steps fit {} minutes", per_step, state.total,
                     opt.minutes);
        shown_total = state.total;
      }
    }
    if (state.step % opt.log_every == 0 || state.step == state.total) {
      json terms = json::object();
      for (size_t i = 0; i < losses.terms.size(); ++i)
        terms[losses.terms[i].name] = logged[static_cast<int64_t>(i) + 1].item<double>();
      const double sps = logged_samples / std::max(since(t_log), 1e-9);
      json line{{"step", state.step}, {"loss", loss_value},   {"terms", terms},
                {"lr", lr},           {"samples_per_s", sps}, {"wall_s", since(t_start)}};
      // loss.action_obstacle_weight: the share of this step's frames it weighed.
      if (obstacles)
        line["obstacle_frames"] =
            logged[static_cast<int64_t>(losses.terms.size()) + 1].item<double>();
      if (lead) log << line.dump() << "\n";
      log.flush();
      spdlog::info("step {}/{}: loss {:.4f} ({}), lr {:.2e}, {:.1f} samples/s", state.step,
                   state.total, loss_value, terms.dump(), lr, sps);
      t_log = clk::now();
      logged_samples = 0;
    }
    if (lead && opt.picture_every > 0 && state.step % opt.picture_every == 0)
      writePictures(
          model, batch,
          (fs::path(opt.out) / "pictures" / ("bev_" + std::to_string(state.step) + ".png"))
              .string());
    if (state.step % opt.checkpoint_every == 0) checkpoint();
    if (opt.picture_every > 0) last_batch = batch;
  }
  // The last batch's pictures, however the run ended (steps done, time up, sliced).
  if (lead && opt.picture_every > 0 && last_batch)
    writePictures(model, *last_batch, (fs::path(opt.out) / "pictures" / "last.png").string());
  checkpoint();
  if (dp) dp->impl().barrier();  // rank 0's checkpoint is complete when any rank returns
  res.steps = state.step;
  res.total_steps = state.total;
  res.wall_s = since(t_start);
  res.samples_per_s =
      static_cast<double>(res.steps - first_step) * global_batch / std::max(res.wall_s, 1e-9);
  res.loss = loss_value;
  res.checkpoint = ckpt;
  return res;
}

}  // namespace dt
