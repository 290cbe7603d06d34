"""A dataset folder as chunks on disk: their files and checks, the folder's writer lock and its manifest."""

from __future__ import annotations

import fcntl
import json
import logging
import os
from collections import Counter
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import pandas as pd

from ._files import STALE_PATTERN, atomic_write_text
from .data import DatasetError, chunk_entry, read_chunk, read_manifest, write_table

log = logging.getLogger(__name__)

__all__ = [
    "Ledger",
    "chunk_path",
    "split_chunks",
    "status_counts",
    "take_stock",
    "write_manifest",
    "writer_lock",
]


def split_chunks(samples: pd.DataFrame, chunk_size: int) -> tuple[int, list[pd.DataFrame]]:
    """The plan's number of cases and its rows in chunks of `chunk_size` whole cases, in case order."""
    n_cases = int(samples["case_id"].max()) + 1 if len(samples) else 0
    chunk_of = samples["case_id"].to_numpy() // chunk_size  # whole cases per chunk
    return n_cases, [samples[chunk_of == k] for k in range(-(-n_cases // chunk_size))]


def chunk_path(out: Path, k: int) -> Path:
    return out / f"chunk_{k:05d}.parquet"


def status_counts(out: Path) -> dict[str, int]:
    """Rows on disk by status (ok, overshot, failed)."""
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


def _refuse_another_dataset(out: Path, old: dict, plan_hash: str, physics_hash: str, physics: dict) -> None:
    """ValueError when the folder's manifest is of another plan or physics, naming what differs."""
    if old.get("plan_hash") == plan_hash and old.get("physics_hash") == physics_hash:
        return
    differ = [k for k, v in physics.items() if json.loads(json.dumps(v)) != old.get(k)]
    if old.get("plan_hash") != plan_hash:
        differ.insert(0, "the sampling plan (generate.*)")
    raise ValueError(
        f"paths.dataset = {str(out)!r} holds a dataset of another plan or physics (not as in this "
        f"config: {', '.join(differ) or 'the physics'}; plan {old.get('plan_hash')} vs {plan_hash}, "
        f"physics {old.get('physics_hash')} vs {physics_hash}); choose another folder or remove it"
    )


def take_stock(
    out: Path, chunks: list[pd.DataFrame], plan_hash: str, physics_hash: str, physics: dict
) -> tuple[dict, dict[str, dict]]:
    """The folder's old manifest ({} if none) and its chunks that pass their checks, by file name.

    Refuses a folder of another plan or physics, and removes the leftovers of interrupted writes."""
    old = read_manifest(out) if (out / "manifest.json").exists() else {}
    if old:
        _refuse_another_dataset(out, old, plan_hash, physics_hash, physics)
    for stale in [*out.glob(STALE_PATTERN), *out.glob("*.tmp")]:
        stale.unlink()  # a write that a kill interrupted; its chunk is simply redone
    return old, _checked_chunks(out, chunks, old.get("chunks") or {})


@contextmanager
def writer_lock(out: Path) -> Iterator[None]:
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
            f"paths.dataset = {str(out)!r}: another generate (pid {holder}) is writing this dataset; "
            f"wait for it to finish or stop it (lock: {lock})"
        ) from None
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def write_manifest(out: Path, manifest: dict) -> None:
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=2, default=str))


@dataclass(frozen=True)
class Ledger:
    """The manifest a run keeps: its fixed head and the chunks on disk, checked or written by this run."""

    out: Path
    head: dict[str, Any]  # hashes, physics, config and sizes: what does not change while the run goes on
    chunks: dict[str, dict]  # file name -> chunk_entry; grows as chunks land

    def add_chunk(self, k: int, rows: list[dict]) -> None:
        """Write chunk k atomically and list it (not yet on disk in the manifest)."""
        path = chunk_path(self.out, k)
        write_table(rows, path)
        self.chunks[path.name] = chunk_entry(path.read_bytes(), len(rows))

    def write(self, counts: dict[str, int], *, complete: bool, **extra: Any) -> None:
        """The manifest as it stands: head, rows by status, done or not, the chunks listed so far."""
        state = {"counts": counts, "complete": complete, "chunks": self.chunks, "updated": _now()}
        write_manifest(self.out, self.head | state | extra)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")
