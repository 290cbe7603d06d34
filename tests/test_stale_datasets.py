"""tools/stale_datasets.py: the datasets this FE would refuse are found, and only those removed."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

from surrogate.generate_settings import physics_from_config
from surrogate.jobs import compose_config

TOOL = Path(__file__).parents[1] / "tools" / "stale_datasets.py"
spec = importlib.util.spec_from_file_location("stale_datasets", TOOL)
stale_datasets = importlib.util.module_from_spec(spec)
spec.loader.exec_module(stale_datasets)


def test_a_folder_belongs_to_its_own_experiment_or_the_longest_prefix():
    experiments = ["tpu95a", "tpu95a_active", "small"]
    assert stale_datasets.experiment_of("tpu95a_active", experiments) == "tpu95a_active"
    assert stale_datasets.experiment_of("tpu95a_lookup", experiments) == "tpu95a"
    assert stale_datasets.experiment_of("tpu95a_active_lookup", experiments) == "tpu95a_active"
    assert stale_datasets.experiment_of("tpu95ab", experiments) is None
    assert stale_datasets.experiment_of("mine", experiments) is None


def test_only_the_datasets_of_another_physics_are_removed(tmp_path):
    now = physics_from_config(compose_config("+experiment=tpu95a"))[3]
    for name, physics in (("tpu95a", now), ("tpu95a_lookup", "0123456789abcdef"), ("mine", "fedcba9876543210")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "manifest.json").write_text(json.dumps({"physics_hash": physics}))
    stale, unknown = stale_datasets.stale_datasets(tmp_path)
    assert [(f.name, had, new) for f, had, new in stale] == [("tpu95a_lookup", "0123456789abcdef", now)]
    assert [f.name for f in unknown] == ["mine"]
    done = subprocess.run(
        [sys.executable, str(TOOL), "--root", str(tmp_path), "--remove"], capture_output=True, text=True, check=True
    )
    assert "tpu95a_lookup: physics hash 0123456789abcdef" in done.stdout and "removed" in done.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "tpu95a"]
