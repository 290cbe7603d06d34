"""The surrogate's baselines in training: k-nearest neighbours and a Gaussian process, fitted and predicting."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import torch

from .targets import TrainingData

__all__ = ["fit_baselines", "kernel_targets", "predict_baseline"]


def fit_baselines(train: TrainingData, cfg: dict, seed: int) -> dict[str, Any]:
    """k-nearest neighbours and a Gaussian process on the same normalised inputs and split."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    from sklearn.neighbors import KNeighborsClassifier, KNeighborsRegressor
    from sklearn.preprocessing import StandardScaler

    t = train.numpy(float)
    x = t.x
    scaler = StandardScaler().fit(x)
    z = scaler.transform(x)
    mf, mq, mv = t.force_reached > 0, t.quality_valid > 0, t.not_failed > 0
    flat = t.disp.reshape(len(x), -1)
    k = int(cfg["knn_k"])
    knn = {
        "disp": KNeighborsRegressor(k, weights="distance").fit(z[mf], flat[mf]),
        "quality": KNeighborsRegressor(k, weights="distance").fit(z[mq], t.quality[mq]),
        "feasible": KNeighborsClassifier(k, weights="distance").fit(z[mv], t.feasible[mv]),
        "max_stress": KNeighborsRegressor(k, weights="distance").fit(z[mf], t.max_stress[mf]),
        "contact_force": KNeighborsRegressor(k, weights="distance").fit(z[mv], t.contact_force[mv]),
    }
    rng = np.random.default_rng(seed)

    def gp(mask: np.ndarray, y: np.ndarray) -> GaussianProcessRegressor:
        # Exact GPs are cubic in the points: learn the kernel (ARD RBF + noise) on a few hundred,
        # then condition on up to gp_max_points with the kernel fixed.
        idx = rng.permutation(np.flatnonzero(mask))
        fit_idx, all_idx = idx[: int(cfg["gp_kernel_points"])], idx[: int(cfg["gp_max_points"])]
        kernel = ConstantKernel(1.0) * RBF(
            length_scale=np.ones(z.shape[1]), length_scale_bounds=(1e-2, 1e3)
        ) + WhiteKernel(1e-3, noise_level_bounds=(1e-10, 1.0))
        with warnings.catch_warnings():  # a hyperparameter at its bound is fine for a baseline
            warnings.simplefilter("ignore", ConvergenceWarning)
            learner = GaussianProcessRegressor(kernel, normalize_y=True, random_state=seed)
            learned = learner.fit(z[fit_idx], kernel_targets(y[fit_idx], int(cfg["gp_kernel_outputs"])))
        return GaussianProcessRegressor(learned.kernel_, normalize_y=True, optimizer=None).fit(z[all_idx], y[all_idx])

    gps = {
        "disp": gp(mf, flat),
        "quality": gp(mq, t.quality),
        "feasible": gp(mv, t.feasible.astype(float)),  # regression on the label, cut at 0.5
        "max_stress": gp(mf, t.max_stress),
        "contact_force": gp(mv, t.contact_force),
    }
    return {"scaler": scaler, "knn": knn, "gp": gps}


def kernel_targets(y: np.ndarray, n_outputs: int) -> np.ndarray:
    """What a GP's kernel is learned on: y (n,) or (n, m) itself, or for more than n_outputs
    outputs (the flank's 128) their n_outputs leading principal components. The likelihood's
    gradient costs a pass over every output: on the flank it was 10 s of a 15 s baseline fit,
    and the leading components carry the shape that the kernel's length scales must fit."""
    if y.ndim == 1 or y.shape[1] <= n_outputs:
        return y
    centred = y - y.mean(axis=0)
    _, _, directions = np.linalg.svd(centred, full_matrices=False)
    return centred @ directions[:n_outputs].T


def predict_baseline(models: dict, scaler: Any, x: torch.Tensor, n_stations: int, kind: str) -> dict[str, np.ndarray]:
    """What one baseline (`kind` "knn" or "gp", its `models` of `fit_baselines`) predicts for x
    (N, 6), with the keys of `scores.predict_surrogate` but the capacity."""
    z = scaler.transform(x.numpy().astype(float))
    out = {"disp": models["disp"].predict(z).reshape(len(z), n_stations, 2)}
    for key in ("quality", "max_stress", "contact_force"):
        out[key] = models[key].predict(z)
    out["feasible"] = models["feasible"].predict_proba(z)[:, 1] if kind == "knn" else models["feasible"].predict(z)
    return out
