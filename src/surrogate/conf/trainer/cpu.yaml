# Lightning Trainer arguments. accelerator auto: the same code on CPU and GPU.
accelerator: auto
devices: 1
max_epochs: null  # null: as many as train.steps optimiser steps take over the data
deterministic: true
log_every_n_steps: 10
gradient_clip_val: 1.0
