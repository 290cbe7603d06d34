"""The one process pool: a function over jobs on worker processes (in this process for one job at a
time), with a progress bar, and workers that end with their parent however it dies."""

from __future__ import annotations

import logging
import os
import threading
import time
from collections.abc import Callable, Hashable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from typing import Any

from ._bar import BarOrLines

__all__ = ["process_map", "process_unordered", "end_with_parent"]

log = logging.getLogger(__name__)


def end_with_parent(parent: int) -> None:
    """A worker's initializer: exit when the process that started it is gone (killed with
    SIGKILL it cannot stop its pool, and an orphaned worker would run on)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="end-with-parent").start()


def _pool(n_jobs: int, n: int, spawn: bool) -> ProcessPoolExecutor:
    # spawn, not fork, where the parent already ran torch's thread pools: a forked copy can hang
    context = get_context("spawn") if spawn else None
    return ProcessPoolExecutor(
        max_workers=min(n_jobs, n), mp_context=context, initializer=end_with_parent, initargs=(os.getpid(),)
    )


def process_map(
    fn: Callable[[Any], Any],
    jobs: Sequence[Any],
    *,
    n_jobs: int,
    desc: str,
    unit: str = "job",
    progress: bool = False,
    chunksize: int = 1,
    spawn: bool = False,
) -> list[Any]:
    """[fn(job) for job in jobs], in order, on n_jobs worker processes (here when n_jobs is 1).

    fn must be a module-level function (it is pickled by reference). With `progress`, a bar
    (`desc`, `unit`) that goes when done on a terminal, else (a log file, CI) a log line at every
    tenth of the jobs."""
    bar = BarOrLines(len(jobs), desc, unit, enabled=progress, logger=log, leave=False)
    results: list[Any] = []
    try:
        if n_jobs == 1 or len(jobs) <= 1:
            for job in jobs:
                results.append(fn(job))
                bar.update()
        else:
            with _pool(n_jobs, len(jobs), spawn) as pool:
                for out in pool.map(fn, jobs, chunksize=chunksize):
                    results.append(out)
                    bar.update()
    finally:
        bar.close()
    return results


def process_unordered(
    fn: Callable[..., Any], jobs: dict[Hashable, tuple], *, n_jobs: int
) -> Iterator[tuple[Hashable, Any]]:
    """(key, fn(*args)) for each key, args of `jobs`, as each finishes, on n_jobs worker processes
    (here, in order, when n_jobs is 1): for a caller that writes each result as it lands."""
    if n_jobs == 1:
        for key, args in jobs.items():
            yield key, fn(*args)
        return
    with _pool(n_jobs, len(jobs), spawn=False) as pool:
        futures = {pool.submit(fn, *args): key for key, args in jobs.items()}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()
