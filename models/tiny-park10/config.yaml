# MILE config resolved from: tiny,reads_embedding
image:
  height: 80
  width: 208
sequence:
  length: 6
  frequency_hz: 5
  standstill_keep: 0.1
  standstill_speed: 0.5
batch_size: 8
encoder:
  widths: [16, 32, 64, 128]
  features: 16
  lift_stride: 8
depth:
  bins: 37
  min: 1
  max: 38
bev:
  size: 192
  resolution: 0.2
  ego_row: 160
  ego_col: 96
  feature_downsample: 4
  z_min: -10
  z_max: 10
route:
  size: 64
  widths: [8, 16, 32, 64]
  features: 8
speed:
  features: 8
  normalisation: 5
compress:
  widths: [16, 32, 64, 128]
embedding: 128
rssm:
  hidden: 256
  state: 64
  action_latent: 16
  min_std: 0.1
  observation_dropout: 0.25
  own_actions: false
bev_decoder:
  constant_size: 3
  widths: [64, 64, 64, 32, 16, 8]
image_decoder:
  widths: [64, 64, 32, 16, 8]
policy:
  widths: [320, 320, 160]
  reads_embedding: true
  reads_lifted: false
imagination:
  steps: 10
  samples: 3
loss:
  action: 1
  action_obstacle_weight: 1
  segmentation: 0.1
  top_k: 1
  class_weights: [1, 1, 1, 5, 3, 5, 5, 5]
  instance: 0.1
  centre: 200
  offset: 0.1
  kl: 0.001
  kl_balancing: 0.75
  image: 0
  depth: 0
  lifted: 0
  camera_segmentation: 0
  camera_class_weights: [1, 1, 1, 1, 5, 5, 5]
  obstacle_gap: 0
optimiser:
  lr: 0.001
  weight_decay: 0.01
  beta1: 0.9
  beta2: 0.999
  eps: 1e-08
  pct_start: 0.2
  grad_clip: 5
  steps: 3000
ablation:
  single_frame: false
  no_3d: false
  no_kl: false
  no_segmentation: false
seed: 2
precision: bf16
