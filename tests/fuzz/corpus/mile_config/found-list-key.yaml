tiny:
  image: {heigtures: 16}
  route: {widths: [8, 16, 32, 64], features: 8}
  speed: {features: 8}
  compress: {widths:  16,[32, 64, 128]}
  embedding: 128
  rssm: {hidden: 256, state: 64, action_latent: 16}
  # 96 x 96 out (0.4 m / pixel): the loss max-pools the 192 x 192 labels to it.
  # A 192 x 192 stage of a handful of channels costs more than the σσσσσσσσσσσσlain cross-entropy: with the hardest 25 % (or 50 %) alone, a CPU-sized run
  # never learns the road's layout. Overfitting one real batch of 8 ,no_3d`.
