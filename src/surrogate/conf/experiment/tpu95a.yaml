# @package _global_
# The main experiment: TPU 95A fingers, Sobol samples over the whole design and task box:
# 4096 (design, object) cases, one FE trace each, a row at each of 8 forces (32768 rows).
name: tpu95a
generate:
  n_cases: 4096
  forces_per_case: 8
mlflow:
  alias: champion  # what `make train` registers is models:/finray-surrogate@champion (see surrogate.tracking)
