# @package _global_
# The tpu95a experiment's physics, box and forces, with its FE cases chosen by active learning
# (conf/active/default.yaml): at most 2000 traces of 8 forces, against tpu95a's 4096 Sobol traces.
name: tpu95a_active
generate:
  forces_per_case: 8
mlflow:
  registered_model: finray-surrogate-active
  alias: null
