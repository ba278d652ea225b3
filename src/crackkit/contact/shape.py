"""Shape functions of contact facets: straight (``[start, end]``) or quadratic (``[start, end, middle]``).

The lowest module of :mod:`crackkit.contact`: the search and the smoothing both build on it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["shape", "fill_shape", "row_dot"]


def fill_shape(nn: int, xi: np.ndarray, N: np.ndarray, dN: np.ndarray, d2: np.ndarray) -> None:
    """Write ``N``, ``dN/dxi``, ``d2N/dxi2`` of the ``nn``-node facet at ``xi`` into ``(..., nn)`` arrays.

    The outputs may be column slices of wider arrays (the smoothed master's
    full basis is filled in place); ``d2`` must be zero on entry for ``nn = 2``.
    """
    if nn == 2:
        N[..., 0] = 0.5 * (1 - xi)
        N[..., 1] = 0.5 * (1 + xi)
        dN[..., 0] = -0.5
        dN[..., 1] = 0.5
        return
    N[..., 0] = 0.5 * xi * (xi - 1)
    N[..., 1] = 0.5 * xi * (xi + 1)
    N[..., 2] = 1 - xi * xi
    dN[..., 0] = xi - 0.5
    dN[..., 1] = xi + 0.5
    dN[..., 2] = -2 * xi
    d2[..., 0] = 1.0
    d2[..., 1] = 1.0
    d2[..., 2] = -2.0


def shape(nn: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Facet shape functions ``N``, ``dN/dxi`` and ``d2N/dxi2`` at ``xi``, each ``(..., nn)``.

    Parameters
    ----------
    nn : {2, 3}
        Nodes per facet (``[start, end]`` or ``[start, end, middle]``).
    xi : array_like
        Parameters in ``[-1, 1]`` (real or complex).

    Returns
    -------
    (N, dN, d2N)
        Real for real ``xi``, complex for complex ``xi``.
    """
    xi = np.asarray(xi)
    dtype = np.result_type(xi, 0.0)
    N = np.empty(xi.shape + (nn,), dtype)
    dN = np.empty_like(N)
    d2 = np.zeros_like(N) if nn == 2 else np.empty_like(N)
    fill_shape(nn, xi, N, dN, d2)
    return N, dN, d2


def row_dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of ``(..., 2)`` vectors (complex-step safe: no conjugate)."""
    return a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]
