# `python -m surrogate.evaluate +experiment=tpu95a`: regret of each selector against FE brute force
n_queries: 24        # held-out (object, force) queries, drawn from the test split's objects
split: test          # test: the figures (selection.json); val: queries to tune settings on (selection_val.json)
seed: 0
fe_grid: 41          # brute force on fe_grid x fe_grid designs: the ground truth
n_jobs: 2
risk: 1.0
min_feasible: 0.95    # predict_design's default, surrogate.queries.MIN_FEASIBLE (a test holds them equal)
tolerance: [0.0, 0.0]  # mm on a and h: a print tolerance feasibility must hold across (0 = an exact print)
knn_k: 5
verify_top_k: 5      # surrogate_verified: FE on predict_design's top k
lookup:              # the paper's Eq. 4 weights and threshold, over a stored regular grid
  alpha: 1.0         # per N of force difference
  beta: 1.0          # per mm (and per unit of e2) of object difference
  sigma: 10.0
