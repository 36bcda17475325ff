// MILE's settings: the model's sizes, the losses' weights, the optimiser and
// the ablations, read from configs/mile.yaml (compiled in) by preset name, from
// files with the same keys, and from `key=value` overrides. Torch-free: the CLI
// and eval/ include this header.
#pragma once

#include <string>
#include <vector>

namespace dt {

struct MileConfig {
  std::vector<std::string> applied;  // presets and files, in the order they were applied

  struct Image {
    int height = 0, width = 0;  // the model's input; cameras are resized to it
  } image;
  struct Sequence {
    int length = 0;  // T
    double frequency_hz = 0;
    double standstill_keep = 1;  // share of windows at rest throughout that are trained on
    double standstill_speed = 0.5;
  } sequence;
  int batch_size = 0;
  struct Encoder {
    std::vector<int> widths;  // 4 ResNet-18 stage widths
    int features = 0;         // C_e
    // The stride of the lifted features and depth: 8 (MILE), or 4 (not MILE:
    // the stride-4 stage joins the aggregation; 4x the frustum cells).
    int lift_stride = 8;
  } encoder;
  struct Depth {
    int bins = 0;  // D; bin k at min + k (max - min) / bins metres
    double min = 0, max = 0;
    double step() const { return (max - min) / bins; }  // metres between bins
  } depth;
  struct Bev {
    int size = 0;  // label pixels, square
    double resolution = 0;
    double ego_row = 0, ego_col = 0;  // pixel-centre coordinates of the ego
    int feature_downsample = 0;       // lifted grid = size / feature_downsample
    double z_min = 0, z_max = 0;
    int featureSize() const { return size / feature_downsample; }
  } bev;
  struct Route {
    int size = 0;
    std::vector<int> widths;
    int features = 0;
  } route;
  struct Speed {
    int features = 0;
    double normalisation = 0;
  } speed;
  struct Compress {
    std::vector<int> widths;
  } compress;
  int embedding = 0;  // x_t
  struct Rssm {
    int hidden = 0, state = 0, action_latent = 0;
    double min_std = 0, observation_dropout = 0;
    // The transition reads the policy's own previous action (no gradient)
    // instead of the expert's, in training as in closed loop: h_t then holds
    // no copy of the expert's last action for the policy to repeat.
    bool own_actions = false;
  } rssm;
  struct BevDecoder {
    int constant_size = 0;
    std::vector<int> widths;  // widths[0]: the constant; one x2 upsampling per further width
    int outputSize() const { return constant_size << (widths.size() - 1); }
  } bev_decoder;
  struct ImageDecoder {
    std::vector<int> widths;
  } image_decoder;
  struct Policy {
    std::vector<int> widths;
    // Not MILE: the policy reads x_t beside [h_t, s_t] (docs/training.md).
    bool reads_embedding = false;
    // Not MILE: the policy also reads the lifted grid's own head (loss.lifted)
    // in a window ahead of the ego, its vehicle, pedestrian and red-light
    // probabilities max-pooled to kLiftedReadRows x kLiftedReadCols cells,
    // without gradient to the head (docs/training.md).
    bool reads_lifted = false;
  } policy;
  struct Imagination {
    int steps = 0, samples = 0;
  } imagination;
  struct Loss {
    double action = 0, segmentation = 0, top_k = 0;
    // Not MILE: the action loss of a frame whose BEV label has a vehicle or
    // pedestrian in the ego's lane ahead (obstacleAheadFrames, learning/
    // losses.h) counts this many times as much as another frame's (1 = MILE).
    double action_obstacle_weight = 1;
    std::vector<double> class_weights;  // one per BEV class
    double instance = 0, centre = 0, offset = 0;
    double kl = 0, kl_balancing = 0, image = 0;
    // Not MILE: KL of each feature cell's histogram of the camera's depth to
    // the lifting's depth distribution (0: unsupervised, as MILE).
    double depth = 0;
    // Not MILE: a segmentation head on the lifted feature grid (before the
    // compression to x_t), the same weighted cross-entropy against the labels
    // max-pooled to the grid (0: not built, as MILE).
    double lifted = 0;
    // Not MILE: a segmentation head on the image encoder's features (the
    // ones the lifting splats), a weighted cross-entropy against the cameras'
    // semantic images grouped into kCameraClasses (learning/data/sequences.h), the
    // logits upsampled to the model's image size (0: not built, as MILE).
    double camera_segmentation = 0;
    std::vector<double> camera_class_weights;  // one per camera class
    // Not MILE: a head on what the policy reads ([h_t, s_t] and its read)
    // tells whether a vehicle or pedestrian is in the ego's lane ahead
    // (binary cross-entropy) and how far (L1 of the gap over the corridor's
    // length, on the frames with one; obstacleAheadGap, learning/losses.h),
    // each term with this weight (0: not built, as MILE).
    double obstacle_gap = 0;
  } loss;
  struct Optimiser {
    double lr = 0, weight_decay = 0, beta1 = 0, beta2 = 0, eps = 0, pct_start = 0, grad_clip = 0;
    int steps = 0;
  } optimiser;
  struct Ablation {
    bool single_frame = false, no_3d = false, no_kl = false, no_segmentation = false;
  } ablation;
  int seed = 0;
  std::string precision = "fp32";  // training's forward pass: fp32, or bf16 (learning/autocast.h)

  // Derived: what the model builds.
  bool hasRssm() const { return !ablation.single_frame; }
  bool hasBevDecoder() const { return !ablation.no_segmentation; }
  bool hasImageDecoder() const { return loss.image > 0; }
  bool supervisesDepth() const { return loss.depth > 0; }
  bool supervisesLifted() const { return loss.lifted > 0; }
  bool supervisesCamera() const { return loss.camera_segmentation > 0; }
  bool supervisesGap() const { return loss.obstacle_gap > 0; }
  int stateSize() const { return hasRssm() ? rssm.hidden + rssm.state : embedding; }
  bool readsEmbedding() const { return hasRssm() && policy.reads_embedding; }
  bool readsLifted() const { return hasRssm() && policy.reads_lifted; }
  // policy.reads_lifted's window: kLiftedReadAhead metres ahead of the ego's
  // centre, kLiftedReadHalfWidth either side, pooled to rows x cols cells.
  static constexpr double kLiftedReadAhead = 25.6, kLiftedReadHalfWidth = 4.0;
  static constexpr int kLiftedReadRows = 8, kLiftedReadCols = 5, kLiftedReadClasses = 3;
  static constexpr int liftedReadSize() {
    return kLiftedReadClasses * kLiftedReadRows * kLiftedReadCols;
  }
  // The window's lifted-grid cells, rows [row0, row1) and columns [col0, col1).
  struct CellWindow {
    long row0, row1, col0, col1;
  };
  CellWindow liftedReadWindow() const;
  int policyInputSize() const {
    return stateSize() + (readsEmbedding() ? embedding : 0) +
           (readsLifted() ? liftedReadSize() : 0);
  }
};

// `spec`: comma-separated preset names and YAML files, applied left to right
// over `defaults` ("tiny", "tiny,no_3d", "full,run.yaml"); then `overrides`,
// each "dotted.key=value" with a YAML value. Throws std::invalid_argument
// naming the key, preset or file and what would be valid.
MileConfig loadMileConfig(const std::string& spec = "full",
                          const std::vector<std::string>& overrides = {});

// The resolved settings as YAML with every key (a run's config.yaml); loading
// it as a file over any preset gives the same config back.
std::string mileConfigYaml(const MileConfig& config);

// The compiled-in configs/mile.yaml, and its preset names (full, tiny, the ablations).
const std::string& mileConfigText();
std::vector<std::string> milePresetNames();

}  // namespace dt
