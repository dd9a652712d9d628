"""numba's ``njit`` when numba is installed, else a no-op decorator.

numba is a dependency; the fallback keeps every compiled kernel of the
package importable (as plain Python, slower, same values) where numba
cannot be installed. ``HAVE_NUMBA`` says which one is in use.

*Cache.* numba's on-disk cache (``cache=True``) is invalidated only when
the file that defines a kernel changes, not when a kernel it calls from
another file does (A*'s ``bounds_xy`` inlines the moment kernel of
``lower_bounds``): an edited bound would silently keep its old compiled
copy inside A*. So, unless ``NUMBA_CACHE_DIR`` is set already, the cache
lives in a directory named after a hash of all of the package's sources
(``<tmp>/tilemover-numba-<hash>``): any edit starts a fresh cache.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

_PACKAGES = ("instances", "lower_bounds", "heuristics", "solvers")


def _source_hash() -> str:
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha1()
    for pkg in _PACKAGES:
        for f in sorted((root / pkg).glob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(
        Path(tempfile.gettempdir()) / f"tilemover-numba-{_source_hash()}")

try:
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - numba is a dependency
    HAVE_NUMBA = False

    def njit(*args, **kwargs):  # type: ignore[no-redef]
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


__all__ = ["HAVE_NUMBA", "njit"]
