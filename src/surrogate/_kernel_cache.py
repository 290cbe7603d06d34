"""numba's cache of the package's compiled kernels, dropped whole when any kernel's source changes.

numba keys a cached kernel on its own file's time stamp and size only: a kernel that calls one in
another file keeps the machine code it was compiled with after that file changes (numba pull
request 8396, "Extend cache invalidation to include changes in other files", is not merged). Here
the contact kernel calls `_hermite`'s loads and `_superellipse`'s closest points, and the beam's
element state calls `fe.strip`'s law: an edit of the strip law, or a `git pull` that brings one,
would leave the element state on the old law, silently. So the package's root runs
`drop_stale_kernels` on import: one hash over the sources of every module that imports numba,
compared with the one kept beside their caches; on a change every cached kernel of the package is
removed, and numba compiles each again on its first call (15 s in all, `simulate.compile_kernels`).
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

__all__ = ["drop_stale_kernels", "kernel_sources_digest", "STAMP"]

STAMP = Path("__pycache__") / "numba_sources.sha256"  # relative to the package folder
_IMPORTS_NUMBA = re.compile(rb"^\s*(from|import) numba\b", re.MULTILINE)


def kernel_sources_digest(package: Path) -> str:
    """sha256 (hex) over the path and text of every module under `package` that imports numba."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        text = path.read_bytes()
        if _IMPORTS_NUMBA.search(text):
            digest.update(path.relative_to(package).as_posix().encode() + b"\0" + text + b"\0")
    return digest.hexdigest()


def drop_stale_kernels(package: Path) -> bool:
    """Remove numba's cached kernels (*.nbi index, *.nbc code) under `package` when its kernel sources differ
    from those they were compiled from; True when it removed them.

    The caches are numba's default ones, in the __pycache__ folders beside the sources. Where the
    package cannot be written (an installed, read-only copy) nothing is done: such a copy is
    not edited in place, and a reinstall renews every file's time stamp, which numba sees.
    A process that has already loaded a kernel keeps it; numba itself recompiles a kernel whose
    cache file went missing (its index may name a file another process removed).
    """
    stamp = package / STAMP
    digest = kernel_sources_digest(package)
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass  # no stamp yet: caches of unknown sources
    try:
        for cache in package.rglob("__pycache__"):
            for compiled in (*cache.glob("*.nbi"), *cache.glob("*.nbc")):
                compiled.unlink(missing_ok=True)
        stamp.parent.mkdir(exist_ok=True)
        partial = stamp.with_name(f"{stamp.name}.{os.getpid()}")
        partial.write_text(digest)
        os.replace(partial, stamp)  # whole or not at all, where processes start together
    except OSError:
        return False
    return True
