"""Shared fixtures: the default can-like object and a few designs."""

from __future__ import annotations

import numpy as np
import pytest

from surrogate import FinRayDesign, Superquadric


@pytest.fixture(scope="session")
def can() -> Superquadric:
    return Superquadric(37.5, 37.5, 1.0)


@pytest.fixture(scope="session")
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def stiff_design() -> FinRayDesign:
    return FinRayDesign(1.0, 10.0)
