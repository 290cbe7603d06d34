"""numba's cached kernels are dropped when any kernel source changes, a callee's in another file too."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from surrogate._kernel_cache import STAMP, drop_stale_kernels, kernel_sources_digest

INIT = (
    "from pathlib import Path\n"
    "from surrogate._kernel_cache import drop_stale_kernels\n"
    "drop_stale_kernels(Path(__file__).parent)\n"
)
CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef f():\n    return {}\n"
CALLER = "from numba import njit\n\nfrom .callee import f\n\n\n@njit(cache=True)\ndef g():\n    return f()\n"


def _package(root: Path) -> Path:
    package = root / "kernels"
    package.mkdir()
    (package / "__init__.py").write_text(INIT)
    (package / "callee.py").write_text(CALLEE.format(1))
    (package / "caller.py").write_text(CALLER)
    (package / "plain.py").write_text("X = 1\n")
    return package


def _call(root: Path) -> str:
    """What the caller kernel returns, in a fresh process (its cache loaded where one is kept)."""
    code = "from kernels.caller import g; print(g())"
    done = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True, check=True)
    return done.stdout.strip()


def test_an_edited_callee_in_another_file_is_compiled_again(tmp_path):
    package = _package(tmp_path)
    assert _call(tmp_path) == "1"
    assert list((package / "__pycache__").glob("caller.g-*.nbc")), "numba should have cached the caller"
    (package / "callee.py").write_text(CALLEE.format(2))  # numba's own index of caller.py sees no change
    assert _call(tmp_path) == "2"


def test_caches_of_unchanged_kernel_sources_are_kept(tmp_path):
    package = _package(tmp_path)
    assert drop_stale_kernels(package)  # no stamp yet: whatever is cached is of unknown sources
    assert (package / STAMP).read_text() == kernel_sources_digest(package)
    compiled = package / "__pycache__" / "caller.g-7.py311.nbi"
    compiled.write_bytes(b"index")
    assert not drop_stale_kernels(package)
    (package / "plain.py").write_text("X = 2\n")  # imports no numba: not a kernel source
    assert not drop_stale_kernels(package) and compiled.exists()
    (package / "callee.py").write_text(CALLEE.format(3))
    assert drop_stale_kernels(package) and not compiled.exists()
