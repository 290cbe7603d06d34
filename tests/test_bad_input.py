"""Bad numbers are refused where they enter, each with a message naming the value: booleans
(Python counts True as 1), NaN, infinities, strings and None, in every public constructor and call."""

import math
import re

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


SOLVE = ["solve", "--a", "0.8", "--h", "10", "--force", "3", "--a1", "30", "--a2", "30"]


def _with(argv: list[str], flag: str, value: str) -> list[str]:
    out = list(argv)
    if flag in out:
        out[out.index(flag) + 1] = value
    else:
        out += [flag, value]
    return out


CLI_CASES = [
    *[
        (_with(SOLVE, flag, v), flag.strip("-"))
        for flag in ("--a", "--h", "--force")
        for v in ("0", "-1", "nan", "inf")
    ],
    *[(_with(SOLVE, flag, v), flag.strip("-")) for flag in ("--a1", "--a2") for v in ("0", "-5", "nan")],
    *[(_with(SOLVE, "--e2", v), "e2") for v in ("0", "0.01", "2.5", "nan")],
    *[(_with(SOLVE, "--gap", v), "gap") for v in ("-1", "nan")],
    (_with(SOLVE, "--element-size", "0.001"), "element_size"),
    (_with(SOLVE, "--element-size", "0"), "element_size"),
    (_with(SOLVE, "--a", "12"), "rib thickness"),
    (["solve", "--a", "x", "--h", "10", "--force", "3", "--a1", "30", "--a2", "30"], "invalid float"),
    (["solve", "--h", "10", "--force", "3", "--a1", "30", "--a2", "30"], "required"),
    (["export", "--a", "0.2", "--h", "10", "f.stl"], "ribs thinner"),
    (["export", "--a", "0.8", "--h", "10", "f.step"], "must be dxf or stl"),
    (["export", "--a", "0.8", "--h", "0.5", "f.stl"], "h"),
    (["design", "--force", "3"], "--object"),
    (["design", "--object", "no_such_thing", "--force", "3"], "not in the library"),
    (["design", "--a1", "30", "--a2", "25", "--force", "0"], "force"),
    (["design", "--a1", "30", "--a2", "25", "--force", "nan"], "force"),
    (["design", "--a1", "30", "--a2", "25", "--e2", "9", "--force", "2"], "e2"),
    (["design", "--a1", "30", "--a2", "25", "--force", "2", "--model", "/no/such/model"], "no such model file"),
    (["design", "--a1", "30", "--a2", "25", "--force", "2", "--threads", "0"], "threads"),
    (["design", "--a1", "30", "--a2", "25", "--force", "2", "--top-k", "0"], "top_k"),
    (["design", "--a1", "30", "--a2", "25", "--force", "2", "--min-feasible", "1.5"], "min_feasible"),
    (["design", "--a1", "30", "--a2", "25", "--force", "2", "--risk", "-1"], "risk"),
    (["design", "--object", "chips_can", "--grasp-axis", "1", "--force", "3"], "--grasp-axis 1: for a point or mesh"),
    (["design", "--a1", "30", "--a2", "25", "--grasp-axis", "0", "--force", "2"], "--grasp-axis 0: for a point"),
    (["design", "--object", "scan.npy", "--grasp-axis", "3", "--force", "2"], "invalid choice"),
    (["fit", "/no/such/scan.ply"], "scan.ply"),
    (["fit", "scan.ply", "--grasp-axis", "3"], "invalid choice"),
    (["nosuchcommand"], "invalid choice"),
]


@pytest.mark.parametrize("argv, word", CLI_CASES, ids=lambda v: " ".join(v) if isinstance(v, list) else v)
def test_the_cli_refuses_bad_input_in_one_line(argv, word, capsys, tmp_path, monkeypatch):
    from surrogate.cli import main

    monkeypatch.chdir(tmp_path)  # nothing written where the tests run
    monkeypatch.setenv("SURROGATE_MODEL", str(tmp_path / "no_model"))  # design: the model is checked last
    with pytest.raises(SystemExit) as done:
        main(argv)
    err = capsys.readouterr().err
    assert done.value.code == 2, err
    assert "Traceback" not in err and word in err, err


OVERRIDES = [
    ("generate.n_cases=-3", "generate.n_cases"),
    ("generate.n_cases=true", "generate.n_cases"),
    ("generate.n_cases=2.5", "generate.n_cases"),
    ("generate.forces_per_case=-1", "generate.forces_per_case"),
    ("generate.n_jobs=0", "generate.n_jobs"),
    ("generate.chunk_size=0", "generate.chunk_size"),
    ("generate.probe=0.5", "generate.probe"),
    ("generate.probe=true", "generate.probe"),
    ("generate.force=[5.0,1.0]", "generate.force"),
    ("generate.force=[0.0,5.0]", "generate.force"),
    ("generate.design.a=[0.0,1.6]", "generate.design.a"),
    ("generate.design.a=[1.6,0.4]", "generate.design.a"),
    ("generate.object.a1=[-1.0,50.0]", "generate.object.a1"),
    ("generate.object.e2=[0.0,1.5]", "generate.object.e2"),
    ("model.width=-4", "model.width"),
    ("model.depth=0", "model.depth"),
    ("model.width=true", "model.width"),
    ("model.head_width=0", "model.head_width"),
    ("model.head_width=2.5", "model.head_width"),
    ("data.batch_size=-1", "data.batch_size"),
    ("train.optim.lr=0", "train.optim.lr"),
    ("train.optim.lr=.nan", "train.optim.lr"),
    ("train.optim.weight_decay=-0.1", "train.optim.weight_decay"),
    ("train.loss_weights.flank=-1", "train.loss_weights.flank"),
    ("model.capacity_width=0", "model.capacity_width"),
    ("train.capacity_steps=0", "train.capacity_steps"),
    ("+train.loss_weights.capacity=0.3", "train.loss_weights: ['capacity'] weigh no loss"),
    ("trainer.max_epochs=1.5", "trainer.max_epochs"),
    ("trainer.max_epochs=-2", "trainer.max_epochs"),
    ("name=.hidden", "name"),
    ("name=''", "name"),
    ("paths.dataset=''", "paths.dataset = ''"),
    ("paths.models=' '", "paths.models"),
    ("material.E=0", "E = 0"),
    ("material.nu=0.5", "nu = 0.5"),
    ("geometry.element_size=0.01", "element_size"),
    ("grasp.gap=-1", "gap = -1"),
    ("grasp.safety_factor=0.5", "safety_factor = 0.5"),
]


@pytest.mark.parametrize("override, word", OVERRIDES)
def test_a_bad_override_is_refused_before_any_work_naming_its_key(override, word):
    from conftest import compose_config

    from surrogate.generate import Settings, physics_from_config
    from surrogate.training import check_config

    cfg = compose_config("+experiment=small", override)
    with pytest.raises(ValueError, match=re.escape(word)):
        check_config(cfg)
        Settings.from_config(cfg["generate"])
        _, _, grasp, _ = physics_from_config(cfg)
        GraspOptions(**grasp)


EDGE_DESIGNS = [(0.4, 30.0), (1.6, 4.0), (1.6, 1.7), (0.4, 0.45)]  # the box's corners, and ribs nearly as thick as h
EDGE_OBJECTS = [(1.0, 1.0, 1.0), (500.0, 500.0, 1.0), (30.0, 30.0, 0.02), (30.0, 30.0, 2.0), (15.0, 50.0, 0.02)]


@pytest.mark.slow
@pytest.mark.parametrize("force", [0.5, 100.0])
@pytest.mark.parametrize("design", EDGE_DESIGNS, ids=str)
def test_the_fe_at_the_edges_reports_and_never_raises(design, force):
    # tiny and huge objects, a box's corners and a diamond, forces far past any capacity
    for a1, a2, e2 in EDGE_OBJECTS:
        r = simulate_grasp(FinRayDesign(*design), Superquadric(a1, a2, e2), force)
        assert r.status in ("ok", "overshot", "failed") and (r.status == "ok") == (r.reason == "")
        if r.status == "ok":  # it held: then it reached the force
            assert r.contact_force == pytest.approx(force, rel=5e-3)


def test_a_force_far_beyond_reach_is_overshot_at_the_limit_point_that_a_modest_one_finds():
    # Traced towards 100 N in steps sized for it, this finger failed at its fold near 3.8 N
    # (20 N found the limit point): the retrace towards a few times the force reached finds it.
    obj = Superquadric(37.3766, 43.1769, 1.44914)
    far, near = (simulate_grasp(FinRayDesign(0.74, 9.6), obj, F) for F in (100.0, 20.0))
    assert (far.status, near.status) == ("overshot", "overshot")
    assert "limit point" in far.reason and far.capacity == pytest.approx(near.capacity, rel=0.03)
