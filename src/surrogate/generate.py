"""The FE dataset factory: sampling plans, parallel runs, atomic parquet chunks and resume.

    python -m surrogate.generate +experiment=tpu95a [generate.n_jobs=2 generate.scheduler=dask ...]

A case is a (design, object): one FE trace closes the finger on the object once and yields a row
at each of the case's `forces_per_case` forces (drawn per case) and the capacity. Cases are
numbered in plan order (stable case ids; rows have stable sample ids) and grouped in fixed chunks
of `chunk_size` cases; each chunk is computed by a worker and written atomically as
chunk_NNNNN.parquet. The FE is deterministic, so
rows do not depend on the scheduler, the number of workers or interruptions; a rerun skips the
chunks on disk, so a killed job resumes where it stopped and a finished one does nothing.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import math
import os
import sys
import threading
import time
import warnings
from collections import Counter
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.stats import qmc
from tqdm.auto import tqdm

from ._checks import finite_number, whole_number
from ._files import STALE_PATTERN, atomic_write_text
from ._version import __version__
from .data import N_STATIONS, DatasetError, chunk_entry, read_chunk, read_manifest, write_table
from .geometry import FingerGeometry, FinRayDesign
from .materials import Material
from .objects import Superquadric
from .simulate import GraspOptions, simulate_forces

log = logging.getLogger(__name__)

__all__ = [
    "Settings",
    "plan_samples",
    "spread_forces",
    "probe_ceiling",
    "top_force",
    "physics_from_config",
    "run_chunk",
    "generate",
    "Summary",
]

PLANS = ("sobol", "lhs", "grid")
SCHEDULERS = ("local", "dask")
_RESULT_FIELDS = (
    "status",
    "reason",
    "contact_force",
    "base_displacement",
    "max_deflection",
    "max_stress",
    "contact_length",
    "quality",
    "raw_winding",
    "max_penetration",
    "iterations",
    "wall_time",
    "capacity",
    "capacity_exact",
)


# ---- configuration ----------------------------------------------------------------------------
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


@dataclass(frozen=True)
class Settings:
    """The validated `generate` config group (see conf/generate/default.yaml)."""

    plan: str
    n_cases: int
    forces_per_case: int
    seed: int
    out: Path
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

    @classmethod
    def from_config(cls, gen: dict) -> Settings:
        """Check every key, naming the first bad one; nothing runs before this passes."""
        g = {"generate": gen}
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
        if not str(gen.get("out", "")):
            raise ValueError("generate.out = '': must name an output folder")
        a, h = _range(g, "generate.design.a"), _range(g, "generate.design.h")
        if a[1] >= h[0]:
            raise ValueError(
                f"generate.design.a = {list(a)}: rib thickness must stay below the rib spacing h >= {h[0]}"
            )
        objects = tuple(dict(o) for o in (gen.get("objects") or []))
        for i, o in enumerate(objects):
            missing = {"name", "a1", "a2", "e2"} - set(o)
            if missing:
                raise ValueError(f"generate.objects[{i}] = {o}: missing {sorted(missing)}")
            try:
                Superquadric(o["a1"], o["a2"], o["e2"])
            except ValueError as err:
                raise ValueError(f"generate.objects[{i}] ({o['name']}): {err}") from None
        probe = gen.get("probe", 1.0)
        if not (finite_number(probe) and probe >= 1):
            raise ValueError(f"generate.probe = {probe!r}: must be a number >= 1 (1 = do not probe the capacity)")
        grid = {k: tuple(float(v) for v in gen.get("grid", {}).get(k, ())) for k in ("a", "h", "F")}
        if plan == "grid":
            if not objects:
                raise ValueError("generate.objects = []: plan grid needs named objects to grasp")
            for k, values in grid.items():
                if not values or any(not (math.isfinite(v) and v > 0) for v in values):
                    raise ValueError(f"generate.grid.{k} = {list(values)}: need a list of positive values")
        return cls(
            plan=plan,
            n_cases=int(gen["n_cases"]),
            forces_per_case=int(gen["forces_per_case"]),
            seed=int(gen["seed"]),
            out=Path(str(gen["out"])),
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
        )

    def plan_hash(self) -> str:
        """Hash of everything that decides the rows (not where or how fast they are made)."""
        keep = {k: v for k, v in asdict(self).items() if k not in ("out", "n_jobs", "scheduler", "address")}
        return _hash(keep)


def physics_from_config(cfg: dict) -> tuple[Material, FingerGeometry, dict[str, Any], str]:
    """Material, geometry, grasp options and their hash from the root config."""
    material = Material(**cfg["material"])
    geometry = FingerGeometry(**cfg["geometry"])
    grasp = dict(cfg.get("grasp") or {})
    return (
        material,
        geometry,
        grasp,
        _hash({"material": asdict(material), "geometry": asdict(geometry), "grasp": grasp}),
    )


def _hash(obj: Any) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=str).encode()).hexdigest()[:16]


# ---- sampling plans -----------------------------------------------------------------------------
def plan_samples(s: Settings) -> pd.DataFrame:
    """The rows of a plan: sample_id (0..n-1), case_id, a, h, F, a1, a2, e2, object.

    A case is a (design, object); its rows are its forces. For sobol and lhs the cases fill the
    box (a, h and, unless objects are named, a1, a2, e2) and one more coordinate u of the same
    plan scrambles each case's forces: F_j = low + (high - low) frac(u + j / K), j = 0..K-1, an
    evenly spread set shifted per case, so that no two cases share a force grid. For grid, the
    cases are every (object, a, h) of the axes and their forces the grid's F axis.
    """
    if s.plan == "grid":
        forces = np.array(s.grid["F"])
        cases = [
            (a, h, o["a1"], o["a2"], o["e2"], o["name"])
            for o in s.objects
            for a in s.grid["a"]
            for h in s.grid["h"]
            if a < h
        ]
        table = pd.DataFrame(cases, columns=["a", "h", "a1", "a2", "e2", "object"])
        F = np.tile(forces, len(table))
    else:
        ranges = [s.a, s.h] + ([] if s.objects else [s.a1, s.a2, s.e2]) + [(0.0, 1.0)]
        lo, hi = np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges])
        if s.plan == "sobol":
            with warnings.catch_warnings():  # balance is best at powers of 2, but any n is valid
                warnings.simplefilter("ignore", UserWarning)
                unit = qmc.Sobol(d=len(ranges), scramble=True, seed=s.seed).random(s.n_cases)
        else:
            unit = qmc.LatinHypercube(d=len(ranges), seed=s.seed).random(s.n_cases)
        x = lo + unit * (hi - lo)
        table = pd.DataFrame(x[:, :2], columns=["a", "h"])
        if s.objects:
            pick = [s.objects[i % len(s.objects)] for i in range(s.n_cases)]
            for k in ("a1", "a2", "e2"):
                table[k] = [float(o[k]) for o in pick]
            table["object"] = [str(o["name"]) for o in pick]
        else:
            table["a1"], table["a2"], table["e2"] = x[:, 2], x[:, 3], x[:, 4]
            table["object"] = ""
        F = spread_forces(x[:, -1], s.forces_per_case, s.force).reshape(-1)
    per_case = len(F) // max(len(table), 1)
    df = table.loc[table.index.repeat(per_case)].reset_index(drop=True)
    df.insert(2, "F", F)
    df.insert(0, "case_id", np.repeat(np.arange(len(table), dtype=np.int64), per_case))
    df.insert(0, "sample_id", np.arange(len(df), dtype=np.int64))
    return df


def spread_forces(shift: np.ndarray, k: int, force: tuple[float, float]) -> np.ndarray:
    """k forces per case, N, (cases, k): low + (high - low) frac(shift + j / k), j = 0..k-1, one in
    each of k equal strata of the range [low, high], placed by each case's shift in [0, 1)."""
    fraction = np.mod(np.asarray(shift, dtype=float).reshape(-1, 1) + np.arange(k) / k, 1.0)
    return force[0] + fraction * (force[1] - force[0])


def top_force(s: Settings) -> float:
    """The largest target force of the plan, N."""
    return max(s.grid["F"]) if s.plan == "grid" else s.force[1]


def probe_ceiling(s: Settings) -> float | None:
    """The force every trace closes up to for the capacity, N: the top of the force range times
    the probe factor; None when the probe is off (probe = 1)."""
    return s.probe * top_force(s) if s.probe > 1 else None


# ---- one chunk of work (runs in a worker) -----------------------------------------------------
def run_chunk(
    rows: list[dict],
    material: Material,
    geometry: FingerGeometry,
    grasp: dict,
    physics_hash: str,
    probe_force: float | None = None,
) -> list[dict]:
    """Simulate the cases of one chunk, one FE trace per case_id through all its rows' forces.

    A case that raises is recorded as failed (all its rows), not fatal. probe_force: N; each
    trace keeps closing past its highest force up to it to measure the finger's capacity on the
    object (what the feasibility model learns from); None = do not probe."""
    cases: dict[int, list[dict]] = {}
    for row in rows:
        cases.setdefault(int(row["case_id"]), []).append(row)
    out = []
    for members in cases.values():
        first = members[0]
        done = [dict(r, physics_hash=physics_hash) for r in members]
        try:
            results = simulate_forces(
                FinRayDesign(first["a"], first["h"]),
                Superquadric(first["a1"], first["a2"], first["e2"]),
                [r["F"] for r in members],
                material=material,
                geometry=geometry,
                probe_force=probe_force,
                **grasp,
            )
            for row, r in zip(done, results):
                row.update({k: getattr(r, k) for k in _RESULT_FIELDS})
                row["flank_x"], row["flank_y"] = r.flank[:, 0], r.flank[:, 1]
        except Exception as err:  # noqa: BLE001 - one bad case must never stop a batch
            nan = float("nan")
            for row in done:
                row.update({k: nan for k in _RESULT_FIELDS})
                row.update(
                    status="failed",
                    reason=f"{type(err).__name__}: {err}",
                    quality=0.0,
                    iterations=0,
                    capacity_exact=False,
                )
                row["flank_x"] = row["flank_y"] = np.full(N_STATIONS, nan)
        out.extend(done)
    return out


# ---- the job ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Summary:
    """What `generate` left on disk: its rows and cases, and what this run computed."""

    out: Path
    n_rows: int
    n_cases: int
    computed: int  # rows computed in this run (0 for a finished dataset)
    counts: dict[str, int]  # rows by status
    wall_time: float
    cases_computed: int = 0  # FE traces run in this run


def _chunk_path(out: Path, k: int) -> Path:
    return out / f"chunk_{k:05d}.parquet"


def _counts(out: Path) -> dict[str, int]:
    import pyarrow.parquet as pq

    counts: Counter[str] = Counter()
    for f in sorted(out.glob("chunk_*.parquet")):
        counts.update(pq.read_table(f, columns=["status"]).column("status").to_pylist())
    return {k: counts.get(k, 0) for k in ("ok", "overshot", "failed")}


def _chunk_index(path: Path) -> int | None:
    stem = path.name.removeprefix("chunk_").removesuffix(".parquet")
    return int(stem) if stem.isdigit() and len(stem) == 5 else None


def _checked_chunks(out: Path, chunks: list[pd.DataFrame], listed: dict) -> dict[str, dict]:
    """The chunks on disk that hold what the plan says, as the manifest lists them: a listed chunk
    must match its entry; an unlisted one (a kill between its write and the manifest's, or a
    dataset from before chunks were listed) must hold exactly its plan rows. A chunk that fails
    is deleted, to be redone; a file that is not a chunk of this plan is an error."""
    checked: dict[str, dict] = {}
    for path in sorted(out.glob("chunk_*.parquet")):
        k = _chunk_index(path)
        if k is None or k >= len(chunks):
            raise ValueError(
                f"{path}: not a chunk of this plan (it has chunks 00000 to {len(chunks) - 1:05d}); remove it"
            )
        try:
            table, entry = read_chunk(path)
            if path.name in listed:
                why = None if entry == listed[path.name] else "it differs from the manifest's record of it"
            else:
                ids = sorted(table.column("sample_id").to_pylist())
                why = None if ids == sorted(chunks[k]["sample_id"].tolist()) else "its rows are not the plan's"
        except DatasetError as err:
            why = str(err)
        if why is None:
            checked[path.name] = entry
        else:
            log.warning("%s fails its check (%s): redoing it", path, why)
            path.unlink()
    return checked


@contextmanager
def _writer_lock(out: Path) -> Iterator[None]:
    """Hold the folder's writer lock (a file beside it, so that it is no part of the dataset): a
    second generate into the same folder is refused; the lock ends with its process, however."""
    lock = out.parent / f".{out.name}.lock"
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
        os.close(fd)
        raise ValueError(
            f"generate.out = {str(out)!r}: another generate (pid {holder}) is writing this dataset; "
            f"wait for it to finish or stop it (lock: {lock})"
        ) from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _end_with_parent(parent: int) -> None:
    """A worker's initializer: exit when the process that started it is gone (killed with
    SIGKILL it cannot stop its pool, and an orphaned worker would run on)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="end-with-parent").start()


def _write_manifest(out: Path, manifest: dict) -> None:
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=2, default=str))


def _run_local(s: Settings, tasks: list[tuple[int, list[dict]]], args: tuple) -> Iterable[tuple[int, list[dict]]]:
    if s.n_jobs == 1:
        for k, cases in tasks:
            yield k, run_chunk(cases, *args)
        return
    with ProcessPoolExecutor(max_workers=s.n_jobs, initializer=_end_with_parent, initargs=(os.getpid(),)) as pool:
        futures = {pool.submit(run_chunk, cases, *args): k for k, cases in tasks}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()


def _dask_client(s: Settings) -> Any:
    from distributed import Client, LocalCluster

    if s.address:
        try:
            return Client(s.address, timeout="3s")
        except (OSError, TimeoutError) as err:
            raise ValueError(f"generate.address = {s.address!r}: no Dask scheduler answered ({err})") from None
    cluster = LocalCluster(n_workers=s.n_jobs, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster)


def _run_dask(client: Any, tasks: list[tuple[int, list[dict]]], args: tuple) -> Iterable[tuple[int, list[dict]]]:
    from distributed import as_completed as dask_completed

    futures = {client.submit(run_chunk, cases, *args, pure=False): k for k, cases in tasks}
    for fut in dask_completed(futures):
        yield futures[fut], fut.result()


def _refuse_another_dataset(out: Path, old: dict, plan_hash: str, physics_hash: str, physics: dict) -> None:
    """ValueError when the folder's manifest is of another plan or physics, naming what differs."""
    if old.get("plan_hash") == plan_hash and old.get("physics_hash") == physics_hash:
        return
    differ = [k for k, v in physics.items() if json.loads(json.dumps(v)) != old.get(k)]
    if old.get("plan_hash") != plan_hash:
        differ.insert(0, "the sampling plan (generate.*)")
    raise ValueError(
        f"generate.out = {str(out)!r} holds a dataset of another plan or physics (not as in this "
        f"config: {', '.join(differ) or 'the physics'}; plan {old.get('plan_hash')} vs {plan_hash}, "
        f"physics {old.get('physics_hash')} vs {physics_hash}); choose another folder or remove it"
    )


def generate(cfg: dict, *, progress: bool = True) -> Summary:
    """Make (or finish) the dataset that `cfg` describes.

    Args:
        cfg: the resolved root config as a plain dict (material, geometry, grasp, generate).
        progress: show a progress bar with rate and time left.
    Returns:
        Summary of the dataset on disk.
    Raises:
        ValueError: a bad config key, an unreachable Dask scheduler, an output folder that holds
            a dataset of another plan or physics, a file in it that is no chunk of this plan, or
            another generate writing to it; raised before any case runs. A chunk on disk that
            fails its check is redone.
    """
    start = time.perf_counter()
    s = Settings.from_config(cfg["generate"])
    material, geometry, grasp, physics_hash = physics_from_config(cfg)
    GraspOptions(**grasp)  # bad grasp options fail here, not in every case
    samples = plan_samples(s)
    n = len(samples)
    n_cases = int(samples["case_id"].max()) + 1 if n else 0
    chunk_of = samples["case_id"].to_numpy() // s.chunk_size  # whole cases per chunk
    chunks = [samples[chunk_of == k] for k in range(-(-n_cases // s.chunk_size))]

    out = s.out
    out.mkdir(parents=True, exist_ok=True)
    physics = {"material": asdict(material), "geometry": asdict(geometry), "grasp": grasp}
    with _writer_lock(out):  # one writer at a time, from the check of what is on disk to the last chunk
        plan_hash = s.plan_hash()
        old = read_manifest(out) if (out / "manifest.json").exists() else {}
        if old:
            _refuse_another_dataset(out, old, plan_hash, physics_hash, physics)
        for stale in [*out.glob(STALE_PATTERN), *out.glob("*.tmp")]:
            stale.unlink()  # a write that a kill interrupted; its chunk is simply redone
        listed = _checked_chunks(out, chunks, old.get("chunks") or {})
        todo = [(k, c) for k, c in enumerate(chunks) if _chunk_path(out, k).name not in listed]
        manifest = {
            "physics_hash": physics_hash,
            "plan_hash": plan_hash,
            "package_version": __version__,
            **physics,
            "config": cfg,
            "n_rows": n,
            "n_cases": n_cases,
            "n_chunks": len(chunks),
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        manifest["created"] = old.get("created", manifest["created"])
        if not todo:
            counts = _counts(out)
            if not old.get("complete", False) or old.get("chunks") != listed:
                # killed after its last chunk and before the manifest, or chunks checked and listed anew
                _write_manifest(
                    out, manifest | {"counts": counts, "complete": True, "chunks": listed, "updated": _now()}
                )
            log.info("%s: all %d rows of %d cases already done (%s); nothing to do", out, n, n_cases, _fmt(counts))
            return Summary(out, n, n_cases, 0, counts, time.perf_counter() - start)

        client = _dask_client(s) if s.scheduler == "dask" else None  # fails fast on a bad address
        done_before = _counts(out)
        _write_manifest(out, manifest | {"counts": done_before, "complete": False, "chunks": listed, "updated": _now()})
        args = (material, geometry, grasp, physics_hash, probe_ceiling(s))
        tasks = [(k, c.to_dict("records")) for k, c in todo]
        counts: Counter[str] = Counter()
        bar = tqdm(
            total=sum(len(c) for _, c in tasks),
            unit="row",
            desc=f"FE rows -> {out}",
            disable=not progress,
            smoothing=0.1,
        )
        try:
            results = _run_dask(client, tasks, args) if client is not None else _run_local(s, tasks, args)
            for k, rows in results:
                path = _chunk_path(out, k)
                write_table(rows, path)
                listed[path.name] = chunk_entry(path.read_bytes(), len(rows))
                counts.update(r["status"] for r in rows)
                # The listing goes to disk with each chunk: a kill loses at most the chunks in flight.
                so_far = {key: done_before.get(key, 0) + counts.get(key, 0) for key in done_before}
                _write_manifest(
                    out, manifest | {"counts": so_far, "complete": False, "chunks": listed, "updated": _now()}
                )
                bar.update(len(rows))
                bar.set_postfix({key: counts.get(key, 0) for key in ("ok", "overshot", "failed")}, refresh=False)
        finally:
            bar.close()
            if client is not None:
                cluster = getattr(client, "cluster", None)
                client.close()
                if cluster is not None:
                    cluster.close()
        total = _counts(out)
        elapsed = time.perf_counter() - start
        _write_manifest(
            out,
            manifest
            | {"counts": total, "complete": True, "chunks": listed, "updated": _now(), "last_run_s": round(elapsed, 2)},
        )
        computed = sum(counts.values())
        traces = len({r["case_id"] for _, c in tasks for r in c})
        log.info(
            "%s: %d rows of %d cases in %.1f s (%.1f rows/s, %.1f traces/s); dataset: %s",
            out,
            computed,
            traces,
            elapsed,
            computed / elapsed,
            traces / elapsed,
            _fmt(total),
        )
        return Summary(out, n, n_cases, computed, total, elapsed, traces)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _fmt(counts: dict[str, int]) -> str:
    return ", ".join(f"{counts.get(k, 0)} {k}" for k in ("ok", "overshot", "failed"))


def hydra_entry(job, prog: str) -> None:  # job: Callable[[dict], Any]
    """Run job(resolved config dict) as a Hydra app on conf/config.yaml; a ValueError (bad config
    or input) ends it with one line on stderr and exit code 2 instead of a traceback."""
    import hydra
    from omegaconf import DictConfig, OmegaConf

    @hydra.main(version_base="1.3", config_path=str(_conf_dir()), config_name="config")
    def _app(cfg: DictConfig) -> None:
        try:
            job(OmegaConf.to_container(cfg, resolve=True))
        except ValueError as err:
            sys.stderr.write(f"{prog}: error: {err}\n")
            raise SystemExit(2) from None

    _app()


def main() -> None:
    """Hydra entry point: `python -m surrogate.generate +experiment=NAME [overrides]`."""
    hydra_entry(generate, "surrogate.generate")


def _conf_dir() -> Path:
    """The Hydra config folder: $SURROGATE_CONF, else ./conf, else the repository's conf/."""
    if os.environ.get("SURROGATE_CONF"):
        return Path(os.environ["SURROGATE_CONF"]).resolve()
    here = Path.cwd() / "conf"
    if (here / "config.yaml").exists():
        return here.resolve()
    return Path(__file__).resolve().parents[2] / "conf"


if __name__ == "__main__":
    main()
