"""Install the project into its virtual environment: with uv where it can, with pip otherwise.

    python tools/venv_install.py VENV_PYTHON REQUIREMENT...   (what `make env` runs)

pip unpacks the 180 wheels of this project's environment one after another: 110 s on 2 cores, a
sixth of a new user's first `make train`. uv installs the same packages in a few seconds (not
compiled: see `install`). uv does not read pip's configuration, so what pip is configured with
(pip.conf and the PIP_* variables: the index, the extra indexes, find-links, constraints, the
certificate) is handed to it, and it picks versions as pip does, the best match over all the
indexes. Where uv cannot be installed, or fails, pip installs the project as before. Only the
standard library: it runs before anything else is there.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

# pip option -> uv option, for the options that point uv at packages (all may take several values)
_OPTIONS = {
    "index-url": "--index-url",
    "extra-index-url": "--extra-index-url",
    "find-links": "--find-links",
    "constraint": "--constraint",
}
# pip reads a variable before the user's and the machine's files, and `install` before `global`
_SECTIONS = (":env:", "install", "global")


def pip_settings(config_list: str) -> dict[str, str]:
    """pip's effective value of each option, from what `pip config list` prints: lines such as
    global.find-links='/opt/wheels' or :env:.cert='/etc/ssl/certs/ca.crt'."""
    found: dict[tuple[str, str], str] = {}
    for line in config_list.splitlines():
        key, sep, value = line.partition("=")
        section, dot, option = key.strip().rpartition(".")
        if sep and dot:
            found[(section, option)] = value.strip().strip("'\"")
    rank = {section: i for i, section in enumerate(_SECTIONS)}  # other sections (user files): last
    ordered = sorted(found, key=lambda key: rank.get(key[0], len(_SECTIONS)), reverse=True)
    return {option: found[section, option] for section, option in ordered}  # the first section's value wins


def uv_arguments(settings: dict[str, str]) -> tuple[list[str], dict[str, str]]:
    """The options and environment variables that give uv pip's settings (`pip_settings`)."""
    args = ["--index-strategy", "unsafe-best-match"]  # pip's choice: the best version over all indexes
    for option, flag in _OPTIONS.items():
        for value in settings.get(option, "").split():
            args += [flag, value]
    if settings.get("no-index", "").lower() in ("1", "true", "yes", "on"):
        args.append("--no-index")
    env = {"SSL_CERT_FILE": settings["cert"]} if settings.get("cert") else {}
    return args, env


def _pip(python: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([python, "-m", "pip", *args], capture_output=True, text=True)


def install(python: str, requirements: list[str]) -> int:
    """Install `requirements` into the environment of `python`: uv first, pip if that fails."""
    if _pip(python, "install", "--quiet", "uv").returncode == 0:
        uv = Path(python).with_name("uv")
        args, env = uv_arguments(pip_settings(_pip(python, "config", "list").stdout))
        # Not compiled here: the Makefile lets Python write the bytecode of what it imports, once
        # (unexport PYTHONDONTWRITEBYTECODE). The job imports 4553 of the environment's 20384
        # modules; compiling all of them took 65 s of this install, against 5.5 s without.
        command = [str(uv), "pip", "install", "--quiet", "--python", python, *args, *requirements]
        if subprocess.run(command, env=os.environ | env).returncode == 0:
            return 0
        print("uv could not install the environment; pip installs it instead (a minute or two)", file=sys.stderr)
    else:
        print("uv could not be installed; pip installs the environment instead (a minute or two)", file=sys.stderr)
    return subprocess.run([python, "-m", "pip", "install", "--quiet", *requirements]).returncode


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit("usage: python tools/venv_install.py VENV_PYTHON REQUIREMENT...")
    sys.exit(install(sys.argv[1], sys.argv[2:]))
