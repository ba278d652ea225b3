"""Load vectors and boundary DOFs on a vector displacement basis.

Tractions and pressures on facets (:func:`traction_load`, :func:`pressure_load`),
concentrated forces at vertices (:func:`point_load`, :func:`vertex_load`) and the DOFs on facets
(:func:`boundary_dofs`). :mod:`crackkit.fem.conditions` turns the boundary-condition types of
:mod:`crackkit.fem.bc` into these.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np
import skfem

from ..errors import GeometryError, ParameterError

__all__ = ["traction_load", "pressure_load", "point_load", "vertex_load", "boundary_dofs"]

_COMPONENT_NAMES = ("u^1", "u^2")


def _mesh_and_element(basis_or_mesh: Any):
    if isinstance(basis_or_mesh, skfem.assembly.basis.AbstractBasis):
        return basis_or_mesh.mesh, basis_or_mesh.elem
    if isinstance(basis_or_mesh, skfem.Mesh):
        return basis_or_mesh, skfem.ElementVector(skfem.ElementTriP2())
    raise ParameterError("basis", type(basis_or_mesh).__name__, "a skfem basis or mesh")


def _facets(mesh: skfem.Mesh, facets: Any) -> np.ndarray:
    if isinstance(facets, str):
        known = sorted(mesh.boundaries or {})
        if facets not in known:
            raise ParameterError("facets", facets,
                                 "a boundary name of the mesh: " + (", ".join(known) or "(none)"))
    try:
        f = mesh.normalize_facets(facets)
    except (KeyError, TypeError) as exc:
        raise ParameterError("facets", facets,
                             "facet indices, a boundary name or a callable on facet midpoints"
                             ) from exc
    return np.asarray(f, dtype=np.int64)


def _facet_basis(basis_or_mesh: Any, facets: Any, intorder: int) -> skfem.FacetBasis:
    """Facet basis on ``facets``; on a basis, with its DOF numbering (and no DOF locations)."""
    mesh, elem = _mesh_and_element(basis_or_mesh)
    if isinstance(basis_or_mesh, skfem.assembly.basis.AbstractBasis):
        return skfem.FacetBasis(mesh, elem, facets=_facets(mesh, facets), intorder=intorder,
                                dofs=basis_or_mesh.dofs, disable_doflocs=True)
    return skfem.FacetBasis(mesh, elem, facets=_facets(mesh, facets), intorder=intorder)


def _load_facet_basis(basis_or_mesh: Any, facets: Any, varies: bool, intorder: int | None) -> skfem.FacetBasis:
    """Facet basis for a load: the element degree, plus 4 for a load that varies along the facets."""
    _, elem = _mesh_and_element(basis_or_mesh)
    deg = int(getattr(elem, "maxdeg", 2))
    order = (deg + 4 if varies else deg) if intorder is None else int(intorder)
    return _facet_basis(basis_or_mesh, facets, order)


def traction_load(basis_or_mesh: Any, facets: Any,
                  traction: np.ndarray | Callable[[np.ndarray], Any], *,
                  intorder: int | None = None) -> np.ndarray:
    """Load vector ``f_i = int_facets t . phi_i ds`` of a traction.

    Parameters
    ----------
    basis_or_mesh : skfem.CellBasis or skfem.Mesh
        The displacement basis (its element is used) or a mesh (then
        ``ElementVector(ElementTriP2())`` is assumed).
    facets : array_like, str or callable
        Facet indices, a name in ``mesh.boundaries`` or a callable on facet
        midpoints (see ``skfem.Mesh.normalize_facets``).
    traction : array_like (2,) or callable
        A constant traction vector, or ``traction(x)`` taking global points
        ``x`` shaped ``(2, nfacets, nqp)`` and returning an array broadcastable
        to ``(2, nfacets, nqp)``.
    intorder : int, optional
        Quadrature order on the facets. Default: the element degree (exact
        for a constant traction on straight facets) for a constant traction,
        element degree + 4 for a callable one.

    Returns
    -------
    ndarray
        ``(N,)`` load vector.
    """
    fun = traction if callable(traction) else None
    if fun is None:
        t = np.asarray(traction, dtype=float)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise ParameterError("traction", traction, "a finite 2-vector or a callable")
    fb = _load_facet_basis(basis_or_mesh, facets, fun is not None, intorder)
    if fb.nelems == 0:
        return np.zeros(fb.N)

    @skfem.LinearForm
    def form(v, w):
        if fun is None:
            tv = t[:, None, None] * np.ones_like(w.x)
        else:
            tv = np.broadcast_to(np.asarray(fun(w.x), dtype=float), w.x.shape)
        return tv[0] * v[0] + tv[1] * v[1]

    return skfem.asm(form, fb)


def pressure_load(basis_or_mesh: Any, facets: Any,
                  pressure: float | Callable[[np.ndarray], Any], *,
                  intorder: int | None = None) -> np.ndarray:
    """Load vector of a normal pressure ``t = -p n`` on facets.

    ``n`` is the facet normal scikit-fem reports for the facet basis (the
    outward normal on the boundary). ``pressure`` is a number or a callable of
    ``x`` (2, nfacets, nqp). See :func:`traction_load` for the arguments.
    """
    fun = pressure if callable(pressure) else None
    p0 = None if fun is not None else float(np.asarray(pressure, dtype=float))
    fb = _load_facet_basis(basis_or_mesh, facets, fun is not None, intorder)
    if fb.nelems == 0:
        return np.zeros(fb.N)

    @skfem.LinearForm
    def form(v, w):
        p = p0 if fun is None else np.asarray(fun(w.x), dtype=float)
        n = w.n
        return -p * (n[0] * v[0] + n[1] * v[1])

    return skfem.asm(form, fb)


def point_load(basis: skfem.CellBasis, x: Any, force: Any, *,
               tol: float | None = None) -> np.ndarray:
    """Load vector of concentrated forces at mesh vertices.

    Parameters
    ----------
    basis : skfem.CellBasis
        Interleaved 2D vector Lagrange basis.
    x : array_like
        Point(s), shape (2,) or (2, npts); each must coincide with a mesh
        vertex (a P2 vertex shape function is 1 there and the others vanish).
    force : array_like
        Force(s), shape (2,) or (2, npts).
    tol : float, optional
        Allowed distance to the vertex; default ``1e-9`` times the mesh size.

    Returns
    -------
    ndarray
        ``(N,)`` load vector.
    """
    mesh = basis.mesh
    x = np.asarray(x, dtype=float).reshape(2, -1)
    F = np.broadcast_to(np.asarray(force, dtype=float).reshape(2, -1), x.shape)
    d2 = ((mesh.p[:, :, None] - x[:, None, :]) ** 2).sum(axis=0)  # (nverts, npts)
    v = np.argmin(d2, axis=0)
    size = float(np.ptp(mesh.p, axis=1).max())
    tol = 1e-9 * size if tol is None else float(tol)
    if np.any(np.sqrt(d2[v, np.arange(x.shape[1])]) > tol):
        raise GeometryError("point_load: a point is not at a mesh vertex")
    return vertex_load(basis, v, F)


def vertex_load(basis: skfem.CellBasis, vertices: Any, force: Any) -> np.ndarray:
    """Load vector of concentrated forces at mesh vertices given by index.

    Parameters
    ----------
    basis : skfem.CellBasis
        2D vector Lagrange basis.
    vertices : array_like of int
        Vertex index (or indices, ``(npts,)``).
    force : array_like
        Force(s), shape (2,) or (2, npts).

    Returns
    -------
    ndarray
        ``(N,)`` load vector (forces at the same vertex add up).
    """
    v = np.asarray(vertices, dtype=np.int64).ravel()
    F = np.broadcast_to(np.asarray(force, dtype=float).reshape(2, -1), (2, v.size))
    f = np.zeros(basis.N)
    nd = basis.nodal_dofs                               # (2, nverts) for P2 vector
    np.add.at(f, nd[0, v], F[0])
    np.add.at(f, nd[1, v], F[1])
    return f


def boundary_dofs(basis: skfem.CellBasis, facets: Any = None,
                  component: int | None = None) -> np.ndarray:
    """DOFs on facets, optionally of one displacement component.

    Parameters
    ----------
    basis : skfem.CellBasis
        Vector basis.
    facets : array_like, str or callable, optional
        Facet indices, a name in ``mesh.boundaries``, a callable on facet
        midpoints, or ``None`` for the whole boundary.
    component : {0, 1, None}
        0 for x (``"u^1"``), 1 for y (``"u^2"``), ``None`` for both.

    Returns
    -------
    ndarray
        Sorted unique DOF indices (vertex and edge DOFs).
    """
    if component not in (None, 0, 1):
        raise ParameterError("component", component, "0 (x), 1 (y) or None")
    f = basis.mesh.boundary_facets() if facets is None else _facets(basis.mesh, facets)
    dofs = basis.get_dofs(f)
    if component is None:
        return np.unique(dofs.flatten())
    return np.unique(dofs.all(_COMPONENT_NAMES[component]))
