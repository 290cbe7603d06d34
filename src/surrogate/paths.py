"""Where the project's files are: paths given relative to the repository root resolve from any
working directory (a notebook's kernel starts in notebooks/, a user's shell anywhere)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["project_root", "project_path"]


def project_root() -> Path:
    """Where models/, data/ and reports/ live: the checkout that holds this package (src/surrogate,
    recognised by its pyproject.toml), or the working directory for a package installed elsewhere
    (a wheel in site-packages has no checkout around it)."""
    checkout = Path(__file__).resolve().parents[2]
    return checkout if (checkout / "pyproject.toml").exists() else Path.cwd()


def project_path(path: str | Path) -> Path:
    """`path` as given when it is absolute or exists from the working directory, else the same
    path under the project root (a missing file keeps the form it was given in, so that the
    error names what the user wrote)."""
    given = Path(path)
    if given.is_absolute() or given.exists():
        return given
    under_root = project_root() / given
    return under_root if under_root.exists() else given
