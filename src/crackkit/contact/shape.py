"""Shape functions of contact facets: straight (``[start, end]``) or quadratic (``[start, end, middle]``).

The lowest module of :mod:`crackkit.contact`: the search and the smoothing both build on it.
"""
from __future__ import annotations

import numpy as np

__all__ = ["shape"]


def shape(nn: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Facet shape functions ``N``, ``dN/dxi`` and ``d2N/dxi2`` at ``xi``, each ``(..., nn)``.

    Parameters
    ----------
    nn : {2, 3}
        Nodes per facet (``[start, end]`` or ``[start, end, middle]``).
    xi : array_like
        Parameters in ``[-1, 1]`` (real or complex).
    """
    xi = np.asarray(xi)
    one = np.ones_like(xi)
    if nn == 2:
        N = np.stack([0.5 * (1 - xi), 0.5 * (1 + xi)], axis=-1)
        dN = np.stack([-0.5 * one, 0.5 * one], axis=-1)
        d2 = np.zeros(xi.shape + (2,), dtype=xi.dtype if np.iscomplexobj(xi) else float)
        return N, dN, d2
    N = np.stack([0.5 * xi * (xi - 1), 0.5 * xi * (xi + 1), 1 - xi**2], axis=-1)
    dN = np.stack([xi - 0.5, xi + 0.5, -2 * xi], axis=-1)
    d2 = np.stack([one, one, -2 * one], axis=-1)
    return N, dN, d2
