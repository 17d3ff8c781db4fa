"""Weight learning for the forcing term (thesis Sec. 2.2.1 and appendix A).

Both functions fit ``f(s) = s * sum_i w_i psi_i(s) / sum_i psi_i(s)`` to
samples ``(s_j, f_target_j)``.

* :func:`lwr_weights` is locally weighted regression exactly as in appendix A
  (scalar local models through the origin, input ``x = s``):
  ``w_i = sum_j s_j psi_i(s_j) f_j / sum_j s_j^2 psi_i(s_j)``. Each weight is
  fitted independently; the normalised blend of the local models is only an
  approximation of the least-squares optimum, so neighbouring models bias each
  other where they overlap.
* :func:`ridge_weights` minimises ``sum_j (f_j - f(s_j))^2 + lambda ||w||^2``
  for the normalised model directly (regularised least squares).

Measured on the 5 s minimum-jerk pose demo of ``bench/bench_dmp_core.py``
(0.52 m, 90 degrees), reproduction RMSE at 1 ms:

=========  ====================  ====================
n_basis    ridge                 LWR (appendix A)
=========  ====================  ====================
10         2.54 mm, 0.427 deg    11.5 mm, 1.93 deg
20         0.266 mm, 0.045 deg   3.44 mm, 0.578 deg
30         0.075 mm, 0.0125 deg  1.65 mm, 0.276 deg
=========  ====================  ====================

Ridge regression is 4-20x more accurate for the same number of basis
functions, hence the default (``regression="ridge"``).
"""

import numpy as np

from ._basis import normalized_basis


def lwr_weights(s, f_target, centers, widths):
    """Locally weighted regression (thesis appendix A, eq. A.1 reduced).

    Parameters
    ----------
    s : array, shape (n,)
        Phase of each sample.
    f_target : array, shape (n, n_dims)
        Target forcing term (thesis eq. 2.4 or 2.6).
    centers, widths : array, shape (n_basis,)

    Returns
    -------
    weights : array, shape (n_dims, n_basis)
    """
    s = np.asarray(s, dtype=float)
    a = -widths * (s[:, None] - centers) ** 2
    a[a < -700.0] = -np.inf  # no subnormals
    psi = np.exp(a)  # (n, n_basis)
    sp = psi * s[:, None]
    num = sp.T @ f_target  # (n_basis, n_dims)
    den = sp.T @ s  # (n_basis,)
    den = np.maximum(den, 1e-300)
    return (num / den[:, None]).T


def ridge_weights(s, f_target, centers, widths, regularization=1e-10):
    """Regularised least squares for the normalised forcing term.

    Parameters
    ----------
    s : array, shape (n,)
        Phase of each sample.
    f_target : array, shape (n, n_dims)
        Target forcing term.
    centers, widths : array, shape (n_basis,)
    regularization : float, optional (default: 1e-10)
        Ridge factor ``lambda`` relative to the mean squared feature, i.e. the
        penalty is ``lambda * n * mean(diag(Phi^T Phi) / n) * ||w||^2``.

    Returns
    -------
    weights : array, shape (n_dims, n_basis)
    """
    s = np.asarray(s, dtype=float)
    phi = normalized_basis(s, centers, widths)
    phi *= s[:, None]
    gram = phi.T @ phi
    rhs = phi.T @ f_target
    lam = regularization * max(np.trace(gram) / gram.shape[0], 1e-300)
    gram[np.diag_indices_from(gram)] += lam
    try:
        w = np.linalg.solve(gram, rhs)
    except np.linalg.LinAlgError:  # pragma: no cover - singular despite ridge
        w = np.linalg.lstsq(gram, rhs, rcond=None)[0]
    return w.T
