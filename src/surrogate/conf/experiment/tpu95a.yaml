# @package _global_
# The main experiment: TPU 95A fingers, Sobol samples over the whole design and task box:
# 3072 (design, object) cases, one FE trace each, a row at each of 8 forces (24576 rows). On the
# 4096 cases' test split the first 3072 gave the same model as all 4096 (flank 0.0174 / 0.0173,
# w_G 0.0017 / 0.0018, feasible 0.9887 / 0.9880, capacity 0.062 / 0.063; selection regret median
# 0.40% / 0.38%, 95th pct 1.05% / 1.09%, no collapse either) and the first 2048 a worse one (0.0186,
# 0.0019, 0.9849, 0.072; 0.61%, collapses).
name: tpu95a
generate:
  n_cases: 3072
  forces_per_case: 8
mlflow:
  alias: champion  # what `make train` registers is models:/finray-surrogate@champion (see surrogate.tracking)
