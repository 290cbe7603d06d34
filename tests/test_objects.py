"""Superquadric validation and the exact signed distance to its grasp-plane contour."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surrogate import Superquadric


@pytest.mark.parametrize(
    "args, word",
    [
        ((0.0, 10.0, 1.0), "a1"),
        ((10.0, -1.0, 1.0), "a2"),
        ((float("nan"), 10.0, 1.0), "a1"),
        ((10.0, 10.0, 0.0), "e2"),
        ((10.0, 10.0, 2.5), "e2"),
        ((10.0, 10.0, float("nan")), "e2"),
    ],
)
def test_invalid_superquadric(args, word):
    with pytest.raises(ValueError, match=word):
        Superquadric(*args)


def test_invalid_e1_and_a3():
    with pytest.raises(ValueError, match="e1"):
        Superquadric(10, 10, 1.0, e1=0.0)
    with pytest.raises(ValueError, match="a3"):
        Superquadric(10, 10, 1.0, a3=-2.0)


def test_inside_outside_matches_eq1_in_3d():
    sq = Superquadric(20.0, 10.0, 0.5, e1=0.8, a3=30.0)
    p = np.array([[20.0, 0.0, 0.0], [0.0, 10.0, 0.0], [0.0, 0.0, 30.0], [0.0, 0.0, 0.0]])
    assert np.allclose(sq.inside_outside(p), [1.0, 1.0, 1.0, 0.0])
    with pytest.raises(ValueError, match="a3"):
        Superquadric(20.0, 10.0, 0.5).inside_outside(p)


def test_contour_lies_on_the_surface_and_area_is_exact():
    for e2 in (0.1, 0.5, 1.0, 1.5, 2.0):
        sq = Superquadric(30.0, 18.0, e2)
        c = sq.contour(2000)
        assert np.allclose(sq.inside_outside(c), 1.0, atol=1e-9)
        polygon = 0.5 * abs(np.sum(c[:, 0] * np.roll(c[:, 1], -1) - np.roll(c[:, 0], -1) * c[:, 1]))
        assert polygon == pytest.approx(sq.area, rel=2e-3)
    assert Superquadric(10, 10, 1.0).area == pytest.approx(math.pi * 100)
    assert Superquadric(10, 10, 2.0).area == pytest.approx(200.0)


def test_distance_to_a_circle_is_analytic(rng):
    sq = Superquadric(25.0, 25.0, 1.0)
    p = rng.uniform(-60, 60, size=(500, 2))
    d = sq.signed_distance(p)
    r = np.linalg.norm(p, axis=1)
    assert np.allclose(d.distance, r - 25.0, atol=1e-9)
    assert np.allclose(d.normal, p / r[:, None], atol=1e-9)
    assert np.allclose(d.curvature, 1 / 25.0, rtol=1e-6)


def test_distance_to_an_ellipse_matches_brute_force(rng):
    sq = Superquadric(40.0, 15.0, 1.0)
    t = np.linspace(0, 2 * np.pi, 2_000_001)
    dense = np.column_stack([40.0 * np.cos(t), 15.0 * np.sin(t)])
    p = rng.uniform(-70, 70, size=(40, 2))
    brute = np.array([np.min(np.linalg.norm(dense - q, axis=1)) for q in p])
    assert np.allclose(np.abs(sq.signed_distance(p).distance), brute, atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(
    a1=st.floats(5, 60),
    a2=st.floats(5, 60),
    e2=st.floats(0.1, 2.0),
    u=st.floats(-2.0, 2.0),
    v=st.floats(-2.0, 2.0),
)
def test_closest_point_is_exact(a1, a2, e2, u, v):
    """On the contour, and the offset is along the normal: the conditions of a closest point."""
    sq = Superquadric(a1, a2, e2)
    p = np.array([[u * a1, v * a2]])
    d = sq.signed_distance(p)
    c = d.closest[0]
    assert sq.inside_outside(c[None])[0] == pytest.approx(1.0, abs=1e-8)
    assert abs(d.distance[0]) == pytest.approx(np.linalg.norm(p[0] - c), abs=1e-9)
    if abs(d.distance[0]) > 1e-12:  # on the contour the distance is 0 and has no side
        assert np.sign(d.distance[0]) == (1.0 if sq.inside_outside(p)[0] >= 1 else -1.0)
    # No contour point is closer (checked against a dense polyline, within its sagitta).
    dense = sq.contour(20000)
    assert abs(d.distance[0]) <= np.min(np.linalg.norm(dense - p[0], axis=1)) + 1e-6 * max(a1, a2)


def test_warm_start_gives_the_same_answer(rng):
    sq = Superquadric(30.0, 20.0, 0.4)
    p = rng.uniform(-45, 45, size=(200, 2))
    cold = sq.signed_distance(p)
    warm = sq.signed_distance(p + 0.01, start=cold)
    again = sq.signed_distance(p + 0.01)
    assert np.allclose(warm.distance, again.distance, atol=1e-9)


@pytest.mark.parametrize("e2", [0.4, 1.0, 1.7])
def test_the_jet_spares_a_warm_start_evaluation_and_changes_no_bit(rng, e2):
    """The jet an answer carries is the contour's at its angles, to the bit, and a warm start that
    reads it (instead of evaluating the contour there again) gives the very same answer."""
    from surrogate._superellipse import polar_points

    sq = Superquadric(30.0, 20.0, e2)
    p = rng.uniform(-45, 45, size=(200, 2))
    cold = sq.signed_distance(p)
    c, dc, ddc = polar_points(cold.phi, sq.a1, sq.a2, 2.0 / e2)
    assert np.array_equal(cold.jet, np.column_stack([c, dc, ddc]))
    moved = p + rng.normal(scale=0.01, size=p.shape)
    warm = sq.signed_distance(moved, start=cold)
    unknown = replace(cold, jet=np.full_like(cold.jet, np.nan))  # the first evaluation made again
    again = sq.signed_distance(moved, start=unknown)
    for field in ("distance", "closest", "normal", "curvature", "phi", "jet"):
        assert np.array_equal(getattr(warm, field), getattr(again, field)), field


@pytest.mark.parametrize("bad", [np.zeros((3, 3)), np.zeros(5), np.array([[np.nan, 0.0]])])
def test_bad_points_raise(bad):
    with pytest.raises(ValueError, match="points"):
        Superquadric(10, 10, 1.0).signed_distance(bad)


def test_the_library_holds_the_issue_objects_with_sources_and_aliases():
    from surrogate.objects import load_aliases, load_library

    library, aliases = load_library(), load_aliases()
    assert len(library) >= 12
    for name in (
        "chips_can",
        "tomato_soup_can",
        "master_chef_can",
        "tuna_fish_can",
        "mustard_bottle",
        "bleach_cleanser",
        "sugar_box",
        "cracker_box",
        "gelatin_box",
        "pudding_box",
        "potted_meat_can",
        "toothpaste_box",
        "juice_bottle",
    ):
        assert name in library
    assert aliases["pringles"] == "chips_can" and aliases["tuna_can"] == "tuna_fish_can"
    assert set(aliases.values()) <= set(library) and not set(aliases) & set(library)


def test_objects_are_found_by_name_or_alias_ignoring_case_spaces_and_hyphens(tmp_path):
    from surrogate.objects import find_object, load_library

    chips = load_library()["chips_can"]
    for name in ("chips_can", "Pringles", "pringles-can", "Chips Can", " CHIPS_CAN "):
        found, shape = find_object(name)
        assert found == "chips_can" and (shape.a1, shape.a2, shape.e2) == (chips.a1, chips.a2, chips.e2)
    with pytest.raises(ValueError, match=r"'pringels' is not in the library \(did you mean 'pringles'"):
        find_object("pringels")
    with pytest.raises(ValueError, match="not in the library; known: .*chips_can.*also: .*pringles = chips_can"):
        find_object("zzz")
    own = tmp_path / "mine.csv"
    own.write_text("name,a1,a2,e2\nmug,40,40,1.0\n")  # the aliases column is optional
    assert find_object("Mug", str(own))[0] == "mug"
    with pytest.raises(ValueError, match="no such object library"):
        find_object("mug", str(tmp_path / "missing.csv"))


@pytest.mark.parametrize("e2", [0.3, 1.0, 1.5, 1.8, 2.0])
def test_the_distance_takes_the_side_of_the_implicit_function(e2):
    """Inside is negative, outside positive, pointed axis points (e2 > 1) included: the point
    (2 a1, a2) is closest to the diamond's corner, which once read as inside."""
    sq = Superquadric(5.0, 5.0, e2) if e2 == 2.0 else Superquadric(20.0, 35.0, e2)
    u, v = np.meshgrid(np.linspace(-2.0, 2.0, 41), np.linspace(-2.0, 2.0, 41))
    p = np.column_stack([u.ravel() * sq.a1, v.ravel() * sq.a2])
    d = sq.signed_distance(p).distance
    side = np.where(sq.inside_outside(p) >= 1.0, 1.0, -1.0)
    clear = np.abs(d) > 1e-9 * max(sq.a1, sq.a2)
    assert np.array_equal(np.sign(d[clear]), side[clear])
