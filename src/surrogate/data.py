"""The FE dataset D_h: its schema (every column with its unit), parquet I/O and loading.

pandas and pyarrow only: the generator imports this module, so it must not pull in torch.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ._files import atomic_path, read_json

__all__ = [
    "Column",
    "SCHEMA",
    "N_STATIONS",
    "arrow_schema",
    "write_table",
    "load_dataset",
    "is_rounds_dataset",
    "flank_array",
    "read_manifest",
    "read_chunk",
    "chunk_entry",
    "DatasetError",
]

N_STATIONS = 64  # flank points per row


class DatasetError(ValueError):
    """A dataset on disk that does not match what the caller asked for."""


@dataclass(frozen=True)
class Column:
    """One dataset column: arrow type, unit and meaning."""

    name: str
    type: pa.DataType
    unit: str
    description: str


_F64, _I64, _STR = pa.float64(), pa.int64(), pa.string()
_FLANK = pa.list_(pa.float64(), N_STATIONS)

SCHEMA: tuple[Column, ...] = (
    Column("sample_id", _I64, "", "stable id of the row in its sampling plan"),
    Column("case_id", _I64, "", "the (design, object) case: its rows are the forces of one FE trace"),
    Column("a", _F64, "mm", "rib thickness"),
    Column("h", _F64, "mm", "rib spacing"),
    Column("F", _F64, "N", "target grasp (closing) force"),
    Column("a1", _F64, "mm", "object half-size along the closing direction"),
    Column("a2", _F64, "mm", "object half-size along the finger"),
    Column("e2", _F64, "", "object superellipse exponent"),
    Column("object", _STR, "", "name of a library object, empty when sampled"),
    Column("physics_hash", _STR, "", "hash of material, geometry, grasp options and solver revision"),
    Column("status", _STR, "", "ok | overshot | failed"),
    Column("reason", _STR, "", "why not ok"),
    Column("contact_force", _F64, "N", "closing force reached"),
    Column("base_displacement", _F64, "mm", "base travel delta"),
    Column("max_deflection", _F64, "mm", "largest front-flank displacement relative to the base"),
    Column("max_stress", _F64, "MPa", "max |N|/A + |M|c/I over the elements"),
    Column("contact_length", _F64, "mm", "deformed flank length in contact"),
    Column("quality", _F64, "", "w_G = 2|w|, 0 when over-shot or failed"),
    Column("raw_winding", _F64, "", "winding number w of one finger"),
    Column("max_penetration", _F64, "mm", "deepest penetration of the object into the flank"),
    Column("iterations", _I64, "", "Newton evaluations of the case's trace (shared by its rows)"),
    Column(
        "wall_time", _F64, "s", "FE wall time of the case's trace, shared by its rows (a measurement: not reproducible)"
    ),
    Column(
        "capacity", _F64, "N", "largest closing force on the object if capacity_exact, else a lower bound (per case)"
    ),
    Column("capacity_exact", pa.bool_(), "", "capacity measured (a limit point or the stroke limit was met)"),
    Column("flank_x", _FLANK, "mm", "deformed front flank x at 64 equal arc-length stations, base to tip"),
    Column("flank_y", _FLANK, "mm", "deformed front flank y at the same stations"),
)

INPUTS = ("a", "h", "F", "a1", "a2", "e2")


def arrow_schema() -> pa.Schema:
    return pa.schema([pa.field(c.name, c.type) for c in SCHEMA])


def write_table(rows: list[dict], path: Path) -> None:
    """Write rows (dicts with every schema column; flanks as (64,) arrays) atomically to parquet.

    The file appears complete or not at all: it is written beside its final name and renamed.
    """
    schema = arrow_schema()
    columns = {}
    for col in SCHEMA:
        values = [r[col.name] for r in rows]
        if col.type == _FLANK:
            values = [np.asarray(v, dtype=float).tolist() for v in values]
        columns[col.name] = pa.array(values, type=col.type)
    table = pa.table(columns, schema=schema)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_manifest(folder: str | Path) -> dict:
    """A dataset's manifest.json as a dict; DatasetError naming the file when missing or corrupt."""
    path = Path(folder) / "manifest.json"
    if not path.exists():
        raise DatasetError(f"{path}: no manifest; is {folder} a dataset made by `python -m surrogate.generate`?")
    manifest = read_json(path, DatasetError, "a readable manifest", "delete the folder and generate it again")
    if not isinstance(manifest, dict):
        raise DatasetError(f"{path}: not a manifest (a JSON {type(manifest).__name__}, expected an object)")
    return manifest


def chunk_entry(data: bytes, rows: int) -> dict:
    """What a manifest records of a chunk: its rows and the SHA-256 of its bytes."""
    return {"rows": int(rows), "sha256": hashlib.sha256(data).hexdigest()}


def read_chunk(path: Path) -> tuple[pa.Table, dict]:
    """A chunk's table, checked against SCHEMA (DatasetError naming the file and column), and its
    manifest entry as the file stands."""
    data = path.read_bytes()
    try:
        table = pq.read_table(pa.BufferReader(data))
    except (pa.ArrowInvalid, OSError) as err:
        raise DatasetError(f"{path}: not a readable parquet chunk ({err})") from None
    for field in arrow_schema():
        if field.name not in table.column_names:
            raise DatasetError(
                f"{path}: column {field.name!r} is missing (made by an older version of the generator? "
                f"delete {path.parent} and generate it again)"
            )
        if not table.schema.field(field.name).type.equals(field.type):
            raise DatasetError(
                f"{path}: column {field.name!r} has type {table.schema.field(field.name).type}, expected {field.type}"
            )
    return table, chunk_entry(data, table.num_rows)


def load_dataset(folder: str | Path, *, physics_hash: str | None = None, require_complete: bool = True) -> pd.DataFrame:
    """Load a generated dataset as a DataFrame sorted by sample_id, with a `flank` column.

    Args:
        folder: the generator's output folder (parquet chunks and manifest.json).
        physics_hash: when given, the dataset must have been made with this material/geometry.
        require_complete: refuse a dataset whose generation has not finished.
    Returns:
        DataFrame with the SCHEMA columns and `flank`, one (64, 2) float array per row.
    Raises:
        DatasetError (a ValueError), naming the file: a missing folder, manifest or column, a
        corrupt manifest, a wrong dtype, another material or geometry, an unfinished dataset, a
        chunk missing, unlisted (extra, duplicated), truncated or altered since it was written.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise DatasetError(f"{folder}: no such dataset folder")
    manifest = read_manifest(folder)
    if physics_hash is not None and manifest.get("physics_hash") != physics_hash:
        raise DatasetError(
            f"{folder}: made with physics hash {manifest.get('physics_hash')} (material "
            f"{manifest.get('material', {}).get('name')}), "
            f"expected {physics_hash}: another material, geometry or grasp options"
        )
    if isinstance(manifest.get("rounds"), list):
        return _load_rounds(folder, manifest)
    if require_complete and not manifest.get("complete", False):
        raise DatasetError(
            f"{folder}: generation not finished ({manifest.get('counts', {})}); rerun the generator to resume it"
        )
    listed = manifest.get("chunks")
    if not isinstance(listed, dict):
        raise DatasetError(
            f"{folder}/manifest.json lists no chunks (made before datasets listed theirs): run the generator on it "
            "once with the same settings to check and list them"
        )
    present = {f.name for f in folder.glob("chunk_*.parquet")}
    missing, extra = sorted(set(listed) - present), sorted(present - set(listed))
    if missing:
        raise DatasetError(f"{folder}: {', '.join(missing)} listed in the manifest but missing; rerun the generator")
    if extra:
        raise DatasetError(
            f"{folder}: {', '.join(extra)} not listed in the manifest (copied in, or left by another run?); remove them"
        )
    if not listed:
        raise DatasetError(f"{folder}: no parquet chunks")
    expected = arrow_schema()
    tables = []
    for name in sorted(listed):
        table, entry = read_chunk(folder / name)
        if entry["rows"] != listed[name].get("rows"):
            raise DatasetError(
                f"{folder / name}: {entry['rows']} rows, the manifest says {listed[name].get('rows')}; "
                "delete it and rerun the generator"
            )
        if entry["sha256"] != listed[name].get("sha256"):
            raise DatasetError(
                f"{folder / name}: altered since it was written (its SHA-256 differs from the manifest's); "
                "delete it and rerun the generator"
            )
        tables.append(table.select(expected.names))
    n_rows = sum(t.num_rows for t in tables)
    if require_complete and n_rows != manifest.get("n_rows", n_rows):
        raise DatasetError(f"{folder}: {n_rows} rows in its chunks, the manifest says {manifest['n_rows']}")
    df = pa.concat_tables(tables).to_pandas()
    if df["sample_id"].duplicated().any():
        twice = df["sample_id"][df["sample_id"].duplicated()].unique()[:5].tolist()
        raise DatasetError(f"{folder}: sample ids {twice} appear in more than one row; delete it and generate again")
    df["flank"] = [np.column_stack([x, y]) for x, y in zip(df.pop("flank_x"), df.pop("flank_y"))]
    return df.sort_values("sample_id", kind="stable").reset_index(drop=True)


def is_rounds_dataset(folder: str | Path) -> bool:
    """Whether `folder` holds an active-learning dataset (a manifest listing its rounds' folders)."""
    path = Path(folder) / "manifest.json"
    return path.exists() and isinstance(read_manifest(folder).get("rounds"), list)


def _load_rounds(folder: Path, manifest: dict) -> pd.DataFrame:
    """An active-learning dataset: the rows of each round's folder (an ordinary dataset, checked as
    one), with a `round` column and case and sample ids counted on across the rounds."""
    if not manifest["rounds"]:
        raise DatasetError(f"{folder}: an active-learning dataset with no finished round yet; run its job")
    frames, cases, samples = [], 0, 0
    for r in manifest["rounds"]:
        df = load_dataset(folder / r["folder"], physics_hash=manifest.get("physics_hash"))
        if int(df["case_id"].nunique()) != r["n_cases"]:
            raise DatasetError(
                f"{folder / r['folder']}: {df['case_id'].nunique()} cases, the manifest says {r['n_cases']}"
            )
        df["case_id"] += cases
        df["sample_id"] += samples
        df["round"] = np.int64(r["round"])
        cases, samples = cases + r["n_cases"], samples + len(df)
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def flank_array(df: pd.DataFrame) -> np.ndarray:
    """(n, 64, 2) array of the flanks of a loaded dataset, mm."""
    return np.stack(df["flank"].to_numpy()) if len(df) else np.zeros((0, N_STATIONS, 2))
