"""The FE datasets that this code's FE would refuse: made under another physics hash.

    python tools/stale_datasets.py [--remove] [--root data/fe]   (`make regenerate` runs it first)

A dataset's manifest records the hash of the material, geometry, grasp options and FE revision it
was made with (`generate_settings.physics_hash`); after an FE revision every job refuses a dataset
of the old one and asks for it to be removed. This lists each such folder under the root, with the
hash it has and the one its experiment gives now, and with --remove deletes them. A folder is
checked against the experiment of its name, or of the longest experiment name it starts with
(tpu95a_lookup, evaluate's lookup store, against tpu95a); one that matches no experiment is left
alone and said so.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from surrogate.generate_settings import physics_from_config
from surrogate.jobs import compose_config, config_dir


def experiment_of(folder: str, experiments: list[str]) -> str | None:
    """The experiment a dataset folder belongs to: its own name, else the longest that prefixes it + "_"."""
    if folder in experiments:
        return folder
    owners = [e for e in experiments if folder.startswith(f"{e}_")]
    return max(owners, key=len) if owners else None


def stale_datasets(root: Path) -> tuple[list[tuple[Path, str, str]], list[Path]]:
    """(stale folders as (folder, its physics hash, the hash now), folders of no known experiment)."""
    experiments = sorted(p.stem for p in (config_dir() / "experiment").glob("*.yaml"))
    now: dict[str, str] = {}
    stale, unknown = [], []
    for manifest in sorted(root.glob("*/manifest.json")):
        folder = manifest.parent
        experiment = experiment_of(folder.name, experiments)
        if experiment is None:
            unknown.append(folder)
            continue
        if experiment not in now:
            now[experiment] = physics_from_config(compose_config(f"+experiment={experiment}"))[3]
        had = str(json.loads(manifest.read_text()).get("physics_hash"))
        if had != now[experiment]:
            stale.append((folder, had, now[experiment]))
    return stale, unknown


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", default="data/fe", help="the folder of the datasets (default data/fe)")
    parser.add_argument("--remove", action="store_true", help="delete the stale datasets")
    args = parser.parse_args()
    stale, unknown = stale_datasets(Path(args.root))
    for folder in unknown:
        print(f"{folder}: no experiment of that name; left alone")
    for folder, had, now in stale:
        print(f"{folder}: physics hash {had}, this FE's is {now}{': removed' if args.remove else ''}")
        if args.remove:
            shutil.rmtree(folder)
    if not stale:
        print(f"no stale dataset under {args.root}")


if __name__ == "__main__":
    main()
