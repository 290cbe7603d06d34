"""tools/venv_install.py: uv gets the package sources pip is configured with."""

from __future__ import annotations

import importlib.util
from pathlib import Path

spec = importlib.util.spec_from_file_location("venv_install", Path(__file__).parents[1] / "tools" / "venv_install.py")
venv_install = importlib.util.module_from_spec(spec)
spec.loader.exec_module(venv_install)

CONFIG = """:env:.cert='/etc/ssl/certs/ca-certificates.crt'
:env:.find-links='/opt/wheels'
global.extra-index-url='file:///opt/pypi/simple file:///opt/pypi-more/simple'
global.find-links='/srv/old-wheels'
global.constraint='/etc/xdg/pip/constraints.txt'
install.index-url='https://mirror.example/simple'
"""


def test_pip_settings_take_a_variable_before_install_before_global():
    settings = venv_install.pip_settings(CONFIG)
    assert settings["find-links"] == "/opt/wheels"  # PIP_FIND_LINKS beats pip.conf's global
    assert settings["index-url"] == "https://mirror.example/simple"
    assert settings["extra-index-url"] == "file:///opt/pypi/simple file:///opt/pypi-more/simple"


def test_uv_gets_every_index_link_constraint_and_the_certificate():
    args, env = venv_install.uv_arguments(venv_install.pip_settings(CONFIG))
    pairs = list(zip(args[::2], args[1::2]))
    assert pairs[0] == ("--index-strategy", "unsafe-best-match")
    assert ("--index-url", "https://mirror.example/simple") in pairs
    assert [v for k, v in pairs if k == "--extra-index-url"] == [
        "file:///opt/pypi/simple",
        "file:///opt/pypi-more/simple",
    ]
    assert ("--find-links", "/opt/wheels") in pairs and ("--find-links", "/srv/old-wheels") not in pairs
    assert ("--constraint", "/etc/xdg/pip/constraints.txt") in pairs
    assert env == {"SSL_CERT_FILE": "/etc/ssl/certs/ca-certificates.crt"}


def test_an_unconfigured_pip_gives_uv_its_defaults_and_no_index_is_kept():
    assert venv_install.uv_arguments(venv_install.pip_settings("")) == (["--index-strategy", "unsafe-best-match"], {})
    args, _ = venv_install.uv_arguments(venv_install.pip_settings("global.no-index='true'"))
    assert args[-1] == "--no-index"
