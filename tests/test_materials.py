import math

import pytest

from surrogate import TPU95A, Material


def test_tpu95a_datasheet_values():
    assert (TPU95A.E, TPU95A.nu, TPU95A.yield_strength, TPU95A.breaking_strength) == (26.0, 0.48, 8.6, 39.0)
    assert math.isclose(TPU95A.G, 26.0 / (2 * 1.48))


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(E=-1.0), "E"),
        (dict(E=float("nan")), "E"),
        (dict(nu=0.5), "nu"),
        (dict(yield_strength=0.0), "yield_strength"),
        (dict(breaking_strength=5.0), "breaking_strength"),
    ],
)
def test_invalid_material_names_the_value(kwargs, word):
    base = dict(name="m", E=26.0, nu=0.48, yield_strength=8.6, breaking_strength=39.0)
    with pytest.raises(ValueError, match=word):
        Material(**(base | kwargs))
