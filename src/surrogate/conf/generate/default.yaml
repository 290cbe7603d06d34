# The FE dataset factory: `python -m surrogate.generate +experiment=tpu95a [generate.KEY=VALUE ...]`
plan: sobol          # sobol | lhs (over the whole box below) | grid (the paper's regular grid)
n_cases: 256         # sobol / lhs: (design, object) cases, one FE trace each
forces_per_case: 4   # sobol / lhs: rows per case, at forces spread over the range and shifted per case
seed: 0
n_jobs: 2            # worker processes (local) or Dask workers (LocalCluster)
scheduler: local     # local (process pool) | dask
address: ""          # Dask scheduler, e.g. tcp://10.0.0.5:8786; empty = a LocalCluster
chunk_size: 16       # cases per parquet chunk (the unit of work and of resume)

# The design space and the task ranges, [low, high]
design:
  a: [0.4, 1.6]      # rib thickness, mm
  h: [4.0, 30.0]     # rib spacing, mm; at least 3 ribs (95 mm / 3 = 31.7), see benchmarks/design_box.py
force: [0.5, 5.0]    # grasp force, N
object:
  a1: [15.0, 50.0]   # half-size along the closing direction, mm
  a2: [15.0, 50.0]   # half-size along the finger, mm
  e2: [0.1, 1.5]     # superellipse exponent

# plan: grid -- a case per (a, h) of these axes and named object below, a row per force F (one trace)
grid:
  a: [0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2]
  h: [8.0, 9.0, 10.0, 11.0, 12.0, 13.0]
  F: [1.0, 2.0, 3.0, 4.0, 5.0]

# Named objects: used by plan=grid; for sobol / lhs the cases take them in turn instead of sampled
# objects (designs and forces from the plan). Entries: {name: ..., a1: ..., a2: ..., e2: ...}
objects: []

# Each trace keeps closing past its case's forces up to probe * (the top of the force range) to
# measure the finger's capacity on the object (the largest closing force before a limit point or
# the stroke limit); 1 = do not probe.
probe: 1.5
