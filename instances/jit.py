"""numba's ``njit`` when numba is installed, else a no-op decorator.

numba is a dependency; the fallback keeps every compiled kernel of the
package importable (as plain Python, slower, same values) where numba
cannot be installed. ``HAVE_NUMBA`` says which one is in use.
"""

from __future__ import annotations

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
