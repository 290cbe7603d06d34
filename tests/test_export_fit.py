"""From scan to printed finger: superquadric fitting, meshes, DXF and STL export."""

import math

import numpy as np
import pytest
from conftest import SMALL_MIN_FEASIBLE
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from surrogate import FingerGeometry, FinRayDesign, Superquadric
from surrogate.cli import main
from surrogate.export import export_dxf, export_stl, finger_profile
from surrogate.fitting import fit_superquadric, from_mesh, load_points

sizes = st.floats(10.0, 60.0)
exps = st.floats(0.1, 1.9)


def _contour(a1, a2, e2, angle, centre, n=300):
    R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    return Superquadric(a1, a2, e2).contour(n) @ R.T + centre


def _canonical(a1, a2):
    return sorted([a1, a2])


@settings(max_examples=25, deadline=None)
@given(a1=sizes, a2=sizes, e2=exps, angle=st.floats(0, math.pi), cx=st.floats(-30, 30), cy=st.floats(-30, 30))
def test_superellipse_recovered_within_2_percent(a1, a2, e2, angle, cx, cy):
    fit = fit_superquadric(_contour(a1, a2, e2, angle, np.array([cx, cy])))
    assert _canonical(fit.shape.a1, fit.shape.a2) == pytest.approx(_canonical(a1, a2), rel=0.02)
    assert fit.shape.e2 == pytest.approx(e2, rel=0.02)
    assert fit.centre == pytest.approx([cx, cy], abs=0.02 * max(a1, a2))


@settings(max_examples=15, deadline=None)
@given(a1=sizes, a2=sizes, e2=exps, angle=st.floats(0, math.pi), seed=st.integers(0, 10_000))
def test_superellipse_recovered_within_5_percent_with_noise_and_outliers(a1, a2, e2, angle, seed):
    # Near a1 = a2 the family is not identifiable under noise: a rounded square turned by 45 degrees
    # is nearly a diamond (e2 < 1 and e2 > 1 with the corners on the other diagonals; at e2 = 2
    # exactly), so the shape is recovered but not its parametrisation. The axes must differ by 25%.
    assume(max(a1, a2) >= 1.25 * min(a1, a2))
    rng = np.random.default_rng(seed)
    p = Superquadric(a1, a2, e2).contour(400)
    p = p + rng.normal(scale=0.01 * min(a1, a2), size=p.shape)  # 1% of the smaller half-size
    out = rng.choice(len(p), size=len(p) // 20, replace=False)
    p[out] = rng.uniform(-1.5, 1.5, size=(len(out), 2)) * [a1, a2]
    R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    fit = fit_superquadric(p @ R.T)
    assert _canonical(fit.shape.a1, fit.shape.a2) == pytest.approx(_canonical(a1, a2), rel=0.05)
    # 5%, or 0.02 (about 1% of the exponent's range) for box-like exponents near 0.1: noise of
    # the size of their corner radius rounds the corners, a bias no fit of noisy points escapes
    assert fit.shape.e2 == pytest.approx(e2, rel=0.05, abs=0.02)


def _surface(a, e1, e2, rng, n=1500):
    eta, om = rng.uniform(-math.pi / 2, math.pi / 2, n), rng.uniform(-math.pi, math.pi, n)
    f = lambda w, e: np.sign(w) * np.abs(w) ** e  # noqa: E731
    return np.column_stack(
        [
            a[0] * f(np.cos(eta), e1) * f(np.cos(om), e2),
            a[1] * f(np.cos(eta), e1) * f(np.sin(om), e2),
            a[2] * f(np.sin(eta), e1),
        ]
    )


@pytest.mark.slow
@settings(max_examples=8, deadline=None)
@given(a=st.tuples(sizes, sizes, sizes), e1=exps, e2=exps, seed=st.integers(0, 1000))
def test_superquadric_recovered_from_a_point_cloud(a, e1, e2, seed):
    rng = np.random.default_rng(seed)
    p = _surface(a, e1, e2, rng) @ Rotation.random(random_state=seed).as_matrix().T + rng.uniform(-10, 10, 3)
    fit = fit_superquadric(p)
    s = fit.shape
    assert sorted([s.a1, s.a2, s.a3]) == pytest.approx(sorted(a), rel=0.02)
    # exponents pair with axes, so check them through the shape: every point back on the surface
    local = (p - fit.centre) @ fit.rotation
    assert np.allclose(s.inside_outside(local), 1.0, atol=0.05)
    assert fit.residual < 0.01 * max(a)


def test_bad_point_files(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        load_points(tmp_path / "missing.npy")
    empty = tmp_path / "empty.xyz"
    empty.write_text("")
    with pytest.raises(ValueError, match="empty"):
        load_points(empty)
    few = tmp_path / "few.npy"
    np.save(few, np.zeros((5, 2)))
    with pytest.raises(ValueError, match="5 points; a superquadric fit needs at least 10"):
        load_points(few)
    nan = tmp_path / "nan.npy"
    np.save(nan, np.full((20, 3), np.nan))
    with pytest.raises(ValueError, match="NaN"):
        load_points(nan)
    junk = tmp_path / "junk.stl"
    junk.write_bytes(b"\x00\x01 not a mesh at all")
    with pytest.raises(ValueError, match="junk.stl"):
        load_points(junk)


def test_a_height_must_be_a_3d_direction_of_a_cloud():
    contour = Superquadric(30.0, 20.0, 1.0).contour(100)
    with pytest.raises(ValueError, match="for an \\(n, 3\\) cloud"):
        fit_superquadric(contour, height=[0.0, 0.0, 1.0])
    cloud = np.column_stack([np.repeat(contour, 3, axis=0), np.tile([-10.0, 0.0, 10.0], 100)])
    for bad in ([0.0, 0.0], [0.0, 0.0, 0.0], [0.0, np.nan, 1.0]):
        with pytest.raises(ValueError, match="height = "):
            fit_superquadric(cloud, height=bad)


def test_from_mesh_fits_a_box(tmp_path):
    import trimesh

    path = tmp_path / "box.stl"
    trimesh.creation.box(extents=(60.0, 40.0, 100.0)).export(path)
    fit = from_mesh(path, grasp_axis=2)
    assert sorted([fit.shape.a1, fit.shape.a2]) == pytest.approx([20.0, 30.0], rel=0.05)
    assert fit.shape.e2 < 0.4  # box-like in the grasp plane


@pytest.mark.parametrize(
    "design", [FinRayDesign(0.8, 10.0), FinRayDesign(1.2, 5.0), FinRayDesign(0.5, 15.5, rib_angle=0.2)]
)
def test_dxf_round_trip(tmp_path, design):
    import ezdxf
    from shapely.geometry import Polygon

    poly = finger_profile(design)
    path = export_dxf(design, tmp_path / "finger.dxf")
    doc = ezdxf.readfile(path)
    assert doc.units == ezdxf.units.MM
    rings = {"OUTLINE": [], "CELLS": []}
    for e in doc.modelspace().query("LWPOLYLINE"):
        rings[e.dxf.layer].append([(x, y) for x, y, *_ in e.get_points()])
    back = Polygon(rings["OUTLINE"][0], rings["CELLS"])
    assert back.area == pytest.approx(poly.area, rel=1e-3)
    assert np.allclose(back.bounds, poly.bounds, atol=0.01)
    g = FingerGeometry()
    assert back.bounds[1] == pytest.approx(0.0, abs=0.01) and back.bounds[3] >= g.L


def test_stl_is_watertight_with_the_right_volume(tmp_path):
    import trimesh

    design = FinRayDesign(0.8, 10.0)
    path = export_stl(design, tmp_path / "finger.stl")
    mesh = trimesh.load(path)
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(finger_profile(design).area * FingerGeometry().b, rel=1e-3)


def test_cli_export_and_fit(tmp_path, capsys):
    out = tmp_path / "f.stl"
    assert main(["export", "--a", "0.8", "--h", "10", str(out)]) == 0
    assert out.exists() and "wrote" in capsys.readouterr().out
    pts = tmp_path / "can.npy"
    np.save(pts, Superquadric(30.0, 30.0, 1.0).contour(200))
    assert main(["fit", str(pts)]) == 0
    import json

    fitted = json.loads(capsys.readouterr().out)
    assert fitted["a1"] == pytest.approx(30.0, rel=0.01) and fitted["e2"] == pytest.approx(1.0, rel=0.01)


def test_a_cloud_s_height_is_its_z_or_the_grasp_axis(tmp_path, capsys):
    """A box's cloud fits as well on any axis: its height is z, as a mesh's, unless --grasp-axis
    says otherwise, for `surrogate fit` and `surrogate design`, and for the objects predict_design
    reads. A contour file is already in the grasp plane, and refuses an axis."""
    import json

    import trimesh

    from surrogate._cli_design import _parse_query
    from surrogate.cli import build_parser
    from surrogate.queries import resolve_objects

    # Its height, 60 mm, along z; fitted on every axis, this cloud takes its 100 mm side for it.
    points = np.asarray(trimesh.creation.box(extents=(40.0, 100.0, 60.0)).sample(3000, seed=0))
    cloud, turned = tmp_path / "box.npy", tmp_path / "box_on_its_side.npy"
    np.save(cloud, points)
    np.save(turned, points[:, [2, 1, 0]])  # the height along x
    for argv in (["fit", str(cloud)], ["fit", str(turned), "--grasp-axis", "0"]):
        assert main(argv) == 0
        fitted = json.loads(capsys.readouterr().out)
        assert sorted([fitted["a1"], fitted["a2"]]) == pytest.approx([20.0, 50.0], rel=0.05)
    ((_, shape),) = resolve_objects([str(cloud)])
    assert sorted([shape.a1, shape.a2]) == pytest.approx([20.0, 50.0], rel=0.05)
    # `surrogate design` reads the turned cloud's grasp plane by --grasp-axis; by default, z's.
    for axis, halves in ((["--grasp-axis", "0"], [20.0, 50.0]), ([], [30.0, 50.0])):
        query = _parse_query(build_parser().parse_args(["design", "--object", str(turned), "--force", "2", *axis]))
        assert query.obj["name"] == "box_on_its_side"
        assert sorted([query.obj["a1"], query.obj["a2"]]) == pytest.approx(halves, rel=0.05)
    contour = tmp_path / "can.npy"
    np.save(contour, Superquadric(30.0, 30.0, 1.0).contour(200))
    with pytest.raises(SystemExit) as done:
        main(["fit", str(contour), "--grasp-axis", "2"])
    assert done.value.code == 2 and "contour points, already in the grasp plane" in capsys.readouterr().err


@pytest.mark.slow
def test_predict_design_and_the_mesh_fit_accept_scans(tmp_path, trained):
    import trimesh

    from surrogate.select import predict_design

    mesh = tmp_path / "can.stl"
    trimesh.creation.cylinder(radius=30.0, height=100.0, sections=128).export(mesh)
    sq = from_mesh(str(mesh)).shape
    assert [sq.a1, sq.a2] == pytest.approx([30.0, 30.0], rel=0.03)
    cloud = tmp_path / "can.npy"
    np.save(cloud, Superquadric(30.0, 25.0, 0.8).contour(300))
    c = predict_design(str(cloud), 2.0, model=str(trained[2] / "models"), min_feasible=SMALL_MIN_FEASIBLE)
    assert c.objects == ["can"] and 0.4 <= c.a <= 1.6


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(a=st.tuples(sizes, sizes, sizes), e1=exps, e2=exps, seed=st.integers(0, 1000))
@example(a=(54.3, 22.6, 10.0), e1=1.875, e2=0.109, seed=0)  # flat and pointed: the inside-outside residual lost it
@example(a=(10.0, 15.0, 52.0), e1=1.75, e2=0.125, seed=0)  # pinched: without its height, fitted on a wrong axis
@example(a=(10.0, 13.0, 35.0), e1=0.125, e2=1.0, seed=0)  # box-like: from the outliers' range, fitted twice its height
def test_superquadric_recovered_within_5_percent_with_noise_and_outliers(a, e1, e2, seed):
    """With its height given, as `from_points` and `from_mesh` give it. Without, a pinched shape
    (e1 near 2: most of its surface near the tips) can fit as well on another axis under noise."""
    s_a = sorted(a)
    assume(s_a[1] >= 1.25 * s_a[0] and s_a[2] >= 1.25 * s_a[1])  # distinct axes: see the 2D test
    rng = np.random.default_rng(seed)
    clean = _surface(a, e1, e2, rng)
    p = clean + rng.normal(scale=0.01 * min(a), size=clean.shape)
    out = rng.choice(len(p), size=len(p) // 20, replace=False)
    p[out] = rng.uniform(-1.5, 1.5, size=(len(out), 3)) * np.array(a)
    R = Rotation.random(random_state=seed).as_matrix()
    fit = fit_superquadric(p @ R.T, height=R[:, 2])
    s = fit.shape
    assert sorted([s.a1, s.a2, s.a3]) == pytest.approx(s_a, rel=0.05)
    local = (clean @ R.T - fit.centre) @ fit.rotation
    assert np.median(np.abs(s.inside_outside(local) ** (s.e1 / 2) - 1.0)) < 0.05
