"""A dataset as training tensors (`to_tensors`), and its leak-free split by object cells and held-out designs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import torch

from .model import INPUTS
from .targets import TrainingData

__all__ = ["to_tensors", "object_cells", "split", "unseen_object_rows"]


def to_tensors(df: pd.DataFrame, finger_length: float) -> TrainingData:
    """The inputs and targets of a dataset's N rows (see `TrainingData` for the fields).

    disp is the flank minus the straight flank (0, s L). Targets exist where they mean something:
    w_G for feasible grasps, the flank and stress where the force was reached (an over-shot case
    that collapsed stops short of it), the over-shot label and the force reached wherever the FE
    did not fail. capacity: the log of the largest closing force on the object (log N) and 1
    where the FE measured it (a limit point or the stroke limit on the way to F or to the probe
    force past it), 0 where it is a lower bound (the highest force reached).
    """
    x = torch.tensor(df[list(INPUTS)].to_numpy(float), dtype=torch.float32)
    flank = np.stack(df["flank"].to_numpy()) if len(df) else np.zeros((0, 64, 2))
    S = flank.shape[1]
    straight = np.stack([np.zeros(S), np.linspace(0, 1, S) * finger_length], axis=1)
    disp = np.nan_to_num(flank - straight)
    status = df["status"].to_numpy()
    valid = status != "failed"
    reached = valid & np.isclose(df["contact_force"].to_numpy(float), df["F"].to_numpy(float), rtol=5e-3)
    overshot = (status == "overshot").astype(float)
    scalars = np.column_stack([df["quality"], overshot, df["max_stress"], df["contact_force"]]).astype(float)
    # one mask per column of scalars: w_G, the over-shot label, the stress, the force reached
    masks = np.column_stack([status == "ok", valid, reached, valid]).astype(float)
    exact = valid & df["capacity_exact"].to_numpy(bool)
    bound = np.nan_to_num(df["capacity"].to_numpy(float), nan=1.0)
    capacity = np.column_stack([np.log(np.clip(bound, 1e-6, None)), exact]).astype(float)
    return TrainingData(
        x=x,
        disp=torch.tensor(disp, dtype=torch.float32),
        scalars=torch.tensor(np.nan_to_num(scalars), dtype=torch.float32),
        masks=torch.tensor(masks, dtype=torch.float32),
        capacity=torch.tensor(capacity, dtype=torch.float32),
    )


def _cells(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, bins: list[int]) -> np.ndarray:
    """Flat cell index of each row on a regular grid of `bins` over [lo, hi]."""
    idx = np.floor((values - lo) / np.maximum(hi - lo, 1e-12) * np.array(bins)).astype(int)
    idx = np.clip(idx, 0, np.array(bins) - 1)
    return np.ravel_multi_index(idx.T, bins)


def object_cells(df: pd.DataFrame, data_cfg: dict, box: dict) -> np.ndarray:
    """Each row's object cell (N,): a coarse grid over (a1, a2, e2) of `object_bins` over the
    box's object ranges; a named object is a cell of its own."""
    obj = df[["a1", "a2", "e2"]].to_numpy(float)
    lo = np.array([box["object"]["a1"][0], box["object"]["a2"][0], box["object"]["e2"][0]])
    hi = np.array([box["object"]["a1"][1], box["object"]["a2"][1], box["object"]["e2"][1]])
    named = df["object"].to_numpy().astype(str)
    return np.where(named != "", pd.factorize(named)[0] + 10**9, _cells(obj, lo, hi, list(data_cfg["object_bins"])))


def split(df: pd.DataFrame, data_cfg: dict, box: dict) -> dict[str, np.ndarray]:
    """Row indices of train / val / test without leakage.

    Objects are grouped into cells of a coarse grid over (a1, a2, e2) (named objects by name);
    whole cells go to test or val, so test objects are never seen in training. On top, a few cells
    of a grid over the designs (a, h) are held out: their rows go to test as "held-out designs".
    """
    rng = np.random.default_rng(data_cfg["seed"])
    cell = object_cells(df, data_cfg, box)
    groups = np.unique(cell)
    rng.shuffle(groups)
    n_test = max(1, round(data_cfg["test_objects"] * len(groups)))
    n_val = max(1, round(data_cfg["val_objects"] * len(groups)))
    test_obj = np.isin(cell, groups[:n_test])
    val_obj = np.isin(cell, groups[n_test : n_test + n_val])
    des = df[["a", "h"]].to_numpy(float)
    dlo = np.array([box["design"]["a"][0], box["design"]["h"][0]])
    dhi = np.array([box["design"]["a"][1], box["design"]["h"][1]])
    dcell = _cells(des, dlo, dhi, list(data_cfg["design_bins"]))
    dgroups = np.unique(dcell)
    rng.shuffle(dgroups)
    held_design = np.isin(dcell, dgroups[: round(data_cfg["test_designs"] * len(dgroups))])
    test = test_obj | (held_design & ~val_obj)
    val = val_obj & ~held_design
    train = ~(test | val | held_design)
    return {
        "train": np.flatnonzero(train),
        "val": np.flatnonzero(val),
        "test": np.flatnonzero(test),
        "test_designs": np.flatnonzero(held_design & ~test_obj & ~val_obj),
    }


def unseen_object_rows(parts: dict[str, np.ndarray]) -> np.ndarray:
    """The test rows of `split` whose object cells training never saw (the test split less its
    held-out designs), sorted: where generalisation to new objects is measured."""
    return np.setdiff1d(parts["test"], parts["test_designs"])
