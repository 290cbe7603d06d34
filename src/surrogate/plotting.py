"""Pictures of one grasp: undeformed and deformed finger, the object and the contact forces."""

from __future__ import annotations

from pathlib import Path

# No backend is forced: without a display matplotlib draws with Agg by itself, and in a notebook
# the inline backend shows what plot_front returns. Figures written to files are closed at once.
import matplotlib.pyplot as plt
import numpy as np

from .objects import Superquadric
from .simulate import GraspResult
from .targets import TrainingData

__all__ = ["plot_grasp", "parity_plots", "flank_examples", "plot_front"]


def plot_grasp(result: GraspResult, obj: Superquadric, path: str | Path, *, title: str = "") -> Path:
    """Draw a simulated grasp (it needs `keep_state=True`) and save it as an image.

    The finger is drawn in the finger frame (base fixed at y = 0), the mirrored second finger is
    left out. Arrows show the contact forces on the finger, scaled to the object size.

    Args:
        result: a GraspResult with its state.
        obj: the object that was grasped.
        path: output file (.png, .pdf or .svg).
        title: first line of the title; the status and quality follow.
    Returns:
        The path written.
    """
    if result.state is None:
        raise ValueError("result.state = None: simulate with keep_state=True to plot a grasp")
    st = result.state
    frame, u = st.frame, st.displacements
    fig, ax = plt.subplots(figsize=(6.0, 6.5))
    for xy, style, label in (
        (frame.nodes, dict(color="0.7", lw=0.8), "undeformed"),
        (frame.nodes + u[:, :2], dict(color="tab:blue", lw=1.2), "deformed"),
    ):
        segments = xy[frame.elements]
        for k, seg in enumerate(segments):
            ax.plot(seg[:, 0], seg[:, 1], **style, label=label if k == 0 else None)
    contour = obj.contour(400) + st.object_centre
    ax.fill(contour[:, 0], contour[:, 1], color="tab:orange", alpha=0.35, lw=0)
    ax.plot(*np.vstack([contour, contour[:1]]).T, color="tab:orange", lw=1.2, label="object")
    ax.plot(*st.object_centre, "+", color="tab:orange")
    forces = st.contact_forces
    magnitude = np.linalg.norm(forces, axis=1)
    shown = magnitude > 1e-3 * max(result.force, 1e-12)
    if np.any(shown):
        scale = 0.3 * max(obj.a1, obj.a2) / float(magnitude.max())
        # Drawn at the contact surface, pointing along the force on the finger.
        tips = st.contact_points[shown]
        ax.quiver(
            tips[:, 0],
            tips[:, 1],
            forces[shown, 0] * scale,
            forces[shown, 1] * scale,
            angles="xy",
            scale_units="xy",
            scale=1.0,
            color="tab:red",
            width=0.004,
            label="contact force",
        )
    ax.axhline(0.0, color="k", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), closing direction")
    ax.set_ylabel("y (mm), along the finger")
    status = result.status if not result.reason else f"{result.status}: {result.reason}"
    head = f"{title}\n" if title else ""
    ax.set_title(
        f"{head}w_G = {result.quality:.4f} (raw w = {result.raw_winding:.4f}), F = {result.contact_force:.3g} "
        f"N\n{status}",
        fontsize=9,
    )
    ax.legend(loc="lower left", fontsize=8)
    return _save(fig, path, dpi=130, bbox_inches="tight")


def parity_plots(pred: dict, true: TrainingData, path: str | Path, *, split: str = "test") -> Path:
    """Predicted against FE values on the rows of `split` (named on the figure): w_G, max stress,
    closing force, capacity (where the FE measured it), flank; each panel with its RMSE and rows."""
    t = true.numpy()
    mf, mq, mv = t.force_reached > 0, t.quality_valid > 0, t.not_failed > 0
    exact = mv & (t.capacity_exact > 0)
    panels = [
        ("w_G (feasible grasps)", "", t.quality[mq], pred["quality"][mq]),
        ("max stress", "MPa", t.max_stress[mf], pred["max_stress"][mf]),
        ("closing force reached", "N", t.contact_force[mv], pred["contact_force"][mv]),
        ("force capacity (measured)", "N", np.exp(t.log_capacity[exact]), pred["capacity"][exact]),
        ("flank displacement", "mm", t.disp[mf].ravel(), pred["disp"][mf].ravel()),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(4 * len(panels), 4.3))
    for ax, (label, unit, fe, p) in zip(axes, panels):
        ax.plot(fe, p, ".", ms=2, alpha=0.5)
        lo, hi = (float(np.min(fe)), float(np.max(fe))) if len(fe) else (0.0, 1.0)
        ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        units = f" ({unit})" if unit else ""
        ax.set_xlabel(f"FE{units}")
        ax.set_ylabel(f"surrogate{units}")
        rmse = float(np.sqrt(np.mean((p - fe) ** 2))) if len(fe) else float("nan")
        ax.set_title(f"{label}\nRMSE {rmse:.3g}{' ' + unit if unit else ''}, {len(fe)} values", fontsize=9)
    fig.suptitle(f"surrogate against FE on the {split} rows", fontsize=11)
    fig.tight_layout()
    return _save(fig, path, dpi=110)


def flank_examples(
    pred: dict, true: TrainingData, straight: np.ndarray, path: str | Path, n: int = 6, *, split: str = "test"
) -> Path:
    """Predicted and FE deformed flanks of n rows of `split` (finger frame, mm), each with its RMSE."""
    t = true.numpy()
    x, disp = t.x, t.disp
    rows = np.flatnonzero(t.force_reached > 0)
    rows = rows[np.linspace(0, len(rows) - 1, min(n, len(rows))).astype(int)] if len(rows) else rows
    fig, axes = plt.subplots(1, max(len(rows), 1), figsize=(2.6 * max(len(rows), 1), 4.8), squeeze=False)
    for ax, r in zip(axes[0], rows):
        fe, sg = straight + disp[r], straight + pred["disp"][r]
        ax.plot(straight[:, 0], straight[:, 1], color="0.7", lw=0.8, label="undeformed")
        ax.plot(fe[:, 0], fe[:, 1], color="k", lw=1.5, label="FE")
        ax.plot(sg[:, 0], sg[:, 1], "--", color="tab:red", lw=1.2, label="surrogate")
        a, h, F, a1, a2, e2 = x[r]
        rmse = float(np.sqrt(np.mean((pred["disp"][r] - disp[r]) ** 2)))
        ax.set_title(
            f"a={a:.2f} h={h:.1f} mm F={F:.1f} N\nobj {a1:.0f}x{a2:.0f} mm e2={e2:.2f}\nRMSE {rmse:.2f} mm", fontsize=7
        )
        ax.set_xlabel("x (mm), the object on +x", fontsize=7)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
    axes[0][0].set_ylabel("y, base to tip (mm)", fontsize=7)
    axes[0][0].legend(fontsize=6)
    fig.suptitle(f"deformed front flank, FE and surrogate: {split} rows", fontsize=9)
    fig.tight_layout()
    return _save(fig, path, dpi=110)


def plot_front(front, path: str | Path | None, *, title: str = "", chosen: tuple[float, float] | None = None):
    """The design trade-offs of `pareto_designs` (a DataFrame with a, h, quality, margin, stress):
    w_G against the force margin, coloured by the stress ratio, beside the same designs in the
    (h, a) plane; `chosen` (a, h) mm marked; the FE's values as hollow circles where checked.
    Returns the path written, or the Figure when path is None (to show inline)."""
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    colour = front["stress"] if "stress" in front else None
    sc = ax.scatter(front["margin"], front["quality"], c=colour, s=14, cmap="viridis", label="surrogate front")
    if "fe_quality" in front and "fe_margin" in front:
        held = front["fe_status"] == "ok"
        ax.scatter(
            front["fe_margin"][held], front["fe_quality"][held], s=30, facecolors="none", edgecolors="tab:red", lw=0.8,
            label="FE of the same designs",
        )  # fmt: skip
    if colour is not None:
        fig.colorbar(sc, ax=ax, label="max stress / yield strength")
    ax2.scatter(front["h"], front["a"], c=colour, s=14, cmap="viridis")
    if chosen is not None:
        row = front[(front.a == chosen[0]) & (front.h == chosen[1])]
        if len(row):
            ax.plot(row["margin"], row["quality"], "*", color="tab:red", ms=14, mec="w", label="predict_design")
        ax2.plot(chosen[1], chosen[0], "*", color="tab:red", ms=14, mec="w", label="predict_design")
        ax2.legend(fontsize=8)
    ax.set_xlabel("force margin, capacity / F")
    ax.set_ylabel("w_G")
    ax.legend(fontsize=8, loc="lower left")
    ax2.set_xlabel("rib spacing h (mm)")
    ax2.set_ylabel("rib thickness a (mm)")
    ax2.set_title(f"the {len(front)} non-dominated designs", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig if path is None else _save(fig, path, dpi=120)


def _save(fig, path: str | Path, **savefig) -> Path:  # a matplotlib Figure
    """Write a figure (creating its folder) and free it."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, **savefig)
    plt.close(fig)
    return out
