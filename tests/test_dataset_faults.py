"""A dataset cannot come out short or doubled: every damaged chunk or manifest is refused naming
the file, a resumed generate redoes what fails its check, one writer at a time, and the workers
of a killed generate do not live on."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from conftest import ROOT, compose_config
from test_generate import assert_same_rows

from surrogate.data import DatasetError, load_dataset, read_manifest
from surrogate.generate import _writer_lock, generate


def _config(out: Path) -> dict:
    return compose_config(
        "+experiment=small", f"paths.dataset={out}", "generate.n_cases=16", "generate.n_jobs=1", "generate.chunk_size=4"
    )


def _damage(out: Path, fault: str) -> str:
    """Damage the copy of a dataset in `out`; returns the file the error must name."""
    first = out / "chunk_00001.parquet"
    if fault == "deleted":
        first.unlink()
    elif fault == "duplicated":
        shutil.copy(first, out / "chunk_00001 (copy).parquet")
        return "chunk_00001 (copy).parquet"
    elif fault == "extra":
        shutil.copy(first, out / "chunk_00042.parquet")
        return "chunk_00042.parquet"
    elif fault == "truncated":
        data = first.read_bytes()
        first.write_bytes(data[: len(data) // 2])
    elif fault == "fewer rows":
        table = pq.read_table(first)
        pq.write_table(table.slice(0, table.num_rows - 1), first)
    elif fault == "altered":  # same schema and rows, one value changed
        table = pq.read_table(first)
        i = table.schema.get_field_index("quality")
        pq.write_table(table.set_column(i, "quality", pc.add(table.column("quality"), 0.01)), first)
    return first.name


@pytest.mark.parametrize(
    "fault, word",
    [
        ("deleted", "listed in the manifest but missing"),
        ("duplicated", "not listed in the manifest"),
        ("extra", "not listed in the manifest"),
        ("truncated", "not a readable parquet chunk"),
        ("fewer rows", "rows, the manifest says"),
        ("altered", "altered since it was written"),
    ],
)
def test_a_damaged_chunk_is_refused_by_name_and_a_rerun_restores_or_refuses(small_dataset, tmp_path, fault, word):
    out = tmp_path / "copy"
    shutil.copytree(small_dataset, out)
    name = _damage(out, fault)
    with pytest.raises(DatasetError, match=word) as caught:
        load_dataset(out)
    assert name in str(caught.value)
    if fault in ("duplicated", "extra"):  # files the generator did not write: it will not guess
        with pytest.raises(ValueError, match="not a chunk of this plan") as refused:
            generate(_config(out), progress=False)
        assert name in str(refused.value)
    else:  # redone: the same rows as never damaged
        assert generate(_config(out), progress=False).computed == 16  # that chunk alone: 4 cases x 4 forces
        assert_same_rows(load_dataset(out), load_dataset(small_dataset))


def test_a_corrupt_manifest_is_named_and_a_deleted_one_is_rebuilt_from_the_checked_chunks(small_dataset, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(small_dataset, out)
    (out / "manifest.json").write_text('{"complete": tr')
    for call in (lambda: load_dataset(out), lambda: generate(_config(out), progress=False)):
        with pytest.raises(DatasetError, match="manifest.json: not a readable manifest"):
            call()
    (out / "manifest.json").unlink()
    with pytest.raises(DatasetError, match="no manifest"):
        load_dataset(out)
    assert generate(_config(out), progress=False).computed == 0  # every chunk holds its plan rows: kept
    assert read_manifest(out)["complete"]
    assert_same_rows(load_dataset(out), load_dataset(small_dataset))


def test_a_manifest_edited_to_claim_another_count_is_refused(small_dataset, tmp_path):
    import json

    out = tmp_path / "copy"
    shutil.copytree(small_dataset, out)
    manifest = read_manifest(out)
    manifest["n_rows"] += 4
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(DatasetError, match="64 rows in its chunks, the manifest says 68"):
        load_dataset(out)


def test_a_second_writer_is_refused(small_dataset, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(small_dataset, out)
    with _writer_lock(out):
        with pytest.raises(ValueError, match=f"another generate \\(pid {os.getpid()}\\) is writing this dataset"):
            generate(_config(out), progress=False)
    assert generate(_config(out), progress=False).computed == 0  # free again once the first is done


def _children(pid: int) -> list[int]:
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat.parent.name))
    return kids


@pytest.mark.slow
def test_the_workers_of_a_killed_generate_end_with_it(tmp_path):
    out = tmp_path / "killed"
    args = [sys.executable, "-m", "surrogate.generate", "+experiment=small", f"paths.dataset={out}"]
    args += ["generate.n_cases=16", "generate.n_jobs=2", "generate.chunk_size=2"]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline and not list(out.glob("chunk_*.parquet")):
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert workers, "the pool should be running"
    os.kill(proc.pid, signal.SIGKILL)  # the parent alone: its pool cannot shut down
    proc.wait()
    deadline = time.time() + 10
    while time.time() < deadline and any(Path(f"/proc/{w}").exists() for w in workers):
        time.sleep(0.1)
    alive = [w for w in workers if Path(f"/proc/{w}").exists() and "Z" not in Path(f"/proc/{w}/stat").read_text()]
    assert not alive, f"workers {alive} outlived their parent"


def test_a_write_that_fails_leaves_neither_a_partial_file_nor_its_temporary(tmp_path):
    from surrogate._files import atomic_path, atomic_write_text

    target = tmp_path / "manifest.json"
    atomic_write_text(target, "old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed mid-write")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["manifest.json"]
    with atomic_path(tmp_path / "maps.npz") as tmp:
        assert tmp.suffix == ".npz" and tmp.name.startswith(".")  # numpy keeps the name; globs skip it
        np.savez(tmp, x=np.arange(3))
    assert np.load(tmp_path / "maps.npz")["x"].tolist() == [0, 1, 2]
