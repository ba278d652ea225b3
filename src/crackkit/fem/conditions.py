"""Boundary conditions on a mesh: the types of :mod:`crackkit.fem.bc` turned into loads and fixed DOFs.

:func:`resolve_conditions` is the one place that reads :class:`~crackkit.fem.bc.Traction`,
:class:`~crackkit.fem.bc.Displacement` and :class:`~crackkit.fem.bc.PointForce`: it finds their
named boundaries and points on the mesh (unknown names raise
:class:`~crackkit.errors.ParameterError`) and gives the facets and tractions, the vertices and
forces, and the prescribed DOFs and values, in the order of the conditions. Its users:

* :func:`load_vector` and :func:`dirichlet`: the right-hand side and the fixed DOFs of a
  small-strain solve on a vector basis (:mod:`crackkit.fracture.lefm`,
  :class:`crackkit.cohesive.model.CohesiveModel`);
* :func:`apply_boundary_conditions`: the same conditions put onto a
  :class:`crackkit.continuum.ContinuumModel` (its ``add_traction``, ``fix`` and ``f_ext``; the
  continuum path of :mod:`crackkit.fracture.lefm` and :mod:`crackkit.analyses.static`).

DOFs are numbered as the displacement bases number them: interleaved, ``2 s + c`` for component
``c`` of scalar node ``s`` (a vector basis' own numbering; for a scalar basis, that of the vector
field over it).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
import skfem

from ..errors import ParameterError
from .bc import Displacement, PointForce, Traction
from .loads import boundary_dofs, traction_load

__all__ = ["Conditions", "FacetTraction", "NodalForce", "FixedDofs", "resolve_conditions",
           "component_dofs", "load_vector", "dirichlet", "apply_boundary_conditions"]

#: Quadrature order of the tractions of :func:`load_vector` on the facets.
TRACTION_INTORDER = 4


@dataclass(frozen=True)
class FacetTraction:
    """A dead traction on boundary facets.

    Attributes
    ----------
    facets : ndarray of int
        Facet indices (``mesh.boundaries[name]``).
    traction : ndarray or callable
        A constant ``(2,)`` traction, or ``traction(x)`` of the facet quadrature points ``x``
        ``(2, ...)`` returning ``(2, ...)``.
    """

    facets: np.ndarray
    traction: np.ndarray | Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class NodalForce:
    """A concentrated force ``(fx, fy)`` at a mesh vertex."""

    vertex: int
    fx: float
    fy: float


@dataclass(frozen=True)
class FixedDofs:
    """Displacement DOFs prescribed to one value (reached at load factor 1)."""

    dofs: np.ndarray
    value: float


@dataclass
class Conditions:
    """Boundary conditions resolved on a mesh, in the order given.

    Attributes
    ----------
    loads : list of FacetTraction or NodalForce
    fixed : list of FixedDofs
    """

    loads: list[FacetTraction | NodalForce] = field(default_factory=list)
    fixed: list[FixedDofs] = field(default_factory=list)


def _is_vector(basis: skfem.CellBasis) -> bool:
    return isinstance(basis.elem, skfem.ElementVector)


def _vertex_dofs(basis: skfem.CellBasis, vertex: int) -> tuple[int, int]:
    """The x and y DOFs at a mesh vertex."""
    if _is_vector(basis):
        return int(basis.nodal_dofs[0, vertex]), int(basis.nodal_dofs[1, vertex])
    s = int(basis.nodal_dofs[0, vertex])
    return 2 * s, 2 * s + 1


def component_dofs(basis: skfem.CellBasis, mesh: skfem.Mesh, points: Mapping[str, int], where: str,
                comp: int) -> np.ndarray:
    """DOFs of displacement component ``comp`` at a named point or on a named boundary.

    Parameters
    ----------
    basis : skfem.CellBasis
        Vector displacement basis, or the scalar basis of a vector field (DOFs ``2 s + c``).
    mesh : skfem.Mesh
        With named boundaries.
    points : mapping
        Named points -> vertex index.
    where : str
        A point name or a boundary name.
    comp : {0, 1}
        ``u_x`` or ``u_y``.

    Returns
    -------
    ndarray of int
        Sorted, unique.
    """
    if where in points:
        return np.array([_vertex_dofs(basis, points[where])[comp]], dtype=np.int64)
    if where in mesh.boundaries:
        facets = mesh.boundaries[where]
        if _is_vector(basis):
            return boundary_dofs(basis, facets, comp).astype(np.int64)
        return 2 * np.asarray(basis.get_dofs(facets).all(), dtype=np.int64) + comp
    known = sorted(set(mesh.boundaries) | set(points))
    raise ParameterError("boundary", where, "one of " + ", ".join(known))


def _traction_function(value: Any) -> np.ndarray | Callable[[np.ndarray], np.ndarray]:
    """``Traction.value`` (a vector or ``f(x, y) -> (tx, ty)``) as a constant or a function of ``x``."""
    if not callable(value):
        return np.asarray(value, dtype=float)

    def traction(x: np.ndarray) -> np.ndarray:
        tx, ty = value(x[0], x[1])
        return np.stack([np.broadcast_to(np.asarray(tx, float), x[0].shape),
                         np.broadcast_to(np.asarray(ty, float), x[0].shape)])

    return traction


def resolve_conditions(basis: skfem.CellBasis, mesh: skfem.Mesh, points: Mapping[str, int],
                       bcs: Sequence[Any]) -> Conditions:
    """Find the boundaries, points and DOFs of boundary conditions on a mesh.

    Parameters
    ----------
    basis : skfem.CellBasis
        Displacement basis on ``mesh``: a 2D vector Lagrange basis, or the scalar basis of a
        vector field (its DOFs then ``2 s + c``).
    mesh : skfem.Mesh
        With named boundaries (``mesh.boundaries``).
    points : mapping
        Named points -> vertex index.
    bcs : sequence
        :class:`~crackkit.fem.bc.Traction`, :class:`~crackkit.fem.bc.Displacement` and
        :class:`~crackkit.fem.bc.PointForce` (anything else is ignored).

    Returns
    -------
    Conditions
        Loads and fixed DOFs in the order of ``bcs``.

    Raises
    ------
    ParameterError
        A boundary or point name the mesh does not have.
    """
    out = Conditions()
    for bc in bcs:
        if isinstance(bc, Traction):
            if bc.boundary not in mesh.boundaries:
                raise ParameterError("boundary", bc.boundary, "one of " + ", ".join(sorted(mesh.boundaries)))
            out.loads.append(FacetTraction(mesh.boundaries[bc.boundary], _traction_function(bc.value)))
        elif isinstance(bc, Displacement):
            for comp, v in ((0, bc.ux), (1, bc.uy)):
                if v is not None:
                    out.fixed.append(FixedDofs(component_dofs(basis, mesh, points, bc.where, comp), float(v)))
        elif isinstance(bc, PointForce):
            if bc.point not in points:
                raise ParameterError("point", bc.point, "one of " + ", ".join(sorted(points)))
            out.loads.append(NodalForce(int(points[bc.point]), bc.fx, bc.fy))
    return out


def _none_fixed() -> ParameterError:
    return ParameterError("boundary_conditions", "none fixed", "at least one prescribed displacement")


def load_vector(basis: skfem.CellBasis, cmesh: Any, bcs: Sequence[Any]) -> np.ndarray:
    """Right-hand side of the tractions and point forces in ``bcs``.

    Parameters
    ----------
    basis : skfem.CellBasis
        Vector displacement basis on ``cmesh.mesh``.
    cmesh : crackkit.mesh.CrackMesh
        Anything with ``mesh`` (named boundaries) and ``points`` (named vertices).
    bcs : sequence
        Boundary conditions (see :func:`resolve_conditions`).

    Returns
    -------
    ndarray
        ``(basis.N,)``; tractions integrated with :data:`TRACTION_INTORDER`.
    """
    f = np.zeros(basis.N)
    for load in resolve_conditions(basis, cmesh.mesh, cmesh.points, bcs).loads:
        if isinstance(load, FacetTraction):
            f += traction_load(basis, load.facets, load.traction, intorder=TRACTION_INTORDER)
        else:
            dx, dy = _vertex_dofs(basis, load.vertex)
            f[dx] += load.fx
            f[dy] += load.fy
    return f


def dirichlet(basis: skfem.CellBasis, cmesh: Any, bcs: Sequence[Any]) -> tuple[np.ndarray, np.ndarray]:
    """Fixed DOFs and their values from the ``Displacement`` conditions.

    Parameters
    ----------
    basis, cmesh, bcs
        As for :func:`load_vector`.

    Returns
    -------
    dofs : ndarray of int
        Sorted, unique.
    values : ndarray
        For a DOF prescribed more than once, the first condition's value.

    Raises
    ------
    ParameterError
        No displacement prescribed.
    """
    fixed = resolve_conditions(basis, cmesh.mesh, cmesh.points, bcs).fixed
    if not fixed:
        raise _none_fixed()
    d = np.concatenate([c.dofs for c in fixed])
    v = np.concatenate([np.full(len(c.dofs), c.value) for c in fixed])
    d, idx = np.unique(d, return_index=True)
    return d, v[idx]


def apply_boundary_conditions(model: Any, mesh: skfem.Mesh, points: Mapping[str, int],
                              bcs: Sequence[Any]) -> None:
    """Put ``Traction``/``Displacement``/``PointForce`` conditions onto a continuum model.

    Parameters
    ----------
    model : crackkit.continuum.ContinuumModel
        Built on ``mesh``: its scalar displacement ``basis``, ``add_traction(facets, traction)``,
        ``fix(dofs, value)`` and ``f_ext``.
    mesh : skfem.MeshTri
        With named boundaries (``mesh.boundaries``).
    points : dict
        Named points -> vertex index.
    bcs : list
        The problem's boundary conditions. Tractions are dead loads per unit
        reference length, prescribed displacements and loads are reached at
        load factor 1.

    Raises
    ------
    ParameterError
        An unknown boundary or point, or no displacement prescribed.
    """
    cond = resolve_conditions(model.basis, mesh, points, bcs)
    if not cond.fixed:
        raise _none_fixed()
    for load in cond.loads:
        if isinstance(load, FacetTraction):
            model.add_traction(load.facets, load.traction)
        else:
            dx, dy = _vertex_dofs(model.basis, load.vertex)
            model.f_ext[dx] += load.fx
            model.f_ext[dy] += load.fy
    for c in cond.fixed:
        model.fix(c.dofs, c.value)
