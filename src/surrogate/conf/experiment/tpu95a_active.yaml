# @package _global_
# The tpu95a experiment's physics, box and forces, with its FE cases chosen by active learning
# (conf/active/default.yaml): at most 2000 traces, against tpu95a's 3072 Sobol traces of 8 forces.
# A trace yields its rows at 16 forces rather than 8 (1.6x the FE time of a trace, 2x the rows), so the
# active data has more rows than tpu95a's (32000 against 24576) on two thirds of its traces.
# Held-out selection regret median / p95, 8 -> 16 forces: the final active model 0.63% / 85% (two
# collapses) -> 0.63% / 1.8% (none); a final model on 2000 Sobol cases 0.76% / 2.0% (one collapse)
# -> 0.66% / 1.8% (none); both with the search before its local screens (docs/results.md has today's
# figures).
name: tpu95a_active
generate:
  forces_per_case: 16
mlflow:
  registered_model: finray-surrogate-active
  alias: null
