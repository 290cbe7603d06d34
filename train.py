"""Train the surrogate: `python train.py +experiment=tpu95a` (see README). A thin Hydra entry:
a bad value ends it with one line and exit code 2, as `python -m surrogate.generate` does."""

from surrogate.jobs import compiling_fe_kernels, hydra_entry

if __name__ == "__main__":
    compiling = compiling_fe_kernels()  # on the other core, while the ML stack imports here
    from surrogate.training import run

    compiling.wait()
    hydra_entry(run, "train.py")
