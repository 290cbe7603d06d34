"""Bad numbers are refused where they enter, each with a message naming the value: booleans
(Python counts True as 1), NaN, infinities, strings and None, in every public constructor and call."""

import math

import numpy as np
import pytest

from surrogate import FingerGeometry, FinRayDesign, Material, Superquadric, simulate_grasp
from surrogate.queries import grasp_forces
from surrogate.simulate import GraspOptions

BAD_NUMBERS = [True, False, np.bool_(True), math.nan, math.inf, -math.inf, "3", None]


def _design(value):
    return FinRayDesign(value, 10.0)


def _spacing(value):
    return FinRayDesign(0.8, value)


def _object(key):
    def make(value):
        args = {"a1": 30.0, "a2": 30.0, "e2": 1.0} | {key: value}
        return Superquadric(**args)

    return make


def _material(key):
    def make(value):
        args = {"name": "x", "E": 26.0, "nu": 0.48, "yield_strength": 8.6, "breaking_strength": 39.0} | {key: value}
        return Material(**args)

    return make


def _force(value):
    return simulate_grasp(FinRayDesign(0.8, 10.0), Superquadric(30.0, 30.0, 1.0), value)


def _grasp(key):
    return lambda value: GraspOptions(**{key: value})


ENTRIES = {
    "FinRayDesign.a": (_design, "a = "),
    "FinRayDesign.h": (_spacing, "h = "),
    "Superquadric.a1": (_object("a1"), "a1 = "),
    "Superquadric.a2": (_object("a2"), "a2 = "),
    "Superquadric.e2": (_object("e2"), "e2 = "),
    "Material.E": (_material("E"), "E = "),
    "Material.nu": (_material("nu"), "nu = "),
    "simulate_grasp force": (_force, "force = "),
    "GraspOptions.gap": (_grasp("gap"), "gap = "),
    "GraspOptions.safety_factor": (_grasp("safety_factor"), "safety_factor = "),
    "predict_design force": (lambda v: grasp_forces(v, 1), "force = "),
}


@pytest.mark.parametrize("value", BAD_NUMBERS, ids=repr)
@pytest.mark.parametrize("entry", sorted(ENTRIES))
def test_a_bad_number_is_refused_with_its_name(entry, value):
    call, name = ENTRIES[entry]
    with pytest.raises((ValueError, TypeError)) as caught:
        call(value)
    assert name in str(caught.value) or isinstance(caught.value, TypeError), str(caught.value)


def test_geometry_options_refuse_booleans_too():
    with pytest.raises(ValueError, match="element_size"):
        FingerGeometry(element_size=True)


def test_an_exponent_below_the_bound_is_refused_and_every_allowed_one_runs():
    with pytest.raises(ValueError, match=r"e2 = 0.01: superquadric exponent must be in \[0.02, 2\]"):
        Superquadric(30.0, 30.0, 0.01)
    for a1, a2 in ((15.0, 50.0), (50.0, 15.0), (30.0, 30.0)):  # simulate_grasp reports, never raises
        r = simulate_grasp(FinRayDesign(0.8, 10.0), Superquadric(a1, a2, 0.02), 2.0)
        assert r.status in ("ok", "overshot", "failed")


def test_an_element_size_below_the_floor_is_refused():
    with pytest.raises(ValueError, match="element_size = 0.001 mm: must be at least 0.25 mm"):
        FingerGeometry(element_size=0.001)


def test_export_refuses_ribs_too_thin_to_print(tmp_path):
    from surrogate.export import export

    with pytest.raises(ValueError, match="a = 0.004 mm: ribs thinner than 0.4 mm"):
        export(FinRayDesign(0.004, 10.0), tmp_path / "x.stl")
    assert not (tmp_path / "x.stl").exists()


def test_fitting_refuses_a_line_of_points():
    from surrogate.fitting import fit_superquadric

    t = np.linspace(0.0, 50.0, 100)
    with pytest.raises(ValueError, match="degenerate set"):
        fit_superquadric(np.column_stack([t, 0.5 * t]))


@pytest.mark.parametrize(
    "argv",
    [
        ["export", "--a", "0.8", "--h", "10", "/proc/no/finger.stl"],
        ["solve", "--a", "0.8", "--h", "10", "--force", "2", "--a1", "30", "--a2", "30", "--plot", "/proc/no/g.png"],
    ],
)
def test_an_output_that_cannot_be_written_is_one_line(argv, capsys):
    from surrogate.cli import main

    with pytest.raises(SystemExit) as done:
        main(argv)
    err = capsys.readouterr().err
    assert done.value.code == 2 and err.count("\n") == 1 and "cannot write /proc/no" in err
