"""The wide-strip moment-curvature law: a deep member bent hard cannot curl sideways.

A plate strip of depth b and thickness t bent to curvature kappa curls anticlastically across its
depth only near its free edges once beta = b^2 kappa / t is large: the longitudinal membrane forces
of the curled fibres hold the rest flat, and the strip stiffens from E I towards E I / (1 - nu^2).
Ashwell (1950) solved the strip as a plate on the elastic foundation of those membrane forces,
D w'''' + (E t kappa^2) w = 0 across the depth, with free edges (w'' = -nu kappa, w''' = 0):

    M / (E I kappa) = (1 - nu^2 phi(mu)) / (1 - nu^2),   mu^2 = sqrt(3 (1 - nu^2)) beta / 4,
    phi = [mu S Sh + 3/4 S Ch - 3/8 sin 4mu - 3/4 C Sh + 3/8 sinh 4mu] / [mu (S + Sh)^2],

with S, C = sin, cos(2 mu) and Sh, Ch = sinh, cosh(2 mu). phi = 1 - 8 mu^4 / 45 + ... is even in
kappa (mu^4 ~ kappa^2), so the law is smooth through zero curvature; phi -> 3 / (4 mu) for a wide
strip. `benchmarks/strip.py` checks it against a 3D nonlinear continuum of the strip.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["strip_coefficient", "strip_factor", "MIN_ASPECT"]

MIN_ASPECT = 4.0  # the law is on for members at least this many thicknesses deep (b >= 4 t)

# phi(mu) = sum_k SERIES[k] mu^(4k) for small mu (sympy; the next term, at mu^28, is below 1e-14
# at mu = 0.5, where the closed form takes over with no cancellation to speak of)
_SERIES = np.array(
    [
        1.0,
        -8.0 / 45.0,
        32.0 / 945.0,
        -737024.0 / 127702575.0,
        2002432.0 / 2170943775.0,
        -303394328576.0 / 2143861251406875.0,
        3717444517888.0 / 176102888508421875.0,
    ]
)
_SMALL, _LARGE = 0.5, 15.0  # series below, closed form between, 3 / (4 mu) above (error ~ e^-30)


def strip_coefficient(depth: float, thickness: np.ndarray, nu: float) -> np.ndarray:
    """(m,) c such that mu^2 = c |kappa| (mm), the law's one parameter per member.

    c = sqrt(3 (1 - nu^2)) b^2 / (4 t); zero (law off) for members shallower than MIN_ASPECT t.
    """
    t = np.asarray(thickness, dtype=float)
    c = math.sqrt(3.0 * (1.0 - nu * nu)) * depth**2 / (4.0 * t)
    return np.where(depth >= MIN_ASPECT * t, c, 0.0)


@njit(cache=True)
def _phi(mu: float) -> tuple[float, float]:
    """Ashwell's phi(mu) and d(phi)/d(mu)."""
    if mu < _SMALL:
        m4 = mu**4
        value, slope, power = 0.0, 0.0, 1.0  # slope / (4 mu^3) accumulates k a_k mu^(4k - 4)
        for k in range(_SERIES.shape[0]):
            value += _SERIES[k] * power
            slope += (k + 1) * _SERIES[k + 1] * power if k + 1 < _SERIES.shape[0] else 0.0
            power *= m4
        return value, 4.0 * mu**3 * slope
    if mu > _LARGE:
        return 0.75 / mu, -0.75 / (mu * mu)
    # Three transcendentals, not eight: every element evaluates this at every Newton evaluation,
    # and the four-fold angles by double-angle formulas (mu >= _SMALL: no cancellation in sinh).
    s2, c2 = math.sin(2.0 * mu), math.cos(2.0 * mu)
    e = math.exp(2.0 * mu)
    sh2, ch2 = 0.5 * (e - 1.0 / e), 0.5 * (e + 1.0 / e)
    s4, c4, sh4, ch4 = 2.0 * s2 * c2, c2 * c2 - s2 * s2, 2.0 * sh2 * ch2, ch2 * ch2 + sh2 * sh2
    num = mu * s2 * sh2 + 0.75 * s2 * ch2 - 0.375 * s4 - 0.75 * c2 * sh2 + 0.375 * sh4
    dnum = 4.0 * s2 * sh2 + 2.0 * mu * (c2 * sh2 + s2 * ch2) - 1.5 * c4 + 1.5 * ch4
    ss = s2 + sh2
    den = mu * ss * ss
    dden = ss * ss + 4.0 * mu * ss * (c2 + ch2)
    return num / den, (dnum * den - num * dden) / (den * den)


@njit(cache=True)
def strip_law(kappa: float, c: float, nu: float) -> tuple[float, float]:
    """Secant and tangent factors of the law at curvature kappa (1/mm), for coefficient c (mm).

    Returns:
        (f, f_t): M = E I kappa f, and dM/d(kappa) = E I f_t, with f_t = f + (mu / 2) df/dmu.
    """
    if c <= 0.0:
        return 1.0, 1.0
    mu = math.sqrt(c * abs(kappa))
    phi, dphi = _phi(mu)
    scale = nu * nu / (1.0 - nu * nu)
    f = (1.0 - nu * nu * phi) / (1.0 - nu * nu)
    return f, f - 0.5 * mu * scale * dphi


def strip_factor(beta: np.ndarray | float, nu: float) -> tuple[np.ndarray, np.ndarray]:
    """M / (E I kappa) and its tangent (dM/dkappa) / (E I) at beta = b^2 kappa / t, vectorised.

    Args:
        beta: (k,) or scalar, >= 0: the strip's depth squared times its curvature over its thickness.
        nu: Poisson ratio, in (-1, 0.5).
    Returns:
        (f (k,), f_t (k,)).
    """
    beta = np.atleast_1d(np.asarray(beta, dtype=float))
    if not (np.all(np.isfinite(beta)) and np.all(beta >= 0)):
        raise ValueError("beta must be finite and >= 0")
    if not -1.0 < nu < 0.5:
        raise ValueError(f"nu = {nu!r}: Poisson ratio must be in (-1, 0.5)")
    c = math.sqrt(3.0 * (1.0 - nu * nu)) / 4.0
    out = np.array([strip_law(b, c, nu) for b in beta])
    return out[:, 0], out[:, 1]
