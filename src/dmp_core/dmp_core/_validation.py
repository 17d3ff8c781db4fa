"""Boundary checks that raise ``ValueError`` naming the offending argument."""

import numpy as np


def _shape_str(shape):
    return (
        "("
        + ", ".join("n" if s is None else str(s) for s in shape)
        + ("," if len(shape) == 1 else "")
        + ")"
    )


def check_array(value, name, shape, allow_nan=False):
    """Convert ``value`` to a float64 array and check its shape.

    Parameters
    ----------
    value : array-like
        Value to check.
    name : str
        Name of the argument, used in the error message.
    shape : tuple of (int or None)
        Expected shape; ``None`` matches any length.
    allow_nan : bool, optional (default: False)
        Whether NaN and infinite values are accepted.

    Returns
    -------
    array : ndarray of float64
        The checked array (a copy if conversion was necessary).

    Raises
    ------
    ValueError
        If the shape does not match, or if the array holds NaN or inf.
    """
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a numeric array of shape {_shape_str(shape)}: {exc}"
        ) from None
    ok = arr.ndim == len(shape) and all(s is None or s == a for s, a in zip(shape, arr.shape))
    if not ok:
        raise ValueError(f"{name} must have shape {_shape_str(shape)}, got shape {arr.shape}")
    if not allow_nan and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def check_scalar(value, name, positive=False, nonnegative=False):
    """Check a finite float scalar; return it as ``float``."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not np.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {x}")
    if positive and not x > 0.0:
        raise ValueError(f"{name} must be > 0, got {x}")
    if nonnegative and not x >= 0.0:
        raise ValueError(f"{name} must be >= 0, got {x}")
    return x


def check_measurement(value, name, n):
    """A measurement of shape (n,) for a step, checked only when it must be.

    An ndarray of that shape is returned as it is (no copy, no check: the
    step kernel reports NaN/inf in it); anything else goes through
    :func:`check_array`.

    Raises
    ------
    ValueError
        As :func:`check_array`.
    """
    if type(value) is np.ndarray and value.shape == (n,):
        return value
    return check_array(value, name, (n,))


def check_quaternion_array(value, name, shape):
    """Check wxyz quaternions (last axis of length 4) and normalise them.

    Raises
    ------
    ValueError
        On a wrong shape, NaN/inf, or a (near) zero norm.
    """
    arr = check_array(value, name, shape)
    norm = np.linalg.norm(arr, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError(f"{name} contains a quaternion with zero norm")
    return arr / norm


def check_times(t, name="t"):
    """Check time stamps: shape (n,), n >= 2, finite, strictly increasing."""
    t = check_array(t, name, (None,))
    if t.shape[0] < 3:
        raise ValueError(f"{name} must hold at least 3 samples, got {t.shape[0]}")
    if np.any(np.diff(t) <= 0.0):
        raise ValueError(f"{name} must be strictly increasing")
    return t
