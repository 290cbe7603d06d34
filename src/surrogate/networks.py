"""The plain networks of the surrogate: the MLP heads, one ensemble member, and K like heads run as one stack.

Inputs are the normalised (B, 6) of INPUTS; the ensemble, its scalers and units are surrogate.model's.
"""

from __future__ import annotations

import math

import torch
from torch import nn

__all__ = [
    "INPUTS",
    "SCALARS",
    "CAPACITY_INPUTS",
    "CAPACITY_COLUMNS",
    "FlankMLP",
    "FlankField",
    "Member",
    "linear_layers",
    "stack_layers",
    "run_stacked",
    "fuse_search_layers",
    "HeadStacks",
]

INPUTS = ("a", "h", "F", "a1", "a2", "e2")
SCALARS = ("quality", "overshot_logit", "max_stress", "contact_force")  # the quality head, in order
CAPACITY_INPUTS = ("a", "h", "a1", "a2", "e2")  # the design and the object: not the target force
CAPACITY_COLUMNS = [INPUTS.index(k) for k in CAPACITY_INPUTS]


def _mlp(n_in: int, width: int, depth: int, n_out: int) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(depth):
        layers += [nn.Linear(n_in if i == 0 else width, width), nn.SiLU()]
    layers.append(nn.Linear(width, n_out))
    return nn.Sequential(*layers)


def linear_layers(heads: list[nn.Module]) -> list[list[nn.Linear]]:
    """The Linear layers of each of K like MLP heads (a FlankMLP's inner MLP for it), in order."""
    heads = [h.net if isinstance(h, FlankMLP) else h for h in heads]
    return [[mod for mod in h if isinstance(mod, nn.Linear)] for h in heads]


def stack_layers(linears: list[list[nn.Linear]]) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """K heads' layers (`linear_layers`) as one stack for `run_stacked`: per layer the weights
    (K, n_in, n_out) and biases (K, 1, n_out), detached copies."""
    return [
        (
            torch.stack([ls[i].weight.detach().T for ls in linears]),
            torch.stack([ls[i].bias.detach()[None, :] for ls in linears]),
        )
        for i in range(len(linears[0]))
    ]


def run_stacked(layers: list[tuple[torch.Tensor, torch.Tensor]], h: torch.Tensor) -> torch.Tensor:
    """A stack of MLPs with their weights stacked, (M, n_in, n_out) and biases (M, 1, n_out) per
    layer, on inputs h (M, B, n_in): one batched matmul per layer, SiLU between."""
    for i, (w, b) in enumerate(layers):
        h = torch.baddbmm(b, h, w)
        if i < len(layers) - 1:
            h = nn.functional.silu(h)
    return h


class FlankMLP(nn.Module):
    """All flank stations at once: (B, 6) normalised inputs -> (B, n_stations, 2)."""

    def __init__(self, width: int, depth: int, n_stations: int) -> None:
        super().__init__()
        self.n_stations = n_stations
        self.net = _mlp(len(INPUTS), width, depth, 2 * n_stations)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x).view(-1, self.n_stations, 2)


class FlankField(nn.Module):
    """A coordinate network g(inputs, s) -> flank displacement at arc length s in [0, 1].

    s enters through Fourier features sin/cos(2^k pi s), k < n_frequencies, so the field resolves
    the flank's bends; it is evaluated at the n_stations stations of the dataset.
    """

    def __init__(self, width: int, depth: int, n_stations: int, n_frequencies: int) -> None:
        super().__init__()
        s = torch.linspace(0.0, 1.0, n_stations)
        k = 2.0 ** torch.arange(n_frequencies) * math.pi
        features = torch.cat([s[:, None], torch.sin(s[:, None] * k), torch.cos(s[:, None] * k)], dim=1)
        self.register_buffer("features", features)  # (n_stations, 1 + 2 n_frequencies)
        self.net = _mlp(len(INPUTS) + features.shape[1], width, depth, 2)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        B, S = x.shape[0], self.features.shape[0]
        z = torch.cat([x[:, None, :].expand(B, S, x.shape[1]), self.features[None].expand(B, S, -1)], dim=2)
        return self.net(z)


class Member(nn.Module):
    """One ensemble member: a deformation head, a quality head and a capacity head.

    width is the deformation head's; head_width (width when None) the quality head's, and
    capacity_width (head_width when None) the capacity head's."""

    def __init__(
        self,
        kind: str,
        width: int,
        depth: int,
        n_stations: int,
        n_frequencies: int,
        head_width: int | None = None,
        capacity_width: int | None = None,
    ) -> None:
        super().__init__()
        if kind == "mlp":
            self.flank = FlankMLP(width, depth, n_stations)
        elif kind == "neural_field":
            self.flank = FlankField(width, depth, n_stations, n_frequencies)
        else:
            raise ValueError(f"model.kind = {kind!r}: must be mlp or neural_field")
        head_width = width if head_width is None else head_width
        capacity_width = head_width if capacity_width is None else capacity_width
        self.scalars = _mlp(len(INPUTS), head_width, depth, len(SCALARS))
        self.capacity = _mlp(len(CAPACITY_INPUTS), capacity_width, depth, 2)  # mean and raw spread of the log

    def forward(
        self, x: torch.Tensor, with_capacity: bool = True
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        capacity = self.capacity(x[:, CAPACITY_COLUMNS]) if with_capacity else None
        return self.flank(x), self.scalars(x), capacity


def fuse_search_layers(
    quality: list[tuple[torch.Tensor, torch.Tensor]], capacity: list[tuple[torch.Tensor, torch.Tensor]]
) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """The stacked quality heads (K members, `stack_layers`) and capacity heads as one stack of 2K
    for `run_stacked` on all inputs: the capacity head's first layer gets a zero row for F, its
    last zero columns up to the quality head's outputs (len(SCALARS)), and the narrower of the two
    gets zero hidden units up to the wider's width (SiLU(0) = 0: they add exact zeros)."""
    (w0, b0), (wn, bn) = capacity[0], capacity[-1]
    full = w0.new_zeros(w0.shape[0], len(INPUTS), w0.shape[2])  # all inputs; F with weight 0
    full[:, CAPACITY_COLUMNS] = w0
    w0 = full
    pad = len(SCALARS) - wn.shape[2]
    wn = torch.cat([wn, wn.new_zeros(wn.shape[0], wn.shape[1], pad)], dim=2)
    bn = torch.cat([bn, bn.new_zeros(bn.shape[0], 1, pad)], dim=2)
    capacity = [(w0, b0), *capacity[1:-1], (wn, bn)]
    hidden = max(quality[0][0].shape[2], capacity[0][0].shape[2])
    quality, capacity = _widened(quality, hidden), _widened(capacity, hidden)
    return [(torch.cat([wq, wc]), torch.cat([bq, bc])) for (wq, bq), (wc, bc) in zip(quality, capacity)]


def _widened(layers: list[tuple[torch.Tensor, torch.Tensor]], hidden: int) -> list[tuple[torch.Tensor, torch.Tensor]]:
    """A stack of MLPs (`stack_layers`) with zero hidden units added up to `hidden`: the same outputs."""
    out = []
    for i, (w, b) in enumerate(layers):
        rows = w.shape[1] if i == 0 else hidden  # the inputs stay; hidden units in
        cols = w.shape[2] if i == len(layers) - 1 else hidden  # the outputs stay; hidden units out
        wide, bias = w.new_zeros(w.shape[0], rows, cols), b.new_zeros(b.shape[0], 1, cols)
        wide[:, : w.shape[1], : w.shape[2]] = w
        bias[:, :, : b.shape[2]] = b
        out.append((wide, bias))
    return out


class HeadStacks:
    """The heads of an ensemble's members stacked for `run_stacked` (what eval mode runs), each
    made on first use: a head by name, and the quality and capacity heads fused for a design
    search, per dtype. Stale once the weights change: the Surrogate drops it on train() and load."""

    def __init__(self, members: nn.ModuleList) -> None:
        self.members = members
        self._cache: dict[str, list[tuple[torch.Tensor, torch.Tensor]]] = {}

    def head(self, name: str) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """The layers of head `name` ("flank", "scalars" or "capacity") of all K members (`stack_layers`)."""
        if name not in self._cache:
            self._cache[name] = stack_layers(linear_layers([getattr(m, name) for m in self.members]))
        return self._cache[name]

    def search(self, dtype: torch.dtype = torch.float32) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """The quality and capacity heads as one stack of 2K (`fuse_search_layers`), in dtype."""
        if "search" not in self._cache:
            self._cache["search"] = fuse_search_layers(self.head("scalars"), self.head("capacity"))
        key = f"search/{dtype}"
        if key not in self._cache:
            self._cache[key] = [(w.to(dtype), b.to(dtype)) for w, b in self._cache["search"]]
        return self._cache[key]
