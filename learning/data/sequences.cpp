#include "learning/data/sequences.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>
#include <stdexcept>

#include "world/bev.h"
#include "world/episode_file.h"
#include "world/render/semantic.h"
#include "world/util/input_error.h"

namespace dt {

namespace fs = std::filesystem;

// ---------------------------------------------------------------------------
// Sampler

namespace {

int strideOf(const Manifest& m, const SequenceSpec& spec) {
  if (m.episodes.empty()) throw std::invalid_argument("the dataset has no episodes");
  const double hz = m.episodes.front().hz;
  const double r = hz / spec.frequency_hz;
  if (spec.frequency_hz <= 0 || std::abs(r - std::round(r)) > 1e-6 || r < 1)
    throw std::invalid_argument("sequence.frequency_hz " + std::to_string(spec.frequency_hz) +
                                " does not divide the dataset's " + std::to_string(hz) + " Hz");
  for (const ManifestEpisode& e : m.episodes)
    if (std::abs(e.hz - hz) > 1e-9)
      throw std::invalid_argument(e.file + ": recorded at " + std::to_string(e.hz) +
                                  " Hz, the others at " + std::to_string(hz));
  return static_cast<int>(std::lround(r));
}

// A uniform number in [0, 1) from (seed, episode, start): splitmix64.
double windowDraw(uint64_t seed, uint64_t episode, uint64_t start) {
  uint64_t z = seed * 0x9e3779b97f4a7c15ull + (episode << 32) + start + 0x632be59bd9b4e019ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

SequenceSampler::SequenceSampler(const Manifest& m, const SequenceSpec& spec, uint64_t seed,
                                 const std::vector<EpisodeMotion>& motion)
    : seed_(seed), stride_(strideOf(m, spec)) {
  const bool rebalance = spec.standstill_keep < 1.0;
  if (rebalance && motion.size() != m.episodes.size())
    throw std::logic_error("SequenceSampler: standstill_keep < 1 needs every episode's motion");
  // + 1: a frame's action target is the control of the next tick (readWindow).
  const uint64_t reach =
      static_cast<uint64_t>(spec.length - 1) * static_cast<uint64_t>(stride_) + 1;
  for (size_t e = 0; e < m.episodes.size(); ++e) {
    if (!m.episodes[e].discarded.empty()) continue;
    for (const auto& [from, to] : m.episodes[e].usable)
      for (uint64_t s = from; s + reach < to; ++s) {
        if (rebalance) {
          const EpisodeMotion& v = motion[e];
          if (v.speed.size() < s + reach + 1 || v.acceleration.size() < s + reach + 1)
            throw std::invalid_argument(m.episodes[e].file + ": /ego/speed has " +
                                        std::to_string(v.speed.size()) +
                                        " frames, fewer than used");
          // Every frame the window reads, the last action target's included.
          bool still = true;
          for (uint64_t i = s; i <= s + reach && still; ++i)
            still = v.speed[i] <= spec.standstill_speed && v.acceleration[i] <= 0;
          if (still) {
            ++standstill_seen_;
            if (windowDraw(seed, e, s) >= spec.standstill_keep) continue;
            ++standstill_kept_;
          }
        }
        windows_.push_back({static_cast<uint32_t>(e), static_cast<uint32_t>(s)});
      }
  }
  if (windows_.empty())
    throw std::invalid_argument("no usable window of " + std::to_string(spec.length) +
                                " frames at stride " + std::to_string(stride_) +
                                " in the dataset (episodes too short, or all discarded)");
  shuffle();
}

void SequenceSampler::shuffle() {
  order_.resize(windows_.size());
  std::iota(order_.begin(), order_.end(), 0u);
  std::mt19937_64 rng(seed_ * 0x9e3779b97f4a7c15ull + state_.epoch);
  std::shuffle(order_.begin(), order_.end(), rng);
}

Window SequenceSampler::next() {
  if (state_.cursor >= order_.size()) {
    ++state_.epoch;
    state_.cursor = 0;
    shuffle();
  }
  return windows_[order_[state_.cursor++]];
}

void SequenceSampler::restore(const State& s) {
  state_ = s;
  shuffle();
}

// ---------------------------------------------------------------------------
// Reading one window

namespace {

// A few open files per thread: opening is cheap, reopening for every window is not free.
EpisodeReader& readerFor(const std::string& path) {
  thread_local std::map<std::string, std::unique_ptr<EpisodeReader>> open;
  auto it = open.find(path);
  if (it != open.end()) return *it->second;
  if (open.size() >= 16) open.clear();
  return *open.emplace(path, std::make_unique<EpisodeReader>(path)).first->second;
}

// `names`: the file's datasets (EpisodeReader::datasets()).
std::vector<std::string> cameraNames(const std::vector<std::string>& names) {
  std::vector<std::string> out;
  const std::string suffix = "/rgb";
  for (const std::string& n : names)
    if (n.rfind("/cameras/", 0) == 0 && n.size() > suffix.size() &&
        n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(n.substr(9, n.size() - 9 - suffix.size()));
  return out;  // datasets() is sorted, so the order is the same in every file
}

template <typename T>
T load(const std::vector<uint8_t>& b, size_t i) {
  T v;
  std::memcpy(&v, b.data() + i * sizeof(T), sizeof(T));
  return v;
}

}  // namespace

std::vector<EpisodeMotion> episodeMotion(const std::string& dir, const Manifest& m) {
  std::vector<EpisodeMotion> out(m.episodes.size());
  for (size_t e = 0; e < m.episodes.size(); ++e) {
    if (!m.episodes[e].discarded.empty()) continue;
    EpisodeReader& reader = readerFor((fs::path(dir) / m.episodes[e].file).string());
    const std::vector<uint8_t> b = reader.read("/ego/speed");
    out[e].speed.resize(b.size() / sizeof(float));
    std::memcpy(out[e].speed.data(), b.data(), out[e].speed.size() * sizeof(float));
    const std::vector<uint8_t> a = reader.read("/expert/action");  // (frames, 2)
    const size_t n = a.size() / (2 * sizeof(float));
    out[e].acceleration.resize(n);
    for (size_t i = 0; i < n; ++i) out[e].acceleration[i] = load<float>(a, 2 * i);
  }
  return out;
}

void modelImage(const uint8_t* rgb, int height, int width, int H, int W, float* out) {
  const cv::Mat src(height, width, CV_8UC3, const_cast<uint8_t*>(rgb));
  cv::Mat dst;
  cv::resize(src, dst, cv::Size(W, H), 0, 0, cv::INTER_AREA);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      for (int ch = 0; ch < 3; ++ch)
        out[(static_cast<size_t>(ch) * H + y) * W + x] = dst.at<cv::Vec3b>(y, x)[ch] / 255.0f;
}

void modelDepth(const uint16_t* mm, int height, int width, int H, int W, float* out) {
  const cv::Mat src(height, width, CV_16UC1, const_cast<uint16_t*>(mm));
  cv::Mat dst;
  cv::resize(src, dst, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      out[static_cast<size_t>(y) * W + x] = dst.at<uint16_t>(y, x) / 1000.0f;
}

uint8_t cameraClass(uint8_t semantic) {
  switch (static_cast<SemanticClass>(semantic)) {
    case SemanticClass::Road:
      return 1;
    case SemanticClass::RoadLine:
      return 2;
    case SemanticClass::Sidewalk:
      return 3;
    case SemanticClass::Vehicle:
      return 4;
    case SemanticClass::Pedestrian:
      return 5;
    case SemanticClass::TrafficLight:
      return 6;
    default:
      return 0;
  }
}

void modelSemantic(const uint8_t* semantic, int height, int width, int H, int W, uint8_t* out) {
  const cv::Mat src(height, width, CV_8UC1, const_cast<uint8_t*>(semantic));
  cv::Mat dst;
  cv::resize(src, dst, cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      out[static_cast<size_t>(y) * W + x] = cameraClass(dst.at<uint8_t>(y, x));
}

void scaleIntrinsics(float* K, double sx, double sy) {
  for (int i = 0; i < 3; ++i) {
    K[i] = static_cast<float>(K[i] * sx);          // row 0: u scales with the width
    K[3 + i] = static_cast<float>(K[3 + i] * sy);  // row 1: v with the height
  }
}

bool chosenFromFrame(const std::string& field) {
  return field == "expert/action" || field == "expert/control" || field == "expert/steer_noise" ||
         field == "ego/applied_action";
}

namespace {

// SequenceSpec::fields of one window, as stored, into batch row b.
void readFields(EpisodeReader& r, const std::string& path, int stride, uint32_t start,
                SequenceBatch& out, int b) {
  const size_t T = static_cast<size_t>(out.T), bs = static_cast<size_t>(b);
  for (auto& [name, f] : out.fields) {
    const std::vector<size_t> shape = r.shape("/" + name);
    if (r.dtype("/" + name) != f.type ||
        std::vector<size_t>(shape.begin() + 1, shape.end()) != f.frame)
      throw std::runtime_error(path + ": /" + name +
                               " has another dtype or shape than in the first episode");
    const size_t frame_bytes = f.bytes.size() / (static_cast<size_t>(out.B) * T);
    const uint32_t shift = chosenFromFrame(name) ? 1 : 0;
    for (size_t t = 0; t < T; ++t) {
      const std::vector<uint8_t> v = r.frame("/" + name, start + shift + t * stride);
      std::memcpy(&f.bytes[(bs * T + t) * frame_bytes], v.data(), frame_bytes);
    }
  }
}

}  // namespace

void readWindow(const std::string& dir, const ManifestEpisode& ep, int stride, uint32_t start,
                SequenceBatch& out, int b) {
  const std::string path = (fs::path(dir) / ep.file).string();
  EpisodeReader& r = readerFor(path);
  readFields(r, path, stride, start, out, b);
  if (!out.model_arrays) return;
  const std::vector<std::string> names = r.datasets();
  const std::vector<std::string> cams = cameraNames(names);
  const int T = out.T, N = out.N, H = out.H, W = out.W, G = out.bev, R = out.route;
  if (static_cast<int>(cams.size()) != N)
    throw std::runtime_error(path + ": " + std::to_string(cams.size()) + " cameras, expected " +
                             std::to_string(N));
  const size_t bs = static_cast<size_t>(b);
  for (int c = 0; c < N; ++c) {
    const std::string base = "/cameras/" + cams[static_cast<size_t>(c)];
    const std::vector<size_t> shape = r.shape(base + "/rgb");
    const double sy = static_cast<double>(H) / static_cast<double>(shape[1]);
    const double sx = static_cast<double>(W) / static_cast<double>(shape[2]);
    const std::vector<uint8_t> kb = r.read(base + "/intrinsics"), eb = r.read(base + "/extrinsics");
    float* K = &out.intrinsics[(bs * N + c) * 9];
    for (int i = 0; i < 9; ++i) K[i] = static_cast<float>(load<double>(kb, i));
    scaleIntrinsics(K, sx, sy);
    float* E = &out.extrinsics[(bs * N + c) * 16];
    for (int i = 0; i < 16; ++i) E[i] = static_cast<float>(load<double>(eb, i));
    for (int t = 0; t < T; ++t) {
      const size_t f = start + static_cast<size_t>(t * stride);
      const std::vector<uint8_t> rgb = r.frame(base + "/rgb", f);
      modelImage(rgb.data(), static_cast<int>(shape[1]), static_cast<int>(shape[2]), H, W,
                 &out.image[(((bs * T + t) * N + c) * 3) * H * W]);
      if (!out.depth.empty()) {
        const std::vector<uint8_t> bytes = r.frame(base + "/depth_mm", f);
        std::vector<uint16_t> mm(bytes.size() / sizeof(uint16_t));
        std::memcpy(mm.data(), bytes.data(), mm.size() * sizeof(uint16_t));
        modelDepth(mm.data(), static_cast<int>(shape[1]), static_cast<int>(shape[2]), H, W,
                   &out.depth[((bs * T + t) * N + c) * H * W]);
      }
      if (!out.semantic.empty()) {
        const std::vector<uint8_t> sem = r.frame(base + "/semantic", f);
        modelSemantic(sem.data(), static_cast<int>(shape[1]), static_cast<int>(shape[2]), H, W,
                      &out.semantic[((bs * T + t) * N + c) * H * W]);
      }
    }
  }
  const uint32_t span = static_cast<uint32_t>((T - 1) * stride + 1);
  // Frame f holds the observation after tick f and the control applied *for*
  // tick f, which the expert chose from frame f - 1. The action to learn from
  // observation f is the one chosen from it: frame f + 1's.
  const bool has_applied =
      std::find(names.begin(), names.end(), "/ego/applied_action") != names.end();
  const std::vector<uint8_t> speed = r.frames("/ego/speed", start, span),
                             action = r.frames("/expert/action", start + 1, span),
                             applied = has_applied
                                           ? r.frames("/ego/applied_action", start + 1, span)
                                           : action;
  for (int t = 0; t < T; ++t) {
    const size_t i = static_cast<size_t>(t * stride), o = bs * T + t;
    const size_t f = start + i;
    out.speed[o] = load<float>(speed, i);
    out.action[o * 2] = load<float>(action, 2 * i);
    out.action[o * 2 + 1] = load<float>(action, 2 * i + 1);
    out.applied[o * 2] = load<float>(applied, 2 * i);
    out.applied[o * 2 + 1] = load<float>(applied, 2 * i + 1);
    const std::vector<uint8_t> route = r.frame("/route_map", f);
    for (int p = 0; p < R * R; ++p) out.route_map[o * R * R + p] = route[p] / 255.0f;
    const std::vector<uint8_t> bits = r.frame("/bev/label", f);
    std::memcpy(&out.bev_bits[o * G * G], bits.data(), static_cast<size_t>(G * G));
    const std::vector<uint8_t> centre = r.frame("/bev/centre", f);
    std::memcpy(&out.centre[o * G * G], centre.data(), centre.size());
    const std::vector<uint8_t> off = r.frame("/bev/offset", f);  // (G, G, 2) -> (2, G, G)
    for (int p = 0; p < G * G; ++p)
      for (int ch = 0; ch < 2; ++ch)
        out.offset[(o * 2 + ch) * G * G + p] = load<float>(off, static_cast<size_t>(p * 2 + ch));
  }
}

// ---------------------------------------------------------------------------
// Loader

namespace {

// Each field's dtype and frame shape; throws InputError for a name that is
// not a per-frame dataset of the file, naming those that are.
std::map<std::string, SequenceBatch::FieldArray> shapesOfFields(
    EpisodeReader& r, const std::vector<std::string>& names, const std::string& file) {
  std::map<std::string, SequenceBatch::FieldArray> out;
  if (names.empty()) return out;
  const size_t frames = r.shape("/reward").at(0);
  std::vector<std::string> valid;
  for (const std::string& d : r.datasets()) {
    const std::vector<size_t> s = r.shape(d);
    // Per frame: one entry a frame (actors/rows has one a row, not a frame).
    if (!s.empty() && s[0] == frames && d != "/actors/rows") valid.push_back(d.substr(1));
  }
  for (const std::string& n : names) {
    if (std::find(valid.begin(), valid.end(), n) == valid.end()) {
      std::string list;
      for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
      throw InputError("field '" + n + "' is not a per-frame field of " + file +
                       "; valid: " + list);
    }
    const std::vector<size_t> s = r.shape("/" + n);
    out[n] = {r.dtype("/" + n), std::vector<size_t>(s.begin() + 1, s.end()), {}};
  }
  return out;
}

}  // namespace

struct SequenceLoader::Job {
  uint64_t index = 0;
  std::vector<Window> windows;
  SequenceBatch batch;
  bool done = false;
  std::string error;
  bool bad_input = false;  // the error is a damaged or malformed file (InputError)
};

SequenceLoader::SequenceLoader(const std::string& dir, const SequenceSpec& spec, int batch_size,
                               uint64_t seed, int workers, int prefetch, int shard, int shards)
    : dir_(dir),
      manifest_(readManifests(dir)),
      spec_(spec),
      batch_(batch_size),
      prefetch_(std::max(1, prefetch)),
      shard_(shard),
      shards_(shards),
      sampler_(
          manifest_, spec, seed,
          spec.standstill_keep < 1 ? episodeMotion(dir, manifest_) : std::vector<EpisodeMotion>{}) {
  if (batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
  if (shards < 1 || shard < 0 || shard >= shards)
    throw std::invalid_argument("shard " + std::to_string(shard) + " of " + std::to_string(shards));
  for (const ManifestEpisode& e : manifest_.episodes)
    if (e.discarded.empty()) {
      EpisodeReader& r = readerFor((fs::path(dir) / e.file).string());
      cameras_ = static_cast<int>(cameraNames(r.datasets()).size());
      fields_ = shapesOfFields(r, spec.fields, e.file);
      break;
    }
  for (int i = 0; i < std::max(1, workers); ++i) threads_.emplace_back([this] { work(); });
}

SequenceLoader::~SequenceLoader() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (std::thread& t : threads_) t.join();
}

SequenceSampler::State SequenceLoader::state() const {
  return returned_ ? returned_state_ : sampler_.state();
}

void SequenceLoader::restore(const SequenceSampler::State& s) {
  if (submitted_) throw std::logic_error("SequenceLoader::restore after the first batch");
  sampler_.restore(s);
}

void SequenceLoader::submit() {
  auto job = std::make_shared<Job>();
  job->index = submitted_++;
  for (int r = 0; r < shards_; ++r)
    for (int b = 0; b < batch_; ++b) {
      const Window w = sampler_.next();
      if (r == shard_) job->windows.push_back(w);
    }
  states_.push_back(sampler_.state());
  std::lock_guard<std::mutex> lock(mu_);
  in_flight_[job->index] = job;
  queue_.push_back(job);
  cv_.notify_all();
}

void SequenceLoader::work() {
  for (;;) {
    std::shared_ptr<Job> job;
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
      if (stop_) return;
      job = queue_.front();
      queue_.pop_front();
    }
    SequenceBatch& o = job->batch;
    o.B = batch_, o.T = spec_.length, o.N = cameras_, o.H = spec_.height, o.W = spec_.width;
    o.bev = kBevSize, o.route = kRouteSize;
    o.model_arrays = spec_.model_arrays;
    const size_t B = static_cast<size_t>(o.B), T = static_cast<size_t>(o.T),
                 N = static_cast<size_t>(o.N), G = static_cast<size_t>(o.bev);
    o.fields = fields_;
    for (auto& [name, f] : o.fields) {
      size_t n = B * T * dtypeSize(f.type);
      for (size_t d : f.frame) n *= d;
      f.bytes.assign(n, 0);
    }
    if (!spec_.model_arrays) {
      o.N = o.H = o.W = 0;
      o.windows.assign(B, {});
    }
    if (spec_.model_arrays) {
      o.image.assign(B * T * N * 3 * static_cast<size_t>(o.H * o.W), 0.f);
      o.intrinsics.assign(B * N * 9, 0.f);
      o.extrinsics.assign(B * N * 16, 0.f);
      o.route_map.assign(B * T * static_cast<size_t>(o.route * o.route), 0.f);
      o.speed.assign(B * T, 0.f);
      o.action.assign(B * T * 2, 0.f);
      o.applied.assign(B * T * 2, 0.f);
      o.bev_bits.assign(B * T * G * G, 0);
      o.centre.assign(B * T * G * G, 0.f);
      o.offset.assign(B * T * 2 * G * G, 0.f);
      if (spec_.depth) o.depth.assign(B * T * N * static_cast<size_t>(o.H * o.W), 0.f);
      if (spec_.semantic) o.semantic.assign(B * T * N * static_cast<size_t>(o.H * o.W), 0);
      o.windows.assign(B, {});
    }
    std::string error;
    bool bad_input = false;
    try {
      for (size_t b = 0; b < B; ++b) {
        const Window w = job->windows[b];
        readWindow(dir_, manifest_.episodes[w.episode], sampler_.stride(), w.start, o,
                   static_cast<int>(b));
        o.windows[b] = w;
      }
    } catch (const InputError& e) {
      error = e.what();
      bad_input = true;
    } catch (const std::exception& e) {
      error = e.what();
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      job->error = error;
      job->bad_input = bad_input;
      job->done = true;
    }
    cv_.notify_all();
  }
}

SequenceBatch SequenceLoader::next() {
  while (submitted_ < returned_ + static_cast<uint64_t>(prefetch_)) submit();
  std::shared_ptr<Job> job;
  {
    std::unique_lock<std::mutex> lock(mu_);
    job = in_flight_.at(returned_);
    cv_.wait(lock, [&] { return job->done; });
    in_flight_.erase(returned_);
  }
  returned_state_ = states_[returned_];
  ++returned_;
  if (job->bad_input) throw InputError("loading a training batch: " + job->error);
  if (!job->error.empty()) throw std::runtime_error("loading a training batch: " + job->error);
  return std::move(job->batch);
}

}  // namespace dt
