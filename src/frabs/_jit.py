"""numba settings shared by every frabs kernel.

numba's on-disk cache is keyed by each function's own source file, so a
kernel that inlines constants or functions from another module (the state
and parameter indices, the tire model) could be loaded stale after that
other module changed. frabs therefore keeps its cache in a directory keyed
by a digest of the whole package's source: any change to any module starts
a fresh cache. Set NUMBA_CACHE_DIR to override the location.

Every module that defines kernels imports this module before its first
``@numba.njit(cache=True)``.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_PACKAGE = Path(__file__).resolve().parent


def source_digest() -> str:
    """Digest of every Python source file of the package."""
    digest = hashlib.sha256()
    for path in sorted(_PACKAGE.rglob("*.py")):
        digest.update(str(path.relative_to(_PACKAGE)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def cache_dir() -> Path:
    """Where the compiled kernels of this source tree are cached."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "frabs" / "numba" / source_digest()


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(cache_dir())
