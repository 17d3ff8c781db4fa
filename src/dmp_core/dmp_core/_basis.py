"""Normalised Gaussian basis functions in phase (thesis eq. 2.3)."""

import numpy as np

from ._validation import check_scalar

WIDTH_HEURISTICS = ("overlap", "ijspeert")


def basis_centers(n_basis: int, alpha_s: float):
    """Centres equally spaced in normalised time.

    ``c_i = exp(-alpha_s * i / (n_basis - 1))``, i.e. the basis functions are
    spread uniformly over the duration of the movement although they live in
    phase space.

    Parameters
    ----------
    n_basis : int
        Number of basis functions (>= 1).
    alpha_s : float
        Canonical-system decay constant.

    Returns
    -------
    centers : array, shape (n_basis,)
        Centres in phase, decreasing from 1 to ``exp(-alpha_s)``.
    """
    if n_basis == 1:
        return np.array([1.0])
    return np.exp(-alpha_s * np.linspace(0.0, 1.0, n_basis))


def basis_widths(centers, heuristic: str = "overlap", overlap: float = 0.5, alpha_s: float = None):
    """Widths ``h_i`` of ``psi_i(s) = exp(-h_i (s - c_i)^2)``.

    Parameters
    ----------
    centers : array, shape (n_basis,)
        Centres in phase (decreasing).
    heuristic : {"overlap", "ijspeert"}, optional (default: "overlap")
        ``"overlap"``: neighbouring functions cross at height ``overlap``:
        ``h_i = -4 ln(overlap) / (c_{i+1} - c_i)^2`` (the last one copies its
        neighbour). ``"ijspeert"``: ``h_i = n_basis^1.5 / c_i / alpha_s`` as in
        pydmps / Ijspeert et al. 2013.
    overlap : float, optional (default: 0.5)
        Crossing height in (0, 1) for the ``"overlap"`` heuristic.
    alpha_s : float, optional
        Needed by the ``"ijspeert"`` heuristic.

    Returns
    -------
    widths : array, shape (n_basis,)
    """
    centers = np.asarray(centers, dtype=float)
    n = centers.shape[0]
    if heuristic == "overlap":
        overlap = check_scalar(overlap, "basis_overlap", positive=True)
        if overlap >= 1.0:
            raise ValueError(f"basis_overlap must be in (0, 1), got {overlap}")
        if n == 1:
            return np.array([1.0])
        d = np.diff(centers)
        h = -4.0 * np.log(overlap) / d**2
        return np.append(h, h[-1])
    if heuristic == "ijspeert":
        if alpha_s is None:
            raise ValueError("alpha_s is required for the 'ijspeert' heuristic")
        return n**1.5 / centers / alpha_s
    raise ValueError(f"width_heuristic must be one of {WIDTH_HEURISTICS}, got {heuristic!r}")


def normalized_basis(s, centers, widths):
    """Normalised activations ``psi_i(s) / sum_j psi_j(s)``.

    Evaluated with the largest exponent subtracted, so it never divides by an
    underflowed sum.

    Parameters
    ----------
    s : array, shape (n,)
        Phase values.
    centers, widths : array, shape (n_basis,)

    Returns
    -------
    phi : array, shape (n, n_basis)
        Rows sum to one.
    """
    s = np.asarray(s, dtype=float).reshape(-1, 1)
    a = -widths * (s - centers) ** 2
    a -= a.max(axis=1, keepdims=True)
    # activations below exp(-50) relative to the largest are set to zero: they
    # are far below rounding, and subnormal numbers would slow BLAS down a lot
    a[a < -50.0] = -np.inf
    np.exp(a, out=a)
    a /= a.sum(axis=1, keepdims=True)
    return a


def forcing_term(s, centers, widths, weights):
    """Forcing term ``f(s) = s * sum_i w_i psi_i(s) / sum_i psi_i(s)`` (eq. 2.3).

    Parameters
    ----------
    s : array, shape (n,)
        Phase values.
    centers, widths : array, shape (n_basis,)
    weights : array, shape (n_dims, n_basis)

    Returns
    -------
    f : array, shape (n, n_dims)
    """
    s = np.asarray(s, dtype=float).reshape(-1)
    return normalized_basis(s, centers, widths) @ weights.T * s[:, None]
