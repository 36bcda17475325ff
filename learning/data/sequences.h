// Training sequences from a collected dataset (docs/datasets.md): windows of
// T frames at the model's stride inside the cleaning rule's usable spans, in a
// seeded order that a checkpoint can resume, read by background threads into
// plain arrays the trainer wraps as tensors. Torch-free.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "agents/dataset/dataset.h"
#include "world/episode_file.h"

namespace dt {

struct SequenceSpec {
  int length = 12;                // T frames
  double frequency_hz = 5;        // the model's rate; the dataset's hz must be a multiple
  int height = 320, width = 832;  // images are resized to this (cv::INTER_AREA)
  // Behaviour cloning's inertia: a quarter of an expert's frames can be the ego
  // waiting at rest, where the data say "brake" whatever the scene. Windows in
  // which the ego never exceeds `standstill_speed` and the expert never
  // accelerates are kept with this probability (a seeded choice per window);
  // windows where it starts or stops, and those at rest where the expert
  // says go (a learner stuck in a DAgger dataset), are always kept. 1 keeps
  // every window.
  double standstill_keep = 1.0;
  double standstill_speed = 0.5;  // m/s
  // Also read each camera's depth (SequenceBatch::depth), for loss.depth.
  bool depth = false;
  // Also read each camera's semantic image (SequenceBatch::semantic), for
  // loss.camera_segmentation.
  bool semantic = false;
  // The model's arrays (image, route map, speed, actions, BEV; the trainer's);
  // off when only `fields` are wanted.
  bool model_arrays = true;
  // Fields of the episode file read as stored (SequenceBatch::fields; Python's
  // dreamtown.data): any per-frame dataset, "cameras/front/rgb", "bev/label",
  // "ego/pose", ... What the expert chose and the vehicle drove with
  // (expert/action, expert/control, expert/steer_noise, ego/applied_action)
  // is read as the trainer reads its actions: the one chosen from frame t,
  // which the file holds at frame t + 1.
  std::vector<std::string> fields;
};

// Whether a field is one chosen from a frame (stored one frame later).
bool chosenFromFrame(const std::string& field);

struct EpisodeMotion {
  std::vector<float> speed, acceleration;  // per frame
};

// One sequence window: frames start, start + stride, ... of one episode file.
struct Window {
  uint32_t episode = 0;  // index into the manifest's episodes
  uint32_t start = 0;
};

// The order sequences are drawn in: every window once per epoch, shuffled
// with (seed, epoch). The state is two numbers, saved with a checkpoint.
class SequenceSampler {
 public:
  struct State {
    uint64_t epoch = 0, cursor = 0;
  };
  // `motion` holds each episode's speeds and actions (episodeMotion); needed
  // only when spec.standstill_keep < 1.
  SequenceSampler(const Manifest& m, const SequenceSpec& spec, uint64_t seed,
                  const std::vector<EpisodeMotion>& motion = {});
  Window next();
  size_t windows() const { return windows_.size(); }
  // Windows at rest throughout with the expert never accelerating, before
  // and after the standstill_keep choice.
  size_t standstillWindows() const { return standstill_seen_; }
  size_t standstillKept() const { return standstill_kept_; }
  int stride() const { return stride_; }
  const State& state() const { return state_; }
  void restore(const State& s);

 private:
  void shuffle();
  std::vector<Window> windows_;
  std::vector<uint32_t> order_;
  uint64_t seed_;
  int stride_ = 1;
  size_t standstill_seen_ = 0, standstill_kept_ = 0;
  State state_;
};

// Every episode's /ego/speed (m/s per frame) and the acceleration of its
// /expert/action, empty for discarded episodes.
std::vector<EpisodeMotion> episodeMotion(const std::string& dir, const Manifest& m);

// B sequences, row-major arrays with leading (B, T); N cameras of the rig.
struct SequenceBatch {
  int B = 0, T = 0, N = 0, H = 0, W = 0, bev = 0, route = 0;
  std::vector<float> image;       // (B, T, N, 3, H, W) RGB in [0, 1]
  std::vector<float> intrinsics;  // (B, N, 3, 3) of the resized images
  std::vector<float> extrinsics;  // (B, N, 4, 4) camera to ego
  std::vector<float> route_map;   // (B, T, 1, route, route) in [0, 1]
  std::vector<float> speed;       // (B, T, 1) m/s
  std::vector<float> action;  // (B, T, 2) the expert's (acceleration, steering) chosen from frame t
  // (B, T, 2) the action the vehicle drove with from frame t: the transition's
  // a_t. The expert's but under steering noise or a DAgger learner; datasets
  // without /ego/applied_action give the expert's.
  std::vector<float> applied;
  std::vector<uint8_t> bev_bits;  // (B, T, bev, bev) bit k = class k
  std::vector<float> centre;      // (B, T, 1, bev, bev)
  std::vector<float> offset;      // (B, T, 2, bev, bev) pixels (row, col as stored)
  // (B, T, N, H, W) metres along the optical axis at the model's image size
  // (modelDepth); empty unless the spec asks for depth. readWindow fills it
  // when it is sized.
  std::vector<float> depth;
  // (B, T, N, H, W) camera class (cameraClass) at the model's image size
  // (modelSemantic); empty unless the spec asks for it.
  std::vector<uint8_t> semantic;
  std::vector<Window> windows;  // where each sequence came from
  // SequenceSpec::fields: (B, T, frame shape...) in the file's dtype.
  struct FieldArray {
    Dtype type = Dtype::U8;
    std::vector<size_t> frame;  // one frame's shape
    std::vector<uint8_t> bytes;
  };
  std::map<std::string, FieldArray> fields;
  bool model_arrays = true;
};

// A camera's RGB (height x width x 3, 8-bit) as the model reads it: resized to
// H x W (INTER_AREA), planar (3, H, W) in [0, 1]. Training and driving share it.
void modelImage(const uint8_t* rgb, int height, int width, int H, int W, float* out);
// The camera classes loss.camera_segmentation learns: the semantic camera's
// classes (world/render/semantic.h) grouped as other (0), road (1), lane
// marking (2), sidewalk (3), vehicle (4), pedestrian (5), traffic light (6).
constexpr int kCameraClasses = 7;
uint8_t cameraClass(uint8_t semantic);
// A camera's semantic image (height x width class ids) at H x W: each pixel
// the nearest source pixel's class, grouped by cameraClass.
void modelSemantic(const uint8_t* semantic, int height, int width, int H, int W, uint8_t* out);
// A camera's depth_mm (height x width) at H x W: each pixel the nearest
// source pixel's depth (no blending across an object's edge), in metres.
void modelDepth(const uint16_t* mm, int height, int width, int H, int W, float* out);
// A row-major 3x3 K for the image scaled by sx (width) and sy (height).
void scaleIntrinsics(float* K, double sx, double sy);

// Reads one window (tests and the loader's threads). Throws naming the file.
void readWindow(const std::string& dir, const ManifestEpisode& ep, int stride, uint32_t start,
                SequenceBatch& into, int b);

// Batches in sampler order whatever the threads' timing: batch k is always
// the same. `workers` threads read ahead up to `prefetch` batches.
class SequenceLoader {
 public:
  // With `shards` > 1 (data-parallel ranks) the sampler draws batch_size x
  // shards windows per batch and this loader reads only its `shard`'s slice,
  // so the ranks' batches together are one rank's batch of batch_size x shards.
  SequenceLoader(const std::string& dir, const SequenceSpec& spec, int batch_size, uint64_t seed,
                 int workers = 2, int prefetch = 4, int shard = 0, int shards = 1);
  ~SequenceLoader();
  SequenceLoader(const SequenceLoader&) = delete;
  SequenceLoader& operator=(const SequenceLoader&) = delete;
  SequenceBatch next();
  // The sampler state after the last batch next() returned (for a checkpoint),
  // and where to continue from (before the first next()).
  SequenceSampler::State state() const;
  void restore(const SequenceSampler::State& s);
  const Manifest& manifest() const { return manifest_; }
  size_t windows() const { return sampler_.windows(); }
  const SequenceSampler& sampler() const { return sampler_; }
  int cameras() const { return cameras_; }
  // Each of SequenceSpec::fields' dtype and frame shape, from the first kept
  // episode (every episode must match it).
  const std::map<std::string, SequenceBatch::FieldArray>& fieldShapes() const { return fields_; }

 private:
  struct Job;
  void work();
  void submit();
  std::string dir_;
  Manifest manifest_;
  SequenceSpec spec_;
  int batch_ = 0, cameras_ = 0, prefetch_ = 0, shard_ = 0, shards_ = 1;
  std::map<std::string, SequenceBatch::FieldArray> fields_;  // shapes, no bytes
  SequenceSampler sampler_;
  std::vector<SequenceSampler::State> states_;  // the sampler state after each submitted batch
  uint64_t submitted_ = 0, returned_ = 0;
  SequenceSampler::State returned_state_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Job>> queue_;              // waiting for a worker
  std::map<uint64_t, std::shared_ptr<Job>> in_flight_;  // by batch index
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace dt
