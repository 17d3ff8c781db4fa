"""Optional numba compilation of the flat-array kernels.

The kernels in :mod:`dmp_core._kernels` are written in a subset of Python that
numba compiles (scalar loops over float64 arrays, ``math`` functions, tuples).
When numba is importable they are compiled with ``njit(cache=True)``; when the
on-disk cache cannot be used (for example, the package is installed read-only
and no user cache directory is writable) they are compiled without a cache.
Without numba (or with the environment variable ``DMP_CORE_DISABLE_JIT=1``) the
same functions run as plain Python: results are identical, only slower.
:func:`jit` is public: dmp_lfd compiles its kinematics kernels with it too.
"""

import os

try:  # pragma: no cover - depends on the environment
    if os.environ.get("DMP_CORE_DISABLE_JIT", "0") not in ("", "0"):
        raise ImportError("jit disabled by DMP_CORE_DISABLE_JIT")
    import numba as _numba
except ImportError:  # pragma: no cover
    _numba = None

HAVE_NUMBA = _numba is not None


def jit(func=None, fastmath=False):
    """Compile ``func`` with numba if available, else return it unchanged.

    ``fastmath`` is only used for accumulation kernels whose inputs are
    validated to be finite.
    """
    if func is None:
        return lambda f: jit(f, fastmath=fastmath)
    if _numba is None:
        return func
    opts = dict(nogil=True, error_model="numpy", fastmath=fastmath)
    try:
        return _numba.njit(cache=True, **opts)(func)
    except RuntimeError:  # no usable cache locator for this file
        return _numba.njit(cache=False, **opts)(func)
