# Root config. Pick an experiment with `+experiment=NAME` (conf/experiment/NAME.yaml holds only
# deltas); `experiment` is deliberately not in the defaults list, so `+experiment=` works.
defaults:
  - material: tpu95a
  - geometry: default
  - generate: default
  - data: default
  - model: mlp
  - trainer: cpu
  - evaluate: default
  - paths: default
  - active: default
  - _self_

name: default  # names the fixed folders of the paths group: data/fe/NAME, models/NAME, reports/NAME, ...

# Options of simulate_grasp shared by every case (they are part of the dataset's physics hash).
grasp:
  gap: 1.0            # mm, clearance between the flank surface and the object at the start
  grasp_height: null  # mm above the base; null = L / 2
  safety_factor: 1.0  # allowed stress = yield strength / safety factor

train:
  seed: 0
  progress: true       # a bar over the whole fit on a terminal, log lines with the losses elsewhere
  # Optimiser steps of the fit, when trainer.max_epochs is null (epochs follow the data). On tpu95a
  # (benchmarks/fit_steps.py, 3072 cases, FE revision 6, medians of 3 seeds) the held-out flank error
  # falls 0.0243, 0.0181, 0.0151 at 1000, 2000, 4000 steps and w_G's 0.0028, 0.0020, 0.0016, in
  # 52, 93, 181 s with the capacity heads (one run). On the 4096-case dataset, 4000 against 3000
  # steps gave selection regret median 0.39% (0.43%), 95th pct 1.10% (1.24%), no collapse in 24
  # queries (one).
  steps: 4000
  # Optimiser steps of the capacity heads' own fit, after it (epochs follow the data as for steps):
  # 15-20 s on tpu95a. Tied to steps, a fit of 1000 steps gave a capacity error of 0.076 against 0.056
  # at 4000 (benchmarks/fit_steps.py, seed 0), and the active job's rounds train at 1000.
  capacity_steps: 4000
  optim:
    lr: 3.0e-3
    weight_decay: 1.0e-5
  loss_weights: {flank: 1.0, quality: 1.0, overshot_logit: 0.5, max_stress: 0.2, contact_force: 0.2}
  # The capacity spreads are scaled to the errors on objects the heads never saw: out-of-fold over
  # this many folds of the training object cells (surrogate.calibration); 0 = on the validation
  # objects alone (few cells: they can be easy by chance).
  capacity_cv: {folds: 4, n_jobs: 2}  # n_jobs: folds trained at once, in worker processes

baselines:
  knn_k: 5
  gp_kernel_points: 300  # an exact GP is cubic in the points: learn its kernel on a subsample ...
  gp_max_points: 2000    # ... then condition on this many training rows
  gp_kernel_outputs: 8   # a kernel for many outputs (the flank) is learned on this many principal components

mlflow:
  tracking_uri: sqlite:///mlflow.db  # relative to the working directory (the repository root)
  experiment: finray-surrogate
  registered_model: finray-surrogate
  alias: null  # the registry alias this experiment's runs move (tpu95a: champion); sweeps never do

hydra:
  job:
    chdir: false
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
