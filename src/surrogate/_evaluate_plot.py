"""The picture `evaluate` writes: per query, the surrogate's and the FE's w_G maps over (a, h) with each
selector's choice and the FE optimum marked."""

from __future__ import annotations

from pathlib import Path

import numpy as np

MARKERS = {  # selector: (marker, colour)
    "surrogate": ("*", "tab:red"),
    "surrogate_verified": ("P", "tab:orange"),
    "lookup": ("s", "tab:green"),
    "knn": ("^", "tab:purple"),
}


def _plot_maps(results: list[dict], net, path: Path, split: str, summary: dict) -> Path:
    """Draw a row of two maps (surrogate, FE) per query of `results` into `path`; returns `path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(results)
    fig, axes = plt.subplots(n, 2, figsize=(9, 3.2 * n), squeeze=False)
    for row, e in zip(axes, results):
        av, hv = e["maps"]["a_values"], e["maps"]["h_values"]
        sur = _surrogate_map(net, e)
        fe = e["maps"]["fe"]
        vmax = max(float(fe.max()), float(sur.max()))
        for ax, m, title in ((row[0], sur, "surrogate"), (row[1], fe, "FE")):
            im = _draw_map(ax, m, title, e, av, hv, vmax)
        fig.colorbar(im, ax=row.tolist(), label="w_G (0 = over-shot)")
    axes[0][1].legend(fontsize=7, loc="lower right")
    med = {k: summary[k]["median_regret"] for k in ("surrogate", "surrogate_verified", "lookup", "knn")}
    fig.suptitle(
        f"{n} held-out queries ({split} objects): median regret " + ", ".join(f"{k} {v:.2%}" for k, v in med.items()),
        fontsize=10,
        y=1.0,
    )
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return path


def _surrogate_map(net, entry: dict) -> np.ndarray:
    """The surrogate's w_G on the query's FE grid, (n_a, n_h); 0 where it predicts an over-shoot."""
    import torch

    A, H = np.meshgrid(entry["maps"]["a_values"], entry["maps"]["h_values"], indexing="ij")
    q = entry["query"]
    x = torch.tensor(
        np.column_stack(
            [
                A.ravel(),
                H.ravel(),
                np.full(A.size, q["F"]),
                np.full(A.size, q["a1"]),
                np.full(A.size, q["a2"]),
                np.full(A.size, q["e2"]),
            ]
        ),
        dtype=torch.float32,
    )
    with torch.no_grad():
        p = net(x)
    return np.where(p.feasible.numpy() > 0.5, p.quality.numpy(), 0.0).reshape(A.shape)


def _draw_map(ax, m: np.ndarray, title: str, e: dict, av: np.ndarray, hv: np.ndarray, vmax: float):
    """One w_G map `m` (n_a, n_h) on `ax`, the selectors' choices and the FE optimum on it; the mesh."""
    im = ax.pcolormesh(hv, av, m, vmin=0.0, vmax=vmax, shading="auto", cmap="viridis")
    for name, (mk, col) in MARKERS.items():
        s = e["selectors"][name]
        if s["a"] is None:  # it answered that no design holds
            continue
        ax.plot(s["h"], s["a"], mk, color=col, ms=9, mec="w", label=name)
    o = e["fe_optimum"]
    ax.plot(o["h"], o["a"], "o", mfc="none", mec="w", ms=12, label="FE optimum")
    q = e["query"]
    shape = f"a1={q['a1']:.0f} a2={q['a2']:.0f} mm e2={q['e2']:.2f}, F={q['F']:.1f} N"
    ax.set_title(
        f"{title} w_G: {shape}\nregret: surrogate {_pct(e, 'surrogate')}, verified {_pct(e, 'surrogate_verified')}",
        fontsize=8,
    )
    ax.set_xlabel("rib spacing h (mm)")
    ax.set_ylabel("rib thickness a (mm)")
    return im


def _pct(entry: dict, selector: str) -> str:
    return f"{entry['selectors'][selector]['regret']:.1%}"
