"""Paths a request may name: a node reads bags only from under the directories it was given.

``execute_node`` (``task_directories``) and ``learn_node`` (``demonstration_directories``) check a
requested bag path with :func:`real_path_under` before they look at the file, so a path outside
gets the same answer whether it exists or not and a client cannot probe the file system.
"""

from __future__ import annotations

import os

__all__ = ["real_directories", "real_path_under"]


def real_directories(directories) -> list[str]:
    """The real paths of the non-empty ``directories`` (``~`` expanded, links and ``..``
    resolved)."""
    return [os.path.realpath(os.path.expanduser(d)) for d in directories if d]


def real_path_under(path: str, directories) -> str | None:
    """The real path of ``path`` if it lies in one of ``directories``, else None.

    Parameters
    ----------
    path : str
        The requested path (``~`` expanded, links and ``..`` resolved); it need not exist.
    directories : sequence of str
        The allowed directories; empty entries are ignored, and none at all allows nothing.

    Returns
    -------
    str or None
        The real path, or None when it is outside every directory.
    """
    real = os.path.realpath(os.path.expanduser(path))
    roots = real_directories(directories)
    return real if any(os.path.commonpath([real, root]) == root for root in roots) else None
