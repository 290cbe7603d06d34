"""Test metrics of predictions against the FE (`metrics`), and the surrogate's predictions for them."""

from __future__ import annotations

import numpy as np
import torch

from .model import Surrogate
from .targets import TrainingData

__all__ = ["metrics", "predict_surrogate"]


def metrics(pred: dict[str, np.ndarray], true: TrainingData, finger_length: float) -> dict[str, float]:
    """Test metrics of predictions {'disp' (N,S,2), 'quality', 'feasible' (N,) probability, ...}.

    flank_rmse_mm: RMSE over stations and both coordinates where the flank is defined;
    flank_rmse_rel: that over the mean max deflection of the same rows; quality_mae: mean |error|
    of w_G over feasible rows (an over-shot grasp scores 0 by definition: feasible_acc measures
    that part); feasible_acc: accuracy of P(feasible) > 0.5 where the FE did not fail;
    feasible_brier: the mean squared error of that probability; capacity_rmse_rel: RMSE of the
    log capacity (a relative error) where the FE measured it.
    """
    t = true.numpy()
    m_flank, m_q, m_valid = t.force_reached > 0, t.quality_valid > 0, t.not_failed > 0
    disp = t.disp
    err = pred["disp"][m_flank] - disp[m_flank]
    rmse = float(np.sqrt(np.mean(err**2))) if m_flank.any() else float("nan")
    d = float(np.mean(np.max(np.linalg.norm(disp[m_flank], axis=2), axis=1))) if m_flank.any() else float("nan")
    feasible_true = t.feasible
    out = {
        "flank_rmse_mm": rmse,
        "flank_rmse_rel": rmse / d,
        "quality_mae": float(np.mean(np.abs(pred["quality"][m_q] - t.quality[m_q]))),
        "feasible_acc": float(np.mean((pred["feasible"][m_valid] > 0.5) == feasible_true[m_valid])),
        "feasible_brier": float(np.mean((pred["feasible"][m_valid] - feasible_true[m_valid]) ** 2)),
        "max_stress_mae_mpa": float(np.mean(np.abs(pred["max_stress"][m_flank] - t.max_stress[m_flank]))),
        "contact_force_mae_n": float(np.mean(np.abs(pred["contact_force"][m_valid] - t.contact_force[m_valid]))),
        "n": int(len(t.x)),
    }
    exact = (t.capacity_exact > 0) & m_valid
    if "capacity" in pred and exact.any():
        log_err = np.log(pred["capacity"][exact]) - t.log_capacity[exact]
        out["capacity_rmse_rel"] = float(np.sqrt(np.mean(log_err**2)))
    return out


def predict_surrogate(net: Surrogate, x: torch.Tensor, batch: int = 4096) -> dict[str, np.ndarray]:
    """The ensemble means of `net` for inputs x (N, 6), in batches: {'disp' (N, S, 2) mm from the
    straight flank, 'quality', 'feasible', 'max_stress', 'contact_force', 'capacity' (N,)}."""
    outs = []
    with torch.no_grad():
        for i in range(0, len(x), batch):
            outs.append(net(x[i : i + batch]))
    cat = {
        k: torch.cat([getattr(o, k) for o in outs]).numpy()
        for k in ("flank", "quality", "feasible", "max_stress", "contact_force", "capacity")
    }
    cat["disp"] = cat.pop("flank") - net.straight.numpy()
    return cat
