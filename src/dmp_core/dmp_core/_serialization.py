"""The plain-dict form of a fitted DMP: what ``to_dict`` writes and ``from_dict`` checks.

Both DMP classes write a dict of kind keys (``type`` and the like), the configuration of
:class:`~dmp_core._base.DMPBase` and their fitted state (arrays as lists, numbers as Python
numbers), and read it back key by key.
"""

import numpy as np

from ._validation import check_array


def fitted_dict(dmp, kind: dict, **fitted) -> dict:
    """JSON-able dict of a fitted ``dmp``: ``kind``, its configuration, then the ``fitted`` values.

    Parameters
    ----------
    dmp : DMPBase
        The DMP whose configuration is written.
    kind : dict
        The keys that say what the dict is (``type`` and the like), first.
    **fitted : array_like or number
        The fitted state, in order; arrays become (nested) lists, numbers Python numbers.
    """
    d = {**kind, **dmp._config_dict()}
    d.update({key: np.asarray(value).tolist() for key, value in fitted.items()})
    return d


def check_kind(d: dict, kind: dict) -> None:
    """Raise ValueError when ``d`` gives one of the ``kind`` keys another value (an absent key
    is taken as the expected one)."""
    for key, expected in kind.items():
        if d.get(key, expected) != expected:
            raise ValueError(f"d[{key!r}] must be {expected!r}, got {d.get(key)!r}")


def dict_array(d: dict, key: str, shape: tuple) -> np.ndarray:
    """A copy of ``d[key]`` as a float64 array of ``shape`` (see :func:`check_array`).

    Raises
    ------
    ValueError
        When ``d`` has no ``key``, or its value is not a finite array of that shape.
    """
    if key not in d:
        raise ValueError(f"d is missing the key {key!r}")
    return check_array(d[key], f"d[{key!r}]", shape).copy()
