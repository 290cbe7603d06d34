"""The design search: a batched grid screen, gradient refinement inside the box, and the printable
designs around the best ranked under a print tolerance; and the DesignChoice it makes of them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from .answers import DesignChoice, NoFeasibleDesign
from .model import Surrogate
from .objective import _penalised, _screening_dtype, _Settings, design_inputs


@dataclass
class _Found:
    """A search's outcome: the contenders cand (n, 2) mm on the print grid, `_objective` at them,
    that under the print tolerance (`ranked`) and its order, best first; and the grid's most
    capable design (a, h) mm with its predicted capacity, N."""

    settings: _Settings
    cand: torch.Tensor
    contenders: dict[str, torch.Tensor]
    ranked: dict[str, torch.Tensor]
    order: torch.Tensor
    capable: tuple[float, float]
    capacity: float
    ceiling: float = math.inf  # N, the force up to which the model's data measured capacities

    def infeasible(self, fe: pd.DataFrame | None) -> NoFeasibleDesign:
        """The error for this search: nothing meets min_feasible, or (fe given) nothing the FE checked holds."""
        s, best = self.settings, float(self.ranked["feasible"].max())
        asked = [f"{k} {'>=' if k == 'margin' else '<='} {v:g}" for k, v in s.constraints if k != "stress_error"]
        held = f"P(feasible{', ' + ', '.join(asked) if asked else ''})"
        if fe is None:
            why = f"no design in the box reaches {held} >= {s.min_feasible:g} (the best: {best:.3f})"
        else:
            why = f"the FE confirms none of the {len(fe[['a', 'h']].drop_duplicates())} designs it checked"
        return NoFeasibleDesign(
            why,
            [n for n, _ in s.objects],
            s.forces,
            feasible_prob=best,
            capable=self.capable,
            capacity=self.capacity,
            fe=fe,
            ceiling=self.ceiling,
        )


def _search(
    net: Surrogate,
    space: dict,
    settings: _Settings,
    grid: int,
    refine_steps: int,
    resolution: float,
    tolerance: tuple[float, float],
    top_k: int,
) -> _Found:
    """Screen a grid x grid design grid, refine the best three by gradient steps, rank the
    printable designs around them (and the best grid points) under the print tolerance."""
    ga, gh, res = _screen(net, space, settings, grid)
    top_capacity = int(torch.argmax(res["capacity"]))
    capable = tuple(float(v) for v in _printed(torch.stack([ga[top_capacity], gh[top_capacity]]), resolution))
    starts = torch.topk(res["objective"], k=min(3, len(ga))).indices
    refined = _refined(net, space, settings, ga[starts], gh[starts], refine_steps)
    with torch.no_grad():
        best_grid = torch.topk(res["objective"], k=min(max(24, top_k), len(ga))).indices
        cand = _candidates(space, resolution, refined, (ga[best_grid], gh[best_grid]))
        contenders = settings.objective(net, cand[:, 0], cand[:, 1])
        keep = torch.topk(contenders["objective"], k=min(24, len(cand))).indices
        cand = cand[keep]
        contenders = {k: v[keep] for k, v in contenders.items()}
        ranked, order = _rank(net, cand, contenders, tolerance, settings)
    return _Found(settings, cand, contenders, ranked, order, capable, float(res["capacity"][top_capacity]))


def _screen(
    net: Surrogate, space: dict, settings: _Settings, grid: int
) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
    """The grid x grid designs a, h (grid**2,) mm and the objective at them."""
    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    with torch.no_grad():
        ga, gh = torch.meshgrid(torch.linspace(a_lo, a_hi, grid), torch.linspace(h_lo, h_hi, grid), indexing="ij")
        ga, gh = ga.reshape(-1), gh.reshape(-1)
        # The grid only screens: its best points are refined and all are ranked in float32.
        dtype = _screening_dtype(net, len(ga) * len(settings.objects), torch.get_num_threads())
        return ga, gh, settings.objective(net, ga, gh, dtype)


def _refined(
    net: Surrogate, space: dict, settings: _Settings, a0: torch.Tensor, h0: torch.Tensor, steps: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Designs a, h (n,) mm after `steps` gradient steps up the objective from a0, h0 (n,) mm, in
    unit coordinates clamped to the box."""
    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    u = torch.stack([(a0 - a_lo) / (a_hi - a_lo), (h0 - h_lo) / (h_hi - h_lo)], dim=1).clone().requires_grad_(True)
    opt = torch.optim.Adam([u], lr=0.04)
    for _ in range(steps):
        opt.zero_grad()
        a = a_lo + u[:, 0] * (a_hi - a_lo)
        h = h_lo + u[:, 1] * (h_hi - h_lo)
        (-settings.objective(net, a, h)["objective"].sum()).backward()
        opt.step()
        with torch.no_grad():
            u.clamp_(0.0, 1.0)
    with torch.no_grad():
        return (a_lo + u[:, 0] * (a_hi - a_lo)).detach(), (h_lo + u[:, 1] * (h_hi - h_lo)).detach()


def _candidates(
    space: dict,
    resolution: float,
    refined: tuple[torch.Tensor, torch.Tensor],
    best_grid: tuple[torch.Tensor, torch.Tensor],
) -> torch.Tensor:
    """(n, 2) mm, the distinct candidates at the printable resolution: the corners around every
    refined design, and the best grid points rounded (for the alternatives); all inside the box."""
    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    (a_ref, h_ref), (a_grid, h_grid) = refined, best_grid
    ca = torch.cat(
        [_snap(a_ref, a_lo, a_hi, up, resolution) for up in (False, True) for _ in (0, 1)]
        + [_snap(a_grid, a_lo, a_hi, False, resolution)]
    )
    ch = torch.cat(
        [_snap(h_ref, h_lo, h_hi, up, resolution) for _ in (0, 1) for up in (False, True)]
        + [_snap(h_grid, h_lo, h_hi, False, resolution)]
    )
    return (
        torch.unique(torch.round(torch.stack([ca, ch], 1) / resolution).to(torch.int64), dim=0).to(torch.float32)
        * resolution
    )


def _snap(v: torch.Tensor, lo: float, hi: float, up: bool, resolution: float) -> torch.Tensor:
    """v (mm) rounded up or down to the print grid, inside [lo, hi]."""
    f = torch.ceil(v / resolution - 1e-9) if up else torch.floor(v / resolution + 1e-9)
    return torch.clamp(
        f * resolution,
        math.ceil(lo / resolution - 1e-9) * resolution,
        math.floor(hi / resolution + 1e-9) * resolution,
    )


def _choice(
    net: Surrogate, found: _Found, best: int, resolution: float, top_k: int, reasons: list[str], meta: dict
) -> DesignChoice:
    """The DesignChoice of contender `best`, with the full forward pass (flank, stress, force) there."""
    s, r, cand = found.settings, found.ranked, found.cand
    a_best, h_best = (float(v) for v in _printed(cand[best], resolution))
    with torch.no_grad():
        x = design_inputs(cand[best : best + 1, 0], cand[best : best + 1, 1], s.objects, s.forces)
        full = net(x.reshape(-1, 6))
    flank = full.flank.numpy()
    return DesignChoice(
        a=a_best,
        h=h_best,
        quality=float(r["quality"][best]),
        quality_std=float(r["quality_std"][best]),
        feasible_prob=float(r["feasible"][best]),
        flank=flank[0] if len(s.objects) == 1 else flank,
        max_stress=float(full.max_stress.max()),
        contact_force=float(full.contact_force[0]),
        score=float(r["score"][best]),
        alternatives=_alternatives(cand, r, found.order, top_k, resolution),
        in_distribution=not reasons,
        reasons=reasons,
        objects=[n for n, _ in s.objects],
        forces=s.forces,
        model=str(meta.get("source", "")),
    )


def _rank(
    net: Surrogate,
    cand: torch.Tensor,
    contenders: dict[str, torch.Tensor],
    tolerance: tuple[float, float],
    settings: _Settings,
) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
    """The contenders' objective (and feasibility) under a print tolerance (da, dh) mm, and their
    order, best first. cand (n, 2) mm; contenders: `_objective` at cand, left unchanged."""
    ta, th = tolerance
    r = dict(contenders)
    if ta > 0 or th > 0:
        # A printed finger is only as good as its neighbours within the print tolerance: the best
        # designs sit at the edge of collapse, so feasibility must hold across them.
        stencil = torch.tensor([[0.0, 0.0], [-ta, 0.0], [ta, 0.0], [0.0, -th], [0.0, th]])
        pts = (cand[None, :, :] + stencil[:, None, :]).reshape(-1, 2)
        sp = settings.objective(net, pts[:, 0], pts[:, 1])["feasible"]
        r["feasible"] = sp.reshape(len(stencil), -1).min(0).values
        r["objective"] = _penalised(r["score"], r["feasible"], settings.min_feasible)
    return r, torch.argsort(r["objective"], descending=True)


def _printed(values: torch.Tensor, resolution: float) -> np.ndarray:
    """Designs on the print grid (mm) as exact decimals: 13.4, not float32's 13.400001."""
    return np.round(np.round(values.double().numpy() / resolution) * resolution, 9)


def _alternatives(
    cand: torch.Tensor, r: dict[str, torch.Tensor], order: torch.Tensor, top_k: int, resolution: float
) -> pd.DataFrame:
    """The top k ranked designs with what the surrogate predicts for them."""
    top = order[:top_k]
    return pd.DataFrame(
        {
            "a": _printed(cand[top, 0], resolution),
            "h": _printed(cand[top, 1], resolution),
            "quality": r["quality"][top].numpy(),
            "quality_std": r["quality_std"][top].numpy(),
            "feasible_prob": r["feasible"][top].numpy(),
            "score": r["score"][top].numpy(),
        }
    )
