# Splits without leakage (see surrogate.training.split)
seed: 0
object_bins: [5, 5, 3]   # cells over (a1, a2, e2); whole cells go to test / val
test_objects: 0.15       # fraction of object cells held out for test
val_objects: 0.10        # ... and for validation
design_bins: [4, 4]      # cells over (a, h)
test_designs: 0.125      # fraction of design cells held out (their rows go to test)
batch_size: 256
max_cases: null         # train on the plan's first N cases only (a Sobol plan of size N); null = all
