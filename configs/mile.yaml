# MILE (Hu et al., NeurIPS 2022) in dreamtown: every setting of the world model,
# its losses and its optimiser, with named presets, DreamerV3 style.
#
# `defaults` holds every key; a preset overrides some of them. Presets and files
# apply left to right (`--preset tiny,no_3d`, `--preset tiny,my.yaml`), then each
# `--set key=value` (dotted keys, e.g. `--set encoder.features=32`; values are
# YAML, e.g. `--set encoder.widths=[16,32,64,128]`). A file holds the same keys,
# nested as here or dotted. An unknown key or a bad value is an error.
#
# This file is compiled into the binary: the presets need no source tree.

# The thesis's sizes (its appendix tables); `full` is `defaults` itself.
defaults:
  image:
    height: 320         # the front camera's 832x320 crop
    width: 832
  sequence:
    length: 12          # T
    frequency_hz: 5.0   # the model's stride through 10 Hz datasets
    standstill_keep: 1.0   # share kept of the windows where the ego stays at rest, the expert not accelerating
    standstill_speed: 0.5  # m/s: "at rest"
  batch_size: 64
  encoder:
    widths: [64, 128, 256, 512]  # ResNet-18 stages, strides 4, 8, 16, 32
    features: 64                 # C_e: strides 8/16/32 aggregated at 1/8 resolution
    lift_stride: 8               # not MILE when 4: strides 4/8/16/32 aggregated at 1/4
  depth:
    bins: 37            # D, 1 m apart from `min`: 1, 2, ..., 37 m
    min: 1.0
    max: 38.0
  bev:                  # the label grid (world/bev.h) and the lifted feature grid
    size: 192           # pixels, square
    resolution: 0.2     # m / pixel
    ego_row: 160.0      # the ego's centre, pixel-centre coordinates, forward = up
    ego_col: 96.0
    feature_downsample: 4  # lifted features on a 48x48 grid of 0.8 m cells
    z_min: -10.0        # metres, ego frame: lifted points outside are dropped
    z_max: 10.0
  route:
    size: 64            # the 64x64 greyscale route map
    widths: [64, 128, 256, 512]
    features: 16
  speed:
    features: 16
    normalisation: 5.0  # m/s: the speed encoder reads speed / this
  compress:
    widths: [64, 128, 256, 512]  # BEV features + route + speed -> x_t
  embedding: 512        # x_t
  rssm:
    hidden: 1024        # h_t, GRU cell
    state: 512          # s_t, diagonal Gaussian
    action_latent: 64   # the action layer
    min_std: 0.1        # sigma = softplus(.) + min_std
    observation_dropout: 0.25  # p: s_t from the prior instead of the posterior
    # The transition's a_{t-1}: false = the expert's (MILE), true = the policy's
    # own previous output, detached, as in closed loop (docs/training.md).
    own_actions: false
  bev_decoder:          # StyleGAN-like: learned constant, AdaIN of [h_t, s_t]
    constant_size: 3    # constant: widths[0] x 3 x 3
    widths: [512, 512, 512, 512, 256, 128, 64]  # then one x2 upsampling per further width
  image_decoder:        # built only when loss.image > 0; decodes camera 0
    widths: [512, 512, 256, 128, 64, 32, 16]   # constant at image size / 2^(n - 1)
  policy:
    widths: [1536, 1536, 768]  # hidden layers; input [h_t, s_t], output tanh (accel, steer)
    # Not MILE: true = the policy also reads x_t, the observation's embedding
    # (imagined steps hold the last observed one; docs/training.md).
    reads_embedding: false
    # Not MILE: true = the policy also reads the lifted grid's head (needs
    # loss.lifted > 0) in a window 25.6 m ahead and 4 m either side: vehicle,
    # pedestrian and red-light probabilities max-pooled to 8 x 5 cells, with no
    # gradient to the head (imagined steps hold the last observed read).
    reads_lifted: false
  imagination:
    steps: 10           # futures rolled out with the policy's own actions
    samples: 3
  loss:
    action: 1.0         # L1 (Laplace)
    # Not MILE: the action loss of frames whose BEV label has a vehicle or
    # pedestrian in the ego's lane ahead (3-25.6 m ahead of its centre, 2 m
    # either side of its heading line) counts this many times as much as
    # another frame's: the rare frames where the expert stops behind or goes
    # round a car weigh more than the many of an empty road. 1 = MILE.
    action_obstacle_weight: 1.0
    segmentation: 0.1   # top-k cross-entropy
    top_k: 0.25         # the hardest 25 % of pixels of each frame
    class_weights: [1.0, 1.0, 1.0, 2.0, 3.0, 1.0, 1.0, 1.0]
    instance: 0.1       # multiplies centre and offset
    centre: 200.0       # L2
    offset: 0.1         # L1
    kl: 0.001
    kl_balancing: 0.75  # share of the KL gradient that trains the prior
    image: 0.0          # image reconstruction (L1)
    # Not MILE: supervise the lifting's depth distribution (D bins per feature
    # cell) with the camera's depth from the dataset (/cameras/<cam>/depth_mm),
    # KL of the cell's histogram of depth bins to the softmax. 0 = MILE, where
    # depth is learnt only through the BEV and action losses (docs/training.md).
    depth: 0.0
    # Not MILE: a small segmentation head (3x3 conv, 1x1 conv) on the lifted
    # feature grid, before its compression to x_t, with the segmentation loss
    # against the labels max-pooled to the grid (48 x 48 cells of 0.8 m): the
    # encoder is told where things are before the one-vector bottleneck. 0 =
    # MILE, which supervises the BEV only through x_t and the RSSM's state.
    lifted: 0.0
    # Not MILE: a small segmentation head (3x3 conv, 1x1 conv) on the image
    # encoder's features, the ones the lifting splats, with a weighted
    # cross-entropy against the cameras' semantic images
    # (/cameras/<cam>/semantic) at the model's image size, their classes
    # grouped as other, road, lane marking, sidewalk, vehicle, pedestrian,
    # traffic light: the encoder is told what each pixel is before the lifting
    # places it (TransFuser and LAV supervise their cameras alike). 0 = MILE.
    camera_segmentation: 0.0
    camera_class_weights: [1.0, 1.0, 1.0, 1.0, 5.0, 5.0, 5.0]
    # Not MILE: a small head (one hidden layer of 256) on what the policy reads
    # tells whether the BEV label has a vehicle or pedestrian in the ego's lane
    # ahead (3-25.6 m ahead of its centre, 2 m either side of its heading
    # line; binary cross-entropy) and how far the nearest is (L1 of the
    # distance over 25.6 m, on the frames with one), each term with this
    # weight: the state the policy acts on is told what stands in its way, an
    # affordance as in conditional affordance learning (Sauer et al. 2018).
    # 0 = MILE.
    obstacle_gap: 0.0
  optimiser:
    lr: 0.0001          # AdamW
    weight_decay: 0.01
    beta1: 0.9
    beta2: 0.999
    eps: 1.0e-8
    pct_start: 0.2      # OneCycle
    grad_clip: 5.0      # global gradient norm
    steps: 50000
  ablation:
    single_frame: false     # no RSSM: policy and decoder read x_t of one frame
    no_3d: false            # no lifting: image features compressed directly
    no_kl: false            # no prior/posterior matching (no KL, no observation dropout)
    no_segmentation: false  # no BEV decoder or its losses
  seed: 0
  # The training forward pass: fp32, or bf16 (libtorch's CPU autocast:
  # convolutions and matrix products in bfloat16, weights and losses float32;
  # learning/autocast.h). fp16 autocast needs a CUDA libtorch, which Debian lacks.
  precision: fp32

full: {}

# A CPU preset: the same structure, narrower and smaller, to train on 2 cores.
tiny:
  image: {height: 80, width: 208}    # the 832x320 crop at 1/4
  # Of the windows where the ego waits at rest, keep 1 in 10: at rest the expert
  # brakes in 3137 of the 3800 frames of a 14,400-frame dataset, so an L1
  # policy (the median) learns "at rest, brake" and never starts
  # (docs/results.md). Windows where it starts or stops, or where the expert
  # says go at rest (a DAgger learner stuck), are all kept.
  sequence: {length: 6, standstill_keep: 0.1}
  batch_size: 8
  encoder: {widths: [16, 32, 64, 128], features: 16}
  route: {widths: [8, 16, 32, 64], features: 8}
  speed: {features: 8}
  compress: {widths: [16, 32, 64, 128]}
  embedding: 128
  rssm: {hidden: 256, state: 64, action_latent: 16}
  # 96 x 96 out (0.4 m / pixel): the loss max-pools the 192 x 192 labels to it.
  # A 192 x 192 stage of a handful of channels costs more than the rest of the model.
  bev_decoder: {widths: [64, 64, 64, 32, 16, 8]}
  image_decoder: {widths: [64, 64, 32, 16, 8]}
  policy: {widths: [320, 320, 160]}
  # Plain cross-entropy: with the hardest 25 % (or 50 %) alone, a CPU-sized run
  # never learns the road's layout. Overfitting one real batch of 8 sequences
  # for 120 steps gives road IoU 0.19 with top_k 0.25, 0.12 at step 60 with
  # 0.5, and 0.59 with 1.0 (docs/training.md).
  loss: {top_k: 1.0}
  optimiser: {steps: 3000}

# The thesis's ablations; combine with a size, e.g. `tiny,no_3d`.
single_frame:
  ablation: {single_frame: true}
  sequence: {length: 1}
no_3d:
  ablation: {no_3d: true}
no_kl:
  ablation: {no_kl: true}
no_segmentation:
  ablation: {no_segmentation: true}

# Not an ablation and not MILE: the policy also reads x_t beside [h_t, s_t]
# (`policy.reads_embedding`). At the CPU budget it steers where MILE's policy
# does not (docs/results.md). Combine with a size: `tiny,reads_embedding`.
reads_embedding:
  policy: {reads_embedding: true}
