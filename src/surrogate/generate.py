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

import logging
import time
from collections import Counter
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

from ._bar import BarOrLines
from ._version import __version__
from .chunk_runners import close_client, dask_client, run_chunks
from .chunk_store import Ledger, chunk_path, split_chunks, status_counts, take_stock
from .chunk_store import writer_lock as _writer_lock
from .chunk_worker import run_chunk
from .generate_settings import Settings, physics_from_config
from .jobs import hydra_entry, path_of
from .sampling import plan_samples, probe_ceiling, spread_forces, top_force
from .simulate import GraspOptions

log = logging.getLogger(__name__)
STATUSES = ("ok", "overshot", "failed")  # a row's status, in the order progress lists them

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
    n_cases, chunks = split_chunks(samples, s.chunk_size)

    out = path_of(cfg, "dataset")
    out.mkdir(parents=True, exist_ok=True)
    physics = {"material": asdict(material), "geometry": asdict(geometry), "grasp": grasp}
    with _writer_lock(out):  # one writer at a time, from the check of what is on disk to the last chunk
        plan_hash = s.plan_hash()
        old, listed = take_stock(out, chunks, plan_hash, physics_hash, physics)
        todo = [(k, c) for k, c in enumerate(chunks) if chunk_path(out, k).name not in listed]
        head = {
            "physics_hash": physics_hash,
            "plan_hash": plan_hash,
            "package_version": __version__,
            **physics,
            "config": cfg,
            "n_rows": len(samples),
            "n_cases": n_cases,
            "n_chunks": len(chunks),
            "created": datetime.now(UTC).isoformat(timespec="seconds"),
        }
        head["created"] = old.get("created", head["created"])
        ledger = Ledger(out, head, listed)
        if not todo:
            return _nothing_to_do(ledger, old, start)

        client = dask_client(s) if s.scheduler == "dask" else None  # fails fast on a bad address
        done_before = status_counts(out)
        ledger.write(done_before, complete=False)
        args = (material, geometry, grasp, physics_hash, probe_ceiling(s))
        tasks = [(k, c.to_dict("records")) for k, c in todo]
        counts = _compute(s, client, tasks, args, ledger, done_before, progress)
        return _finish(ledger, counts, tasks, start)


def _nothing_to_do(ledger: Ledger, old: dict, start: float) -> Summary:
    """Summary of a dataset whose chunks are all on disk; the manifest completed if it is not yet."""
    out, n, n_cases = ledger.out, ledger.head["n_rows"], ledger.head["n_cases"]
    counts = status_counts(out)
    if not old.get("complete", False) or old.get("chunks") != ledger.chunks:
        # killed after its last chunk and before the manifest, or chunks checked and listed anew
        ledger.write(counts, complete=True)
    log.info("%s: all %d rows of %d cases already done (%s); nothing to do", out, n, n_cases, _fmt(counts))
    return Summary(out, n, n_cases, 0, counts, time.perf_counter() - start)


def _compute(
    s: Settings,
    client: object | None,
    tasks: list[tuple[int, list[dict]]],
    args: tuple,
    ledger: Ledger,
    done_before: dict[str, int],
    progress: bool,
) -> Counter[str]:
    """Run the tasks' chunks, writing each as it lands; this run's rows by status. Progress: a bar
    on a terminal, else (CI, a log file, DVC) a log line at every tenth of the rows (`BarOrLines`)."""
    counts: Counter[str] = Counter()
    total = sum(len(c) for _, c in tasks)
    bar = BarOrLines(total, str(ledger.out), "row", enabled=progress, logger=log, smoothing=0.1)
    try:
        for k, rows in run_chunks(s, client, tasks, args):
            ledger.add_chunk(k, rows)
            counts.update(r["status"] for r in rows)
            # The listing goes to disk with each chunk: a kill loses at most the chunks in flight.
            so_far = {key: done_before.get(key, 0) + counts.get(key, 0) for key in done_before}
            ledger.write(so_far, complete=False)
            bar.update(len(rows), postfix={key: counts.get(key, 0) for key in STATUSES}, detail=_fmt(counts))
    finally:
        bar.close()
        close_client(client)
    return counts


def _finish(ledger: Ledger, counts: Counter[str], tasks: list[tuple[int, list[dict]]], start: float) -> Summary:
    """Mark the dataset complete, log this run's throughput and sum it up."""
    out = ledger.out
    total = status_counts(out)
    elapsed = time.perf_counter() - start
    ledger.write(total, complete=True, last_run_s=round(elapsed, 2))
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
    return Summary(out, ledger.head["n_rows"], ledger.head["n_cases"], computed, total, elapsed, traces)


def _fmt(counts: dict[str, int]) -> str:
    return ", ".join(f"{counts.get(k, 0)} {k}" for k in STATUSES)


def main() -> None:
    """Hydra entry point: `python -m surrogate.generate +experiment=NAME [overrides]`."""
    hydra_entry(generate, "surrogate.generate")


if __name__ == "__main__":
    main()
