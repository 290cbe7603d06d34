# Lightning Trainer arguments. accelerator auto: the same code on CPU and GPU.
accelerator: auto
devices: 1
max_epochs: null  # null: as many as train.steps optimiser steps take over the data
deterministic: true
log_every_n_steps: 10
# One norm over every head's gradients. The capacity heads' norm grows to 5-7 over the fit while the
# others' falls to 0.05: late in the fit this clip scales the flank and quality heads' gradients down
# 2-7x, by a factor that changes from step to step (measured on tpu95a). Clipping the capacity heads
# apart (tried on tpu95a, 3072 cases) took the held-out flank error from 0.0174 to 0.0154 and w_G's
# from 0.0017 to 0.0016, but feasibility got worse: Brier 0.0090 -> 0.0101, and 5 collapses in 48
# held-out selection queries against none. So the one norm stays.
gradient_clip_val: 1.0
