"""Winding number (paper Eq. 2 in atan2 form), grasp quality (Eq. 3) and self-intersection."""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from surrogate import grasp_quality, winding_number
from surrogate.quality import OvershotRules, overshot_reason, self_intersects, winding_number_eq2

coords = st.floats(-50, 50, allow_nan=False)
points = st.tuples(coords, coords)
polylines = st.lists(points, min_size=2, max_size=12)


def _far_from(curve: np.ndarray, p: np.ndarray, eps: float = 1e-3) -> bool:
    a, b = curve[:-1], curve[1:]
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
    return bool(np.min(np.linalg.norm(a + t[:, None] * ab - p, axis=1)) > eps)


@settings(max_examples=200, deadline=None)
@given(
    cx=coords, cy=coords, r=st.floats(0.5, 30), n=st.integers(3, 40), turns=st.integers(1, 3), phase=st.floats(0, 6.3)
)
def test_closed_loops_wind_an_integer_number_of_times(cx, cy, r, n, turns, phase):
    t = phase + np.linspace(0, 2 * np.pi * turns, n * turns + 1)
    loop = np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)])
    assert winding_number(loop, np.array([cx, cy])) == pytest.approx(turns, abs=1e-9)
    assert winding_number(loop[::-1], np.array([cx, cy])) == pytest.approx(-turns, abs=1e-9)
    outside = np.array([cx + 3 * r, cy])
    assert winding_number(loop, outside) == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(curve=polylines, p=points, angle=st.floats(-7, 7), shift=points)
def test_reversal_and_rigid_motions(curve, p, angle, shift):
    c, q = np.array(curve), np.array(p)
    assume(_far_from(c, q))
    w = winding_number(c, q)
    assert winding_number(c[::-1], q) == pytest.approx(-w, abs=1e-9)
    R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    s = np.array(shift)
    assert winding_number(c @ R.T + s, R @ q + s) == pytest.approx(w, abs=1e-9)
    # a mirror image winds the other way
    assert winding_number(c * [-1, 1], q * [-1, 1]) == pytest.approx(-w, abs=1e-9)


# Turns between consecutive vertices as seen from the point: away from collinear (|turn| >= 0.05 rad)
# and under pi/2, where Eq. 2, which returns each segment's angle modulo pi, agrees with atan2.
turns = st.one_of(st.floats(-1.5, -0.05), st.floats(0.05, 1.5))


@settings(max_examples=200, deadline=None)
@given(
    p=points,
    start=st.floats(0, 6.3),
    steps=st.lists(st.tuples(turns, st.floats(0.5, 70)), min_size=1, max_size=11),
    r0=st.floats(0.5, 70),
)
def test_atan2_form_equals_eq2_away_from_collinear_segments(p, start, steps, r0):
    """Every polyline built round the point by such turns (rather than drawn at random and filtered,
    which left too few to test)."""
    q = np.array(p)
    theta = start + np.concatenate([[0.0], np.cumsum([t for t, _ in steps])])
    radius = np.array([r0] + [r for _, r in steps])
    c = q + radius[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
    assert winding_number(c, q) == pytest.approx(winding_number_eq2(c, q), abs=1e-9)


def test_eq2_divides_by_zero_where_a_segment_is_collinear_with_the_point():
    c = np.array([[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])
    with np.errstate(divide="raise", invalid="raise"):
        with pytest.raises(FloatingPointError):
            winding_number_eq2(c, np.zeros(2))
        assert winding_number(c, np.zeros(2)) == pytest.approx(math.atan2(1, 2) / (2 * math.pi))


def test_point_on_the_curve_is_an_error():
    c = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    with pytest.raises(ValueError, match="lies on the curve"):
        winding_number(c, np.array([5.0, 0.0]))
    with pytest.raises(ValueError, match="lies on the curve"):
        winding_number(c, np.array([10.0, 10.0]))


@pytest.mark.parametrize(
    "curve, point, word",
    [
        (np.zeros((1, 2)), np.zeros(2), "curve of shape"),
        (np.zeros((3, 3)), np.zeros(2), "curve of shape"),
        (np.array([[0.0, np.nan], [1.0, 1.0]]), np.zeros(2), "NaN"),
        (np.zeros((3, 2)), np.zeros(3), "point of shape"),
    ],
)
def test_bad_input(curve, point, word):
    with pytest.raises(ValueError, match=word):
        winding_number(curve, point)


def test_straight_flank_subtends_its_angle():
    """A straight finger of length L seen from distance x at mid-height: w = 2 atan(L / 2x) / 2 pi."""
    flank = np.column_stack([np.zeros(2), [0.0, 100.0]])
    w = winding_number(flank, np.array([40.0, 50.0]))
    assert abs(w) == pytest.approx(2 * math.atan(50 / 40) / (2 * math.pi))
    assert grasp_quality(w) == pytest.approx(2 * abs(w))
    assert grasp_quality(0.3, -0.2) == pytest.approx(0.5)


def test_self_intersection_detects_a_crossing_front_flank():
    nodes = np.array([[0.0, 0.0], [0.0, 10.0], [-5.0, 5.0], [5.0, 5.0]])
    elements = np.array([[0, 1], [2, 3]])
    assert self_intersects(nodes, elements, np.array([0]))
    nodes[3] = [-1.0, 5.0]
    assert not self_intersects(nodes, elements, np.array([0]))
    # members sharing a joint do not count as crossing
    assert not self_intersects(
        np.array([[0.0, 0.0], [0.0, 10.0], [-5.0, 10.0]]), np.array([[0, 1], [1, 2]]), np.array([0])
    )


def test_overshot_rules():
    rules = OvershotRules(safety_factor=2.0)
    assert overshot_reason(4.0, 8.6, False, rules) == ""
    assert "yield" in overshot_reason(4.5, 8.6, False, rules)
    assert "crosses" in overshot_reason(1.0, 8.6, True, rules)
    with pytest.raises(ValueError, match="safety_factor"):
        OvershotRules(0.5)
