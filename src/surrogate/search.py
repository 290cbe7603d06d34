"""The design search: a batched grid screen, local screens about its best down to the print
resolution, and the printable designs around them ranked under a print tolerance; and the
DesignChoice it makes of them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch

from .answers import DesignChoice, NoFeasibleDesign
from .model import Surrogate
from .objective import _penalised, _screening_dtype, _Settings, design_inputs

REFINE_STARTS = 3  # grid points the refinement climbs from
REFINE_POINTS = 5  # designs per axis of each local screen (odd: the centre is one of them)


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
            why = (
                f"no design in the box reaches {held} >= {s.min_feasible:g} (the best: {best:.3f}; "
                "a lower min_feasible accepts more risk of a collapse)"
            )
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
    """Screen a grid x grid design grid, refine the best REFINE_STARTS by local screens (`_refined`),
    rank the printable designs around them (and the best grid points) under the print tolerance."""
    ga, gh, res = _screen(net, space, settings, grid)
    top_capacity = int(torch.argmax(res["capacity"]))
    capable = tuple(float(v) for v in _printed(torch.stack([ga[top_capacity], gh[top_capacity]]), resolution))
    starts = torch.topk(res["objective"], k=min(REFINE_STARTS, len(ga))).indices
    cell = ((space["a"][1] - space["a"][0]) / (grid - 1), (space["h"][1] - space["h"][0]) / (grid - 1))
    refined = _refined(net, space, settings, (ga[starts], gh[starts]), cell, refine_steps, resolution, tolerance)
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
    net: Surrogate,
    space: dict,
    settings: _Settings,
    start: tuple[torch.Tensor, torch.Tensor],
    cell: tuple[float, float],
    steps: int,
    resolution: float,
    tolerance: tuple[float, float],
) -> tuple[torch.Tensor, torch.Tensor]:
    """Designs a, h (n,) mm climbed from start (n,) mm by `steps` local screens: each ranks the
    REFINE_POINTS x REFINE_POINTS designs spanning +- one spacing about each design under the
    print tolerance and moves it to the best (itself included, so the objective never falls), then
    halves the spacing, from one cell (da, dh) mm of the grid down to the print resolution.

    A screen rather than gradient steps: the objective is a plateau cut by the steep penalty at the
    feasibility edge, where the best designs sit, and gradient steps with a fixed rate overshot
    into it and came back worse than the grid point they started from."""
    (a_lo, a_hi), (h_lo, h_hi) = space["a"], space["h"]
    a, h = start
    offsets = torch.linspace(-1.0, 1.0, REFINE_POINTS)
    oa, oh = (t.reshape(-1) for t in torch.meshgrid(offsets, offsets, indexing="ij"))
    da, dh = cell
    with torch.no_grad():
        for _ in range(steps):
            if max(da, dh) < resolution / 2:
                break
            pa = torch.clamp(a[:, None] + da * oa, a_lo, a_hi)  # (n, REFINE_POINTS**2)
            ph = torch.clamp(h[:, None] + dh * oh, h_lo, h_hi)
            value = _held(net, settings, pa.reshape(-1), ph.reshape(-1), tolerance)["objective"].reshape(pa.shape)
            pick = value.argmax(1)
            rows = torch.arange(len(a))
            a, h = pa[rows, pick], ph[rows, pick]
            da, dh = da / 2, dh / 2
    return a, h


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


def _held(
    net: Surrogate, settings: _Settings, a: torch.Tensor, h: torch.Tensor, tolerance: tuple[float, float]
) -> dict[str, torch.Tensor]:
    """`_objective` at designs a, h (n,) mm, with feasibility held across the print tolerance (da,
    dh) mm: a printed finger is only as good as its neighbours within it, since the best designs
    sit at the edge of collapse."""
    r = settings.objective(net, a, h)
    ta, th = tolerance
    if ta > 0 or th > 0:
        stencil = torch.tensor([[-ta, 0.0], [ta, 0.0], [0.0, -th], [0.0, th]])
        pts = torch.stack([a, h], 1)[None, :, :] + stencil[:, None, :]
        around = settings.objective(net, pts[..., 0].reshape(-1), pts[..., 1].reshape(-1))["feasible"]
        r["feasible"] = torch.minimum(r["feasible"], around.reshape(len(stencil), -1).min(0).values)
        r["objective"] = _penalised(r["score"], r["feasible"], settings.min_feasible)
    return r


def _rank(
    net: Surrogate,
    cand: torch.Tensor,
    contenders: dict[str, torch.Tensor],
    tolerance: tuple[float, float],
    settings: _Settings,
) -> tuple[dict[str, torch.Tensor], torch.Tensor]:
    """The contenders' objective (and feasibility) under a print tolerance (da, dh) mm, and their
    order, best first: those that meet min_feasible by their objective, then the rest.
    cand (n, 2) mm; contenders: `_objective` at cand, left unchanged.

    Not by the objective alone: its penalty is steep but finite, and a design a hair under
    min_feasible (P = 0.8999970) could outrank a feasible one of less score, and the query was
    refused as if no design met it (seen on a pareto benchmark query)."""
    r = dict(contenders)
    if tolerance[0] > 0 or tolerance[1] > 0:
        held = _held(net, settings, cand[:, 0], cand[:, 1], tolerance)
        r["feasible"], r["objective"] = held["feasible"], held["objective"]
    by_objective = torch.argsort(r["objective"], descending=True, stable=True)
    short = (r["feasible"][by_objective] < settings.min_feasible).to(torch.int8)
    return r, by_objective[torch.argsort(short, stable=True)]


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
