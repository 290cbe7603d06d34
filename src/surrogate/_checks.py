"""One test of "a number" for every check of input: True and False are not numbers here (Python
counts them as ints, and force=True would run at 1 N), nor are NaN and infinity."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

__all__ = ["finite_number", "whole_number"]


def finite_number(value: object) -> bool:
    """A finite real number, not a bool (numpy scalars count)."""
    return isinstance(value, Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)


def whole_number(value: object) -> bool:
    """An integer, not a bool (numpy integers count)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
