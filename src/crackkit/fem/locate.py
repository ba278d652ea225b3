"""Point location in a scikit-fem basis and the displacement gradient at arbitrary points.

:func:`locate` finds the element holding each point and its reference coordinates;
:func:`gradient_at_points` evaluates ``d u_i / d x_j`` there. Behind
:meth:`crackkit.fem.elasticity.ElasticityAssembler.gradient_at` (and so ``strain_at`` and ``stress_at``).
"""
from __future__ import annotations

import numpy as np
import skfem

from ..errors import GeometryError, ParameterError

__all__ = ["locate", "gradient_at_points"]


def locate(basis: skfem.CellBasis, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mesh elements, basis-local element indices and reference coordinates of the points ``x`` (2, npts).

    Raises
    ------
    GeometryError
        If a point is outside the mesh or in an element outside the basis.
    """
    b = basis
    mesh = b.mesh
    try:
        cells = mesh.element_finder(mapping=b.mapping)(x[0], x[1])
    except ValueError as exc:
        raise GeometryError(f"a point is outside the mesh: {exc}") from None
    cells = np.asarray(cells)
    if b.tind is not None:
        lookup = -np.ones(mesh.nelements, dtype=np.int64)
        lookup[b.tind] = np.arange(b.nelems)
        local = lookup[cells]
        if np.any(local < 0):
            raise GeometryError("a point lies in an element outside the basis")
    else:
        local = cells
    X = b.mapping.invF(x[:, :, None], tind=cells)        # (2, npts, 1)
    return cells, local, X


def gradient_at_points(basis: skfem.CellBasis, u: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``d u_i / d x_j`` of the DOF vector ``u`` at arbitrary points ``x`` (2, npts) -> (2, 2, npts).

    Raises
    ------
    GeometryError
        If a point is outside the mesh.
    """
    x = np.atleast_2d(np.asarray(x, dtype=float))
    if x.shape[0] != 2:
        raise ParameterError("x", f"array of shape {x.shape}", "shape (2, npts)")
    cells, _, X = locate(basis, x)
    b = basis
    ed = b.dofs.element_dofs[:, cells]                   # (nb, npts)
    H = np.zeros((2, 2, x.shape[1]))
    for i in range(b.Nbfun):
        g = b.elem.gbasis(b.mapping, X, i, tind=cells)[0].grad  # (2, 2, npts, 1)
        H += u[ed[i]] * g[..., 0]
    return H
