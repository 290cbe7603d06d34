"""Files that appear whole or not at all: each write goes to a hidden temporary file beside its
target (same folder, so the rename is atomic) and is renamed onto it only once it is complete."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

__all__ = ["atomic_path", "atomic_write_text", "read_json", "trained_run", "STALE_PATTERN"]

STALE_PATTERN = ".*.tmp.*"  # what a killed write leaves behind (see atomic_path), for a folder's cleanup


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path` (hidden, with the same suffix, so that writers that add one,
    as numpy's savez does, keep its name) to write to inside the block; renamed onto `path` when
    the block ends, removed when it raises."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        yield tmp
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write text to path atomically (see atomic_path)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)
    return Path(path)


def read_json(path: Path, error: type[ValueError], what: str, remedy: str) -> Any:
    """The JSON in path; `error` naming the file, what it is not, and the remedy when it cannot be
    read as JSON ("{path}: not {what} ({why}); {remedy}")."""
    try:
        return json.loads(Path(path).read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise error(f"{path}: not {what} ({err}); {remedy}") from None


def trained_run(folder: str | Path) -> str | None:
    """The MLflow run that trained the model saved in `folder` (its metadata.json's mlflow_run_id,
    as `training_record.save_run` writes it); None where the folder holds no metadata.json."""
    meta = Path(folder) / "metadata.json"
    return json.loads(meta.read_text()).get("mlflow_run_id") if meta.exists() else None
