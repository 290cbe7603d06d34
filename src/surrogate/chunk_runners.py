"""Where chunks run: in this process, on a local process pool, or on Dask; results come as they finish."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from ._pool import process_unordered
from .chunk_worker import run_chunk
from .generate_settings import Settings

__all__ = ["run_chunks", "dask_client", "close_client"]

Tasks = list[tuple[int, list[dict]]]  # (chunk index, the chunk's plan rows as records)


def _run_local(s: Settings, tasks: Tasks, args: tuple) -> Iterable[tuple[int, list[dict]]]:
    yield from process_unordered(run_chunk, {k: (cases, *args) for k, cases in tasks}, n_jobs=s.n_jobs)


def dask_client(s: Settings) -> Any:
    """A client of the scheduler at generate.address, else of a LocalCluster of n_jobs workers."""
    from distributed import Client, LocalCluster

    if s.address:
        try:
            return Client(s.address, timeout="3s")
        except (OSError, TimeoutError) as err:
            raise ValueError(f"generate.address = {s.address!r}: no Dask scheduler answered ({err})") from None
    cluster = LocalCluster(n_workers=s.n_jobs, threads_per_worker=1, processes=True, dashboard_address=None)
    return Client(cluster)


def _run_dask(client: Any, tasks: Tasks, args: tuple) -> Iterable[tuple[int, list[dict]]]:
    from distributed import as_completed as dask_completed

    futures = {client.submit(run_chunk, cases, *args, pure=False): k for k, cases in tasks}
    for fut in dask_completed(futures):
        yield futures[fut], fut.result()


def run_chunks(s: Settings, client: Any, tasks: Tasks, args: tuple) -> Iterable[tuple[int, list[dict]]]:
    """(chunk index, result rows) of each task as it finishes: on Dask when a client is given, else locally.

    args: run_chunk's arguments after the rows (material, geometry, grasp, physics hash, probe force)."""
    return _run_dask(client, tasks, args) if client is not None else _run_local(s, tasks, args)


def close_client(client: Any) -> None:
    """Close a Dask client and the LocalCluster it started, if any; None is a no-op."""
    if client is not None:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()
