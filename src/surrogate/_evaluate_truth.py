"""What `evaluate` measures the selectors against: the FE brute-force optimum of a query (cached on disk)
and the paper's stored lookup grid."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from ._files import atomic_path
from .baselines import select_fe
from .data import load_dataset
from .generate import generate
from .jobs import path_of
from .objects import Superquadric, load_library
from .simulate import FE_REVISION


def _lookup_store(cfg: dict) -> pd.DataFrame:
    """The paper's stored regular grid over the library objects inside the training ranges."""
    box = cfg["generate"]["object"]
    objects = [
        {"name": n, "a1": o.a1, "a2": o.a2, "e2": o.e2}
        for n, o in load_library().items()
        if box["a1"][0] <= o.a1 <= box["a1"][1]
        and box["a2"][0] <= o.a2 <= box["a2"][1]
        and box["e2"][0] <= o.e2 <= box["e2"][1]
    ]
    store = path_of(cfg, "lookup")
    store_cfg = dict(cfg)
    store_cfg["generate"] = dict(cfg["generate"]) | {"plan": "grid", "objects": objects}
    store_cfg["paths"] = dict(cfg["paths"]) | {"dataset": str(store)}
    generate(store_cfg)
    return load_dataset(store)


def _brute_force(obj: Superquadric, F: float, meta: dict, ev: dict, cache: Path) -> dict:
    """select_fe on the fine grid, cached on disk in `cache`: the FE optimum of a query never changes."""
    file = _cache_file(obj, F, meta, ev, cache)
    if file.exists():
        return _read_cached(file)
    truth = select_fe(obj, F, meta=meta, grid=ev["fe_grid"], n_jobs=ev["n_jobs"])
    file.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(file) as tmp:
        np.savez(
            tmp,
            a=truth["a"],
            h=truth["h"],
            q=truth["fe_quality"],
            map=truth["map"],
            a_values=truth["a_values"],
            h_values=truth["h_values"],
            wall_time=truth["wall_time"],
        )
    return truth


def _cache_file(obj: Superquadric, F: float, meta: dict, ev: dict, cache: Path) -> Path:
    """The cache file of a query: named by a hash of the object, force, grid, physics and solver revision."""
    import hashlib

    key = json.dumps(
        {
            "obj": [obj.a1, obj.a2, obj.e2],
            "F": F,
            "grid": ev["fe_grid"],
            "material": meta["material"],
            "geometry": meta["geometry"],
            "grasp": meta.get("grasp", {}),
            "solver": FE_REVISION,
        },
        sort_keys=True,
    )
    return cache / f"{hashlib.sha256(key.encode()).hexdigest()[:16]}.npz"


def _read_cached(file: Path) -> dict:
    """A cached select_fe answer, as select_fe returns it (the fields evaluate reads)."""
    z = np.load(file)
    return {
        "a": float(z["a"]),
        "h": float(z["h"]),
        "fe_quality": float(z["q"]),
        "map": z["map"],
        "a_values": z["a_values"],
        "h_values": z["h_values"],
        "wall_time": float(z["wall_time"]),
    }
