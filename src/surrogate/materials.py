"""Linear-elastic materials for the finger, in MPa (= N/mm^2)."""

from __future__ import annotations

from dataclasses import dataclass

from ._checks import finite_number

__all__ = ["Material", "TPU95A"]


@dataclass(frozen=True)
class Material:
    """An isotropic linear-elastic material.

    Args:
        name: a label for reports.
        E: Young's modulus, MPa.
        nu: Poisson ratio, in (-1, 0.5).
        yield_strength: MPa; the over-shot rule compares stresses with it.
        breaking_strength: MPa.
    """

    name: str
    E: float
    nu: float
    yield_strength: float
    breaking_strength: float

    def __post_init__(self) -> None:
        for key in ("E", "yield_strength", "breaking_strength"):
            value = getattr(self, key)
            if not (finite_number(value) and value > 0):
                raise ValueError(f"{key} = {value!r} MPa: must be a finite number > 0")
        if not (finite_number(self.nu) and -1.0 < self.nu < 0.5):
            raise ValueError(f"nu = {self.nu!r}: Poisson ratio must be in (-1, 0.5)")
        if self.breaking_strength < self.yield_strength:
            raise ValueError(
                f"breaking_strength = {self.breaking_strength} MPa: must be >= "
                f"yield_strength = {self.yield_strength} MPa"
            )

    @property
    def G(self) -> float:
        """Shear modulus, MPa."""
        return self.E / (2.0 * (1.0 + self.nu))


TPU95A = Material("TPU 95A", E=26.0, nu=0.48, yield_strength=8.6, breaking_strength=39.0)
