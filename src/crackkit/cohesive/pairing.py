"""Pairing the two faces of a crack into cohesive segments.

A cohesive segment is a '+' face and a '-' face whose nodes are paired and
coincide in the reference configuration. Its nodes are ordered (vertex 0,
vertex 1[, mid-node]) as in scikit-fem, and **the '+' face must be the face
on the left** when walking from vertex 0 to vertex 1, so that the normal
``n`` (the tangent turned by +90 degrees) points from the '-' into the '+'
side and a positive normal opening is an opening (see
:mod:`crackkit.cohesive.interface`).

:func:`pair_nodes` takes the pairing as given (node connectivities);
:func:`pair_facets` pairs and orients the facets of a scikit-fem basis
itself. Both return what :class:`~crackkit.cohesive.interface.CohesiveInterface`
is built from: the reference coordinates ``X`` (2, nne, nseg), the DOFs of
both faces and the default size of the global system.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import GeometryError, ParameterError

__all__ = ["pair_nodes", "pair_facets"]


def pair_nodes(x: Any, conn_plus: Any, conn_minus: Any, node_dofs: Any
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Segments of given paired node connectivities.

    Parameters
    ----------
    x : array_like, shape (2, nnodes)
        Node coordinates (reference configuration).
    conn_plus, conn_minus : array_like of int, shape (nne, nseg)
        Node indices of the '+' and '-' faces, paired, in the order
        (vertex 0, vertex 1[, mid-node]).
    node_dofs : array_like of int, shape (2, nnodes)
        ``(ux dof, uy dof)`` of every node.

    Returns
    -------
    X : ndarray, shape (2, nne, nseg)
        Reference coordinates of the '+' face's nodes.
    dofs_plus, dofs_minus : ndarray of int, shape (2, nne, nseg)
        DOFs of the '+' and '-' face nodes.
    ndofs : int
        ``node_dofs.max() + 1``.

    Raises
    ------
    ParameterError
        Connectivities of different shapes.
    GeometryError
        Paired nodes that do not coincide.
    """
    x = np.asarray(x, dtype=float)
    cp = np.asarray(conn_plus)
    cm = np.asarray(conn_minus)
    nd = np.asarray(node_dofs)
    if cp.shape != cm.shape or cp.ndim != 2:
        raise ParameterError("conn_minus", cm.shape, f"an array of conn_plus's shape {cp.shape}")
    gap = np.hypot(*(x[:, cp] - x[:, cm]))
    size = np.hypot(*(x[:, cp[1]] - x[:, cp[0]]))
    if np.any(gap > 1e-8 * size[None, :]):
        raise GeometryError("paired '+' and '-' nodes must coincide in the reference configuration")
    return x[:, cp], nd[:, cp], nd[:, cm], int(nd.max()) + 1


def pair_facets(basis: Any, facets_plus: Any, facets_minus: Any
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Segments of paired facets of a scikit-fem vector basis of P1 or P2 triangles.

    Parameters
    ----------
    basis : skfem.Basis
        ``Basis(mesh, ElementVector(ElementTriP1()))`` or ``...P2()`` on a
        mesh whose crack faces have separate (duplicated) nodes.
    facets_plus, facets_minus : array_like of int, shape (nseg,)
        Facet indices of the two crack faces, paired.

    Returns
    -------
    X, dofs_plus, dofs_minus, ndofs
        As :func:`pair_nodes`; ``ndofs`` is ``basis.N``.

    Notes
    -----
    The '-' facet's vertices are matched to the '+' facet's by coordinates,
    and each pair is oriented so that the element of the '+' facet lies on
    the left of vertex 0 -> vertex 1. Facets are straight: the mid-node is
    the midpoint.
    """
    mesh = basis.mesh
    fp = np.asarray(facets_plus, dtype=np.int64).ravel()
    fm = np.asarray(facets_minus, dtype=np.int64).ravel()
    if fp.shape != fm.shape:
        raise ParameterError("facets_minus", fm.shape, f"as many facets as facets_plus ({fp.size})")
    nodal = np.asarray(basis.nodal_dofs)
    facet = np.asarray(basis.facet_dofs)
    if nodal.shape[0] != 2 or facet.shape[0] not in (0, 2) or mesh.p.shape[0] != 2:
        raise ParameterError("basis", type(basis.elem).__name__,
                             "a 2D vector basis of P1 or P2 Lagrange triangles")
    if np.asarray(basis.interior_dofs).size:
        raise ParameterError("basis", type(basis.elem).__name__, "a vector P1 or P2 basis (no interior DOFs)")
    p = mesh.p
    vp = mesh.facets[:, fp].copy()
    vm = mesh.facets[:, fm].copy()
    direct = np.hypot(*(p[:, vp[0]] - p[:, vm[0]]))
    crossed = np.hypot(*(p[:, vp[0]] - p[:, vm[1]]))
    swap = crossed < direct
    vm[:, swap] = vm[::-1, swap]
    elem = mesh.f2t[0, fp]
    centroid = p[:, mesh.t[:, elem]].mean(axis=1)
    tang = p[:, vp[1]] - p[:, vp[0]]
    mid = 0.5 * (p[:, vp[0]] + p[:, vp[1]])
    left = (-tang[1]) * (centroid[0] - mid[0]) + tang[0] * (centroid[1] - mid[1])
    flip = left < 0
    vp[:, flip] = vp[::-1, flip]
    vm[:, flip] = vm[::-1, flip]
    X = p[:, vp]  # (2, 2, nseg)
    dplus = nodal[:, vp]
    dminus = nodal[:, vm]
    if facet.shape[0] == 2:
        X = np.concatenate([X, 0.5 * (X[:, :1] + X[:, 1:2])], axis=1)
        dplus = np.concatenate([dplus, facet[:, fp][:, None, :]], axis=1)
        dminus = np.concatenate([dminus, facet[:, fm][:, None, :]], axis=1)
    return X, dplus, dminus, int(basis.N)
