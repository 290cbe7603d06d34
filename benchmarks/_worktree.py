"""An earlier commit of this project checked out beside it, for benchmarks that measure this code
against it on the same cores (speedup.py, recipe_regret.py)."""

from __future__ import annotations

import os
import subprocess
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GIT = ["git", "-C", str(ROOT)]


def commit_of(ref: str, repo: Path = ROOT, option: str = "--base") -> tuple[str, str]:
    """(full hash, "short-hash subject") of `ref` in `repo`; SystemExit naming it (as the value of
    `option`) when the repository has no such commit."""
    found = subprocess.run(
        ["git", "-C", str(repo), "log", "-1", "--format=%H%n%h %s", ref, "--"], capture_output=True, text=True
    )
    if found.returncode:
        raise SystemExit(f"{option} {ref}: no such commit in {repo} (a clone with the project's history has it)")
    full, subject = found.stdout.strip().split("\n", 1)
    return full, subject


@contextmanager
def checked_out(commit: str) -> Iterator[Path]:
    """A temporary git worktree at `commit` (its own src/, conf/ and benchmarks/), removed afterwards."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "base"
        subprocess.run([*GIT, "worktree", "add", "--detach", "-f", str(tree), commit], capture_output=True, check=True)
        try:
            yield tree
        finally:
            subprocess.run([*GIT, "worktree", "remove", "--force", str(tree)], capture_output=True)


def tree_env(tree: Path) -> dict[str, str]:
    """The environment a process runs `tree`'s code in: its src/ first on the path, before the
    installed package; bytecode and numba's cache written as a user's run writes them."""
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env
