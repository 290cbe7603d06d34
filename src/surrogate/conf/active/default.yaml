# Active learning, `python -m surrogate.active +experiment=tpu95a_active` (surrogate.active).
# Round 0 runs a Sobol plan of seed_cases cases; each later round trains the ensemble on every case
# so far, asks for `batch` more (surrogate.acquisition) and runs their FE, until `budget` cases.
seed_cases: 512
batch: 496
budget: 2000        # FE cases (traces) in all; the last round is cut to fit
seed: 0             # of the acquisition (round r draws with seed * 1000 + r)
round_train:        # train.* overrides for the models between rounds (the final model trains as train says)
  steps: 1000
  capacity_cv: {folds: 0}
# The shares 0.6 / 0.2 (0.2 explores) against 0.5 / 0.3, each a whole job (its final model scored by
# `python benchmarks/search_settings.py --models ... --grids 15 --refine 8` on the validation queries):
# median / p95 regret 0.44% / 1.32% against 0.46% / 1.48%, no collapse either way.
acquisition:
  decision: 0.6     # share of a batch near the tasks' predicted optima
  edge: 0.2         # share on their predicted feasibility edges, where the members disagree most
  tasks: 3          # (object, force) tasks drawn per case those two ask for (those in training cells kept)
  grid: 15          # designs per axis the optimum and the edge are screened on
  jitter: 0.03      # std of the step from a predicted optimum, in box units
  min_distance: 0.03  # least distance between cases (box units, five coordinates): no near-duplicates
  risk: 1.0
  min_feasible: 0.9  # the level the tpu95a_active data was chosen at; predict_design's default is now 0.95
  refine_steps: 8   # local screens refining a task's grid optimum, as predict_design's (0: the grid's best)
  resolution: 0.05  # mm, the spacing they stop at (predict_design's print resolution)
