// Offline BEV prediction quality of a trained run (FIERY-style IoU): on
// held-out episodes, the model observes `context` frames (posterior mean),
// then imagines `horizon` steps with the prior and its own actions; each
// step's decoded classes are compared with the labels (max-pooled to the
// decoder's resolution, as in the loss). IoU is intersection over union summed
// over every sequence, per class and per future step. Torch-free header.
#pragma once

#include <string>
#include <vector>

namespace dt {

struct BevEvalOptions {
  std::string checkpoint, data;
  int context = 5;         // observed steps at the model's rate (1 s at 5 Hz)
  int horizon = 10;        // imagined steps (2 s)
  int max_sequences = 64;  // windows evaluated, in the sampler's seeded order
  int batch = 4;
  // Also score the perfect lift (BevEvalResult::ceiling): what the lifted grid
  // can hold at the model's image size, whatever the weights.
  bool ceiling = false;
};

struct BevEvalResult {
  int sequences = 0;
  // false for a model without the RSSM or the BEV decoder (single_frame,
  // no_segmentation): the BEV figures stay empty, the policy's are filled.
  bool bev = true;
  double model_hz = 0, metres = 0;          // grid side in metres
  std::vector<std::string> classes;         // the reported classes
  std::vector<double> observed;             // IoU per class over the context frames
  std::vector<std::vector<double>> future;  // [step][class] IoU of the imagined frames
  std::vector<double> future_mean;          // per class over the horizon
  // The future imagined along the policy's own actions instead of the file's
  // (sampled from the prior), against the file's labels, which another
  // future made: a figure of its own, not a prediction's accuracy. Per class
  // over the horizon. `dreamtown imagine` scores own actions against a truth.
  std::vector<double> future_own_actions;
  // The same inside FIERY's short range, a 30 m x 30 m square centred on the
  // ego, clipped to our grid (which reaches 6.4 m behind the ego, 32 m ahead).
  // FIERY's 100 m range has no counterpart: our labels span 38.4 m.
  double near_m = 30;
  std::vector<double> observed_near, future_mean_near;
  // Not MILE (a run trained with loss.lifted > 0): IoU per class of the lifted
  // grid's own head over the observed frames, whole grid and near range, at
  // the grid's resolution; empty for other runs.
  std::vector<double> lifted, lifted_near;
  // With BevEvalOptions::ceiling, not MILE: the perfect lift of the observed
  // frames. The cameras' own classes (road, lane marking, vehicle,
  // pedestrian; learning/data/sequences.h's camera classes) and their own depth at
  // the model's image size, pooled into its feature cells (at
  // encoder.lift_stride) as each cell's share of each class and its
  // histogram over the depth bins, splatted with the model's geometry into
  // the lifted grid: a cell is the highest class
  // holding at least `ceiling_share` of the mass it receives. Vehicle mass in
  // the cells the ego's own body covers (its bonnet is in view; the label
  // leaves the ego out) is dropped. IoU per class (whole grid, near range) at
  // the grid's resolution, and `ceiling_reach`: the share of each class's
  // label cells that receive any mass of that class, what a front camera sees
  // of the label at all. Each feature cell carries one feature vector and one
  // depth distribution, as the model's do; it is a ceiling of this
  // architecture's lifting only in that sense.
  double ceiling_share = 0.25;
  std::vector<double> ceiling, ceiling_near, ceiling_reach;
  // The perfect lift's and the decoder's IoU over the observed frames inside
  // the cells in the cameras' view: those that any camera pixel reaches
  // (the decoder's pixels take their grid cell's).
  std::vector<double> ceiling_in_view, observed_in_view;
  // Not MILE (a run trained with loss.camera_segmentation > 0): IoU per camera
  // class (learning/data/sequences.h, cameraClass) of the camera head over the
  // observed frames' pixels, its logits upsampled to the image as the loss
  // does; empty for other runs.
  std::vector<std::string> camera_classes;
  std::vector<double> camera;
  // Vehicles' Video Panoptic Quality (learning/data/vpq.h) over the last observed
  // step and the imagined ones: whole grid, near range, and PQ per step (step
  // 0 observed); with how many ground-truth vehicle instances it saw.
  double vpq = 0, vpq_near = 0;
  std::vector<double> vpq_steps;
  double vpq_ground_truth_instances = 0;
  // The policy against the expert over the observed frames: mean |error| of
  // acceleration and steering, and the mean of each (is it braking?).
  double action_l1_acceleration = 0, action_l1_steering = 0;
  double mean_acceleration = 0, expert_mean_acceleration = 0;
  // The same over the observed frames whose label has a vehicle or walker in
  // the lane ahead (learning/losses.h, obstacleAheadFrames; what
  // loss.action_obstacle_weight weighs): how many, their share, the errors and
  // the mean accelerations (does it brake for what is ahead?).
  int obstacle_frames = 0;
  double obstacle_share = 0;
  double obstacle_l1_acceleration = 0, obstacle_l1_steering = 0;
  double obstacle_mean_acceleration = 0, obstacle_expert_mean_acceleration = 0;
  // Not MILE (a run with loss.obstacle_gap > 0), over the observed frames:
  // the share of those with an obstacle ahead that its gap head finds (logit
  // > 0), the share of the others where it finds one, and its distance's mean
  // |error| in metres on those with one (learning/losses.h,
  // obstacleAheadGap); false and 0 otherwise.
  bool gap_head = false;
  double gap_recall = 0, gap_false_alarm = 0, gap_l1_m = 0;
  // The same over the observed frames where the expert pulls away: the ego
  // slower than sequence.standstill_speed and the expert's acceleration above
  // 0 (does the policy start, or creep?); `own`: its mean acceleration there
  // with its own actions fed back (below).
  int pull_away_frames = 0;
  double pull_away_share = 0, standstill_speed = 0;
  double pull_away_l1_acceleration = 0;
  double pull_away_mean_acceleration = 0, pull_away_own_mean_acceleration = 0;
  double pull_away_expert_mean_acceleration = 0;
  // The same errors with the frames stepped one by one and the policy's own
  // actions fed back (closed loop's regime); the steering error of steering 0
  // (the expert's mean |steering|) and of repeating the expert's previous action.
  double own_l1_acceleration = 0, own_l1_steering = 0;
  // Not MILE (a run with policy.reads_lifted): how the policy's action over
  // the observed frames moves when its read of the lifted head is edited, the
  // latent kept: `car`, a vehicle put in the read's middle column (the ego's
  // lane, 1.6 m wide) 3.2-12.8 m ahead of the ego's centre; `clear`, the read's
  // vehicle channel emptied. Mean change of acceleration, mean |change| of
  // steering; all 0 where the policy ignores its read.
  bool reads_lifted = false;
  double read_car_acceleration = 0, read_car_steering = 0;
  double read_clear_acceleration = 0, read_clear_steering = 0;
  double expert_mean_abs_steering = 0, repeat_l1_steering = 0;
};

// Throws InputError for a missing run, a dataset without windows long enough.
BevEvalResult evaluateBev(const BevEvalOptions& o);

}  // namespace dt
