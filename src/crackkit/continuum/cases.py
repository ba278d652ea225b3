"""Ready-made continuum problems: the end-loaded cantilever and Cook's membrane."""
from __future__ import annotations

from typing import Any

import numpy as np
import skfem

from ..errors import ParameterError
from ..validate import choice, integer, number, poisson
from .model import ContinuumModel
from .newton import solve
from ..materials.hyperelastic import NeoHookeanIncompressible
from ..registry import installed_components as components

__all__ = ["cantilever", "cook_membrane", "cook_mesh", "rectangle_mesh"]


def rectangle_mesh(L: float, h: float, nx: int, ny: int) -> skfem.MeshTri:
    """Structured triangle mesh of ``[0, L] x [-h/2, h/2]`` (one diagonal per cell)."""
    return skfem.MeshTri.init_tensor(np.linspace(0.0, L, nx + 1), np.linspace(-h / 2, h / 2, ny + 1))


def cook_mesh(n: int) -> skfem.MeshTri:
    """Cook's tapered panel (0,0)-(48,44)-(48,60)-(0,44), ``n x n`` cells, 2 triangles each."""
    n = integer("n", n, ge=1)
    base = skfem.MeshTri.init_tensor(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))
    xi, eta = base.p
    x = 48.0 * xi
    y = 44.0 * xi + eta * (44.0 - 28.0 * xi)
    return skfem.MeshTri(np.vstack([x, y]), base.t)


def _make_material(material: Any, E: float, nu: float) -> Any:
    if material is None:
        return NeoHookeanIncompressible(E=E, nu=nu)
    if isinstance(material, str):
        return components().materials.create(material, E=E, nu=nu)
    return material


def cantilever(L: float, h: float, E: float, nu: float, load: float, formulation: str = "auto",
               large_deformation: bool = False, nx: int | None = None, ny: int | None = None,
               element: str = "P2", *, traction: str = "parabolic", material: Any = None,
               steps: int | None = None) -> dict[str, Any]:
    """Plane-strain cantilever clamped at ``x = 0`` with a transverse end load.

    Parameters
    ----------
    L, h : float
        Length and depth (unit thickness). The beam occupies
        ``[0, L] x [-h/2, h/2]``.
    E, nu : float
        Small-strain Young's modulus and Poisson's ratio.
    load : float
        Total transverse (``+y``) end force per unit thickness, a dead load
        on ``x = L`` distributed as a parabolic shear traction
        ``3 P / (2 h) (1 - 4 y^2 / h^2)`` (``traction="parabolic"``) or
        uniformly (``"uniform"``).
    formulation : {"auto", "displacement", "mixed"}
        See :class:`ContinuumModel`; ``"auto"`` is mixed for ``nu > 0.45``.
    large_deformation : bool
        Finite strain (total Lagrangian, Newton with load stepping).
    nx, ny : int, optional
        Cells along and across the beam; default ``ny = 4`` (P2) or 8 (P1)
        and ``nx = ny L / h``.
    element : {"P2", "P1"}
        Displacement interpolation.
    material : object or str, optional
        Material; default ``neo-hookean-incompressible`` with ``E``, ``nu``
        (which is linear elastic with ``E``, ``nu`` when
        ``large_deformation`` is False). A name is created with ``E=E, nu=nu``.
    steps : int, optional
        Initial load increments for large deformation (default 5).

    Returns
    -------
    dict
        ``tip_deflection`` (``u_y`` at ``(L, 0)``), ``formulation``, ``dofs``,
        ``large_deformation``, ``material``, ``newton_iterations``,
        ``load_factors``, ``notes`` and ``result`` (the
        :class:`~crackkit.continuum.newton.ContinuumResult`).
    """
    L = number("L", L, gt=0.0)
    h = number("h", h, gt=0.0)
    E = number("E", E, gt=0.0)
    nu = poisson("nu", nu)
    load = number("load", load)
    traction = choice("traction", traction, ("parabolic", "uniform"))
    element = choice("element", element, ("P2", "P1"))
    ny = integer("ny", ny if ny is not None else (4 if element == "P2" else 8), ge=1)
    nx = integer("nx", nx if nx is not None else max(1, int(round(ny * L / h))), ge=1)
    mesh = rectangle_mesh(L, h, nx, ny)
    model = ContinuumModel(mesh, _make_material(material, E, nu), element=element,
                           formulation=formulation, large_deformation=large_deformation)
    tol = 1e-9 * max(L, h)
    model.fix(model.dofs_where(lambda x: np.abs(x[0]) < tol))

    if traction == "parabolic":
        def t(x):
            y = x[1]
            return np.stack([0.0 * y, 1.5 * load / h * (1.0 - 4.0 * y**2 / h**2)])
    else:
        def t(x):
            return np.stack([0.0 * x[1], load / h + 0.0 * x[1]])
    model.add_traction(lambda x: np.abs(x[0] - L) < tol, t)
    if steps is None:
        steps = 5 if model.large_deformation else 1
    res = solve(model, steps=steps)
    tip = res.displacement_at(np.array([[L], [0.0]]))
    return {
        "tip_deflection": float(tip[1, 0]),
        "tip_displacement": (float(tip[0, 0]), float(tip[1, 0])),
        "formulation": res.formulation,
        "dofs": res.dofs,
        "large_deformation": res.large_deformation,
        "material": model.material.name,
        "element": element,
        "newton_iterations": list(res.iterations),
        "load_factors": list(res.load_factors),
        "notes": list(res.notes),
        "result": res,
    }


def cook_membrane(n: int, material: Any, load: float = 100.0, *, formulation: str = "auto",
                  large_deformation: bool = False, element: str = "P2",
                  steps: int | None = None) -> dict[str, Any]:
    """Cook's membrane: tapered panel clamped on the left, shear load on the right.

    Parameters
    ----------
    n : int
        Cells per side (``2 n^2`` triangles).
    material : object
        Material (plane strain).
    load : float
        Total vertical force on the right edge (length 16), uniformly
        distributed as a dead-load shear traction ``load / 16``.
    formulation, large_deformation, element :
        As for :class:`ContinuumModel`.
    steps : int, optional
        Initial load increments (default 1 for small, 5 for large deformation).

    Returns
    -------
    dict
        ``tip_displacement`` (``u_y`` at the top-right corner (48, 60)),
        ``formulation``, ``dofs``, ``newton_iterations``, ``result``.
    """
    mesh = cook_mesh(n)
    model = ContinuumModel(mesh, material, element=element, formulation=formulation,
                           large_deformation=large_deformation)
    model.fix(model.dofs_where(lambda x: np.abs(x[0]) < 1e-9))
    q = number("load", load) / 16.0
    model.add_traction(lambda x: np.abs(x[0] - 48.0) < 1e-9, lambda x: np.stack([0.0 * x[0], q + 0.0 * x[0]]))
    if steps is None:
        steps = 5 if model.large_deformation else 1
    res = solve(model, steps=steps)
    corner = np.nonzero((np.abs(model.doflocs[0] - 48.0) < 1e-9) & (np.abs(model.doflocs[1] - 60.0) < 1e-9))[0]
    if corner.size != 1:
        raise ParameterError("n", n, "a mesh with a node at (48, 60)")
    s = int(corner[0])
    return {
        "tip_displacement": float(res.x[2 * s + 1]),
        "formulation": res.formulation,
        "dofs": res.dofs,
        "newton_iterations": list(res.iterations),
        "notes": list(res.notes),
        "result": res,
    }
