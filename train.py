"""Train the surrogate: `python train.py +experiment=tpu95a` (see README). A thin Hydra entry."""

import hydra
from omegaconf import DictConfig

from surrogate.training import experiment_config, run


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def main(cfg: DictConfig) -> None:
    run(experiment_config(cfg))


if __name__ == "__main__":
    main()
