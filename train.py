"""Train the surrogate: `python train.py +experiment=tpu95a` (see README). A thin Hydra entry:
a bad value ends it with one line and exit code 2, as `python -m surrogate.generate` does."""

from surrogate.jobs import hydra_entry
from surrogate.training import run

if __name__ == "__main__":
    hydra_entry(run, "train.py")
