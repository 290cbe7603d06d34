# @package _global_
# The main experiment: TPU 95A fingers, Sobol samples over the whole design and task box.
name: tpu95a
generate:
  n_cases: 2048
  forces_per_case: 8
  out: data/fe/tpu95a
