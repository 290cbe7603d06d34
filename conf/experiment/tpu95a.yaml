# @package _global_
# The main experiment: TPU 95A fingers, Sobol samples over the whole design and task box.
name: tpu95a
generate:
  n_samples: 8192
  out: data/fe/tpu95a
