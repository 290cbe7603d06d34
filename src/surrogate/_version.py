"""The package version, from its installed metadata (pyproject.toml is the one place it is written)."""

from importlib.metadata import version

__version__ = version("surrogate")
