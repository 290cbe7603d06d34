# @package _global_
# A small, fast experiment for tests and smoke runs (at most 200 FE cases, a few epochs).
defaults:
  - override /generate: small
name: small
model:
  width: 64
  depth: 2
  ensemble: 2
trainer:
  max_epochs: 5
baselines:
  gp_kernel_points: 50
  gp_max_points: 100
