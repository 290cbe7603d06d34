"""The configs and the object library are package data, found without the checkout around them."""

import tomllib
from pathlib import Path

import pytest

from surrogate.jobs import compiling_fe_kernels, compose_config, config_dir
from surrogate.objects import library_path, load_library

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "surrogate"


def test_every_config_and_the_object_library_ship_as_package_data():
    project = tomllib.loads((PACKAGE.parents[1] / "pyproject.toml").read_text())
    globs = project["tool"]["setuptools"]["package-data"]["surrogate"]
    shipped = {p for g in globs for p in PACKAGE.glob(g)}
    data = {p for folder in ("conf", "library") for p in (PACKAGE / folder).rglob("*") if p.is_file()}
    assert data and data == shipped
    assert config_dir() == PACKAGE / "conf" and library_path().is_relative_to(PACKAGE)
    assert "chips_can" in load_library()


def test_surrogate_conf_points_every_job_at_a_config_folder_of_ones_own(tmp_path, monkeypatch):
    import shutil

    mine = tmp_path / "conf"
    shutil.copytree(config_dir(), mine)
    (mine / "experiment" / "mine.yaml").write_text("# @package _global_\nname: mine\ngenerate:\n  n_cases: 7\n")
    monkeypatch.setenv("SURROGATE_CONF", str(mine))
    assert config_dir() == mine.resolve()
    cfg = compose_config("+experiment=mine")
    assert cfg["name"] == "mine" and cfg["generate"]["n_cases"] == 7


@pytest.mark.slow
def test_the_background_compile_fills_numba_s_cache_with_the_fe_kernels(tmp_path, monkeypatch):
    """What train.py starts before its imports: every kernel of a trace lands in the cache, so the
    dataset's workers load them instead of compiling them each."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    compiling = compiling_fe_kernels()
    assert compiling.wait(timeout=300) == 0
    cached = {p.name.split("-")[0] for p in tmp_path.rglob("*.nbc")}
    assert {"_contact_kernel.contact_kernel", "beam._corotational", "assembly._system"} <= cached
    assert len(cached) >= 20
