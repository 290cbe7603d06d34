"""The `generate` config group, checked key by key, and the physics it runs with, each with its hash."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from typing import Any

from ._checks import finite_number, whole_number
from .geometry import FingerGeometry
from .materials import Material
from .objects import Superquadric
from .simulate import FE_REVISION

__all__ = ["PLANS", "SCHEDULERS", "Settings", "physics_from_config", "config_hash"]

PLANS = ("sobol", "lhs", "grid", "cases")
CASE_KEYS = ("a", "h", "a1", "a2", "e2", "shift")  # a case of plan cases: mm, mm, mm, mm, -, [0, 1)
SCHEDULERS = ("local", "dask")


def _range(cfg: dict, key: str, lower: float = 0.0, inclusive_upper: float | None = None) -> tuple[float, float]:
    value = cfg
    for part in key.split("."):
        value = value[part]
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{key} = {value!r}: expected [low, high]") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lower < lo <= hi):
        raise ValueError(f"{key} = [{lo}, {hi}]: need {lower} < low <= high, both finite")
    if inclusive_upper is not None and hi > inclusive_upper:
        raise ValueError(f"{key} = [{lo}, {hi}]: high must be <= {inclusive_upper}")
    return lo, hi


def _check_run_keys(gen: dict) -> tuple[str, str]:
    """Check the plan, scheduler, counts and seed; the plan and scheduler."""
    plan = str(gen.get("plan"))
    if plan not in PLANS:
        raise ValueError(f"generate.plan = {plan!r}: must be one of {', '.join(PLANS)}")
    scheduler = str(gen.get("scheduler"))
    if scheduler not in SCHEDULERS:
        raise ValueError(f"generate.scheduler = {scheduler!r}: must be one of {', '.join(SCHEDULERS)}")
    if "n_samples" in gen:
        raise ValueError(
            "generate.n_samples: renamed; a case is now one (design, object) at generate.forces_per_case "
            "forces: set generate.n_cases instead"
        )
    for key in ("n_cases", "forces_per_case", "n_jobs", "chunk_size"):
        value = gen.get(key)
        if not whole_number(value) or value < 1:
            raise ValueError(f"generate.{key} = {value!r}: must be an integer >= 1")
    if not isinstance(gen.get("seed"), int):
        raise ValueError(f"generate.seed = {gen.get('seed')!r}: must be an integer")
    return plan, scheduler


def _check_design_box(g: dict) -> tuple[tuple[float, float], tuple[float, float]]:
    """The ranges of rib thickness a and rib spacing h, mm; every a below every h."""
    a, h = _range(g, "generate.design.a"), _range(g, "generate.design.h")
    if a[1] >= h[0]:
        raise ValueError(f"generate.design.a = {list(a)}: rib thickness must stay below the rib spacing h >= {h[0]}")
    return a, h


def _check_objects(gen: dict) -> tuple[dict[str, Any], ...]:
    """The named objects, each a valid superquadric (name, a1, a2, e2)."""
    objects = tuple(dict(o) for o in (gen.get("objects") or []))
    for i, o in enumerate(objects):
        missing = {"name", "a1", "a2", "e2"} - set(o)
        if missing:
            raise ValueError(f"generate.objects[{i}] = {o}: missing {sorted(missing)}")
        try:
            Superquadric(o["a1"], o["a2"], o["e2"])
        except ValueError as err:
            raise ValueError(f"generate.objects[{i}] ({o['name']}): {err}") from None
    return objects


def _check_grid(gen: dict, plan: str, objects: tuple[dict[str, Any], ...]) -> dict[str, tuple[float, ...]]:
    """The grid's a, h and F axes; checked only for plan grid, which also needs named objects."""
    grid = {k: tuple(float(v) for v in gen.get("grid", {}).get(k, ())) for k in ("a", "h", "F")}
    if plan == "grid":
        if not objects:
            raise ValueError("generate.objects = []: plan grid needs named objects to grasp")
        for k, values in grid.items():
            if not values or any(not (math.isfinite(v) and v > 0) for v in values):
                raise ValueError(f"generate.grid.{k} = {list(values)}: need a list of positive values")
    return grid


def _check_cases(gen: dict, plan: str, box: dict[str, tuple[float, float]]) -> tuple[tuple[float, ...], ...]:
    """The given cases of plan cases (an active-learning round's): each a, h, a1, a2, e2 inside the
    box (a below h) and a force shift in [0, 1)."""
    cases = gen.get("cases") or []
    if plan != "cases":
        return ()
    if not cases:
        raise ValueError("generate.cases = []: plan cases needs the cases, each {a, h, a1, a2, e2, shift}")
    out = []
    for i, c in enumerate(cases):
        if not isinstance(c, dict) or set(CASE_KEYS) - set(c):
            raise ValueError(f"generate.cases[{i}] = {c!r}: needs the keys {', '.join(CASE_KEYS)}")
        values = tuple(c[k] for k in CASE_KEYS)
        if not all(finite_number(v) for v in values):
            raise ValueError(f"generate.cases[{i}] = {c!r}: every value must be a finite number")
        bad = [k for k in CASE_KEYS[:5] if not box[k][0] <= c[k] <= box[k][1]]
        if bad or not 0 <= c["shift"] < 1 or c["a"] >= c["h"]:
            raise ValueError(
                f"generate.cases[{i}] = {c!r}: must lie in the box ({', '.join(bad) or 'a < h, shift in [0, 1)'})"
            )
        out.append(tuple(float(v) for v in values))
    return tuple(out)


@dataclass(frozen=True)
class Settings:
    """The validated `generate` config group (see surrogate/conf/generate/default.yaml)."""

    plan: str
    n_cases: int
    forces_per_case: int
    seed: int
    n_jobs: int
    scheduler: str
    address: str
    chunk_size: int
    a: tuple[float, float]
    h: tuple[float, float]
    force: tuple[float, float]
    a1: tuple[float, float]
    a2: tuple[float, float]
    e2: tuple[float, float]
    grid: dict[str, tuple[float, ...]]
    objects: tuple[dict[str, Any], ...]
    probe: float
    cases: tuple[tuple[float, ...], ...] = ()  # plan cases: (a, h, a1, a2, e2, shift) each

    @classmethod
    def from_config(cls, gen: dict) -> Settings:
        """Check every key, naming the first bad one; nothing runs before this passes."""
        g = {"generate": gen}
        plan, scheduler = _check_run_keys(gen)
        a, h = _check_design_box(g)
        objects = _check_objects(gen)
        probe = gen.get("probe", 1.0)
        if not (finite_number(probe) and probe >= 1):
            raise ValueError(f"generate.probe = {probe!r}: must be a number >= 1 (1 = do not probe the capacity)")
        grid = _check_grid(gen, plan, objects)
        box = {"a": a, "h": h, **{k: _range(g, f"generate.object.{k}") for k in ("a1", "a2", "e2")}}
        cases = _check_cases(gen, plan, box)
        return cls(
            plan=plan,
            n_cases=len(cases) if cases else int(gen["n_cases"]),
            forces_per_case=int(gen["forces_per_case"]),
            seed=int(gen["seed"]),
            n_jobs=int(gen["n_jobs"]),
            scheduler=scheduler,
            address=str(gen.get("address") or ""),
            chunk_size=int(gen["chunk_size"]),
            a=a,
            h=h,
            force=_range(g, "generate.force"),
            a1=_range(g, "generate.object.a1"),
            a2=_range(g, "generate.object.a2"),
            e2=_range(g, "generate.object.e2", inclusive_upper=2.0),
            grid=grid,
            objects=objects,
            probe=float(probe),
            cases=cases,
        )

    def plan_hash(self) -> str:
        """Hash of everything that decides the rows (not where or how fast they are made)."""
        skip = ("n_jobs", "scheduler", "address") + (() if self.cases else ("cases",))  # older plans' hashes hold
        if self.plan == "grid":
            # The grid's rows are its axes and objects alone: a change to the Sobol plan's size
            # (the lookup store is made from the experiment's generate settings) keeps it.
            skip += ("n_cases", "forces_per_case", "seed")
        keep = {k: v for k, v in asdict(self).items() if k not in skip}
        return config_hash(keep)


def physics_from_config(cfg: dict) -> tuple[Material, FingerGeometry, dict[str, Any], str]:
    """Material, geometry, grasp options and their hash (with the solver's revision) from the root config."""
    material = Material(**cfg["material"])
    geometry = FingerGeometry(**cfg["geometry"])
    grasp = dict(cfg.get("grasp") or {})
    return material, geometry, grasp, physics_hash(material, geometry, grasp)


def physics_hash(material: Material, geometry: FingerGeometry, grasp: dict[str, Any]) -> str:
    """The identity of what an FE row depends on besides its case: material, geometry, grasp
    options and the solver's revision (FE_REVISION)."""
    return config_hash(
        {"material": asdict(material), "geometry": asdict(geometry), "grasp": grasp, "solver": FE_REVISION}
    )


def config_hash(obj: Any) -> str:
    """16 hex digits of the SHA-256 of obj as sorted JSON: the identity of a plan or of physics."""
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]
