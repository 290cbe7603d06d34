# @package _global_
# A small, fast experiment for tests and smoke runs.
defaults:
  - override /generate: small
