# @package _global_
# The main experiment: TPU 95A fingers, Sobol samples over the whole design and task box.
generate:
  n_samples: 8192
  out: data/fe/tpu95a
