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
