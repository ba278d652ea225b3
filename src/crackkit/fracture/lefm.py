"""Fracture analysis of one configuration: mesh, assemble, solve and read the tips.

Two paths, chosen from the problem's material selection (``material``,
``large_deformation``, ``formulation``, see :class:`crackkit.problems.base.Problem`):

*linear* (small strain, a linear elastic material, displacement formulation):
    the fast assembler (:class:`crackkit.fem.assembly.ElasticityAssembler`) and one
    sparse solve.
*continuum* (anything else: finite strain, the mixed u-p formulation, a
    small-strain plug-in material): a :class:`crackkit.continuum.ContinuumModel`
    on the cracked mesh with the problem's boundary conditions, solved by
    Newton with load stepping and cut-back.

Either way the SIFs come from the displacement with the linearised material
(``material.linearized()``); with the mixed formulation the interaction
integral takes the volumetric stress from the computed pressure. At finite
strain, K (a small-strain notion) is meaningful in the small-strain limit and
as the linearised measure otherwise.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import skfem

from ..errors import GeometryError, ParameterError, SolverError  # noqa: F401 (GeometryError re-exported)
from ..mesh import CrackMesh, build_mesh
from ..fem.bc import Displacement, PointForce, Traction
from .sif import SIFResult, compute_sif, warn_invalid


@dataclass
class LinearSolution:
    """A solved configuration (linear, or continuum: finite strain and/or mixed u-p).

    Attributes
    ----------
    cmesh : CrackMesh
    basis : skfem.Basis
        Vector displacement basis of ``u`` (P2 or P1).
    material : LinearElastic
        The linearised material (what the SIFs and criteria use).
    u : ndarray
        Displacement dofs (``basis`` numbering; interleaved ``u_x, u_y``).
    f : ndarray
        External load vector (at load factor 1).
    formulation : {"displacement", "mixed"}
        The formulation used.
    large_deformation : bool
        Finite-strain kinematics used.
    pressure : ndarray or None
        Mixed formulation: the P1 pressure at the mesh vertices (mean stress,
        positive in tension).
    solved_material : object
        The material the solver evaluated (e.g. ``neo-hookean``, or
        ``saint-venant-kirchhoff`` promoted from ``linear-elastic``).
    notes : list of str
        Choices and substitutions made.
    continuum : ContinuumResult or None
        Newton's record on the continuum path.
    """

    cmesh: CrackMesh
    basis: skfem.Basis
    material: object
    u: np.ndarray
    f: np.ndarray
    timings: dict = field(default_factory=dict)
    solver: str = ""
    sifs: list = field(default_factory=list)
    formulation: str = "displacement"
    large_deformation: bool = False
    pressure: np.ndarray | None = None
    solved_material: object = None
    notes: list = field(default_factory=list)
    continuum: object = None

    @property
    def dofs(self) -> int:
        """Number of unknowns (displacement, plus pressure for the mixed formulation)."""
        return int(self.basis.N) + (0 if self.pressure is None else int(self.pressure.size))

    @property
    def path(self) -> str:
        """``"linear"`` (fast small-strain path) or ``"continuum"``."""
        return "linear" if self.continuum is None else "continuum"


def displacement_basis(mesh: skfem.MeshTri1, order: int = 2) -> skfem.Basis:
    """Vector P1/P2 basis; P2 stiffness on straight triangles is exact with 3 points.

    A :class:`crackkit.fem.assembly.LazyCellBasis` (a ``skfem.CellBasis`` whose
    per-quadrature-point arrays are computed when first read; the stiffness
    assembly does not need them), with the mesh facets computed by
    :func:`crackkit.fem.assembly.prime_facets`.
    """
    from ..fem.assembly import LazyCellBasis, prime_facets

    elem = skfem.ElementTriP2() if order == 2 else skfem.ElementTriP1()
    prime_facets(mesh)
    return LazyCellBasis(mesh, skfem.ElementVector(elem), intorder=2 * (order - 1) or 1)


def _where_dofs(basis: skfem.Basis, cmesh: CrackMesh, where: str, comp: int) -> np.ndarray:
    mesh = cmesh.mesh
    if where in cmesh.points:
        return np.array([basis.nodal_dofs[comp, cmesh.points[where]]])
    if where in mesh.boundaries:
        d = basis.get_dofs(mesh.boundaries[where])
        key = f"u^{comp + 1}"
        parts = [d.nodal.get(key, np.zeros(0, int)), d.facet.get(key, np.zeros(0, int))]
        return np.concatenate(parts).astype(np.int64)
    known = sorted(set(mesh.boundaries) | set(cmesh.points))
    raise ParameterError("boundary", where, "one of " + ", ".join(known))


def load_vector(basis: skfem.Basis, cmesh: CrackMesh, bcs: list) -> np.ndarray:
    """Right-hand side of the tractions and point forces in ``bcs``."""
    mesh = cmesh.mesh
    f = np.zeros(basis.N)
    for bc in bcs:
        if isinstance(bc, Traction):
            if bc.boundary not in mesh.boundaries:
                raise ParameterError("boundary", bc.boundary, "one of " + ", ".join(sorted(mesh.boundaries)))
            fb = skfem.FacetBasis(mesh, basis.elem, facets=mesh.boundaries[bc.boundary], intorder=4,
                                  dofs=basis.dofs, disable_doflocs=True)
            val = bc.value

            @skfem.LinearForm
            def traction(v, w):
                if callable(val):
                    tx, ty = val(w.x[0], w.x[1])
                else:
                    tx, ty = val
                return tx * v[0] + ty * v[1]

            f += traction.assemble(fb)
        elif isinstance(bc, PointForce):
            n = cmesh.points[bc.point]
            f[basis.nodal_dofs[0, n]] += bc.fx
            f[basis.nodal_dofs[1, n]] += bc.fy
    return f


def dirichlet(basis: skfem.Basis, cmesh: CrackMesh, bcs: list) -> tuple[np.ndarray, np.ndarray]:
    """Fixed DOFs and their values from the ``Displacement`` conditions."""
    dofs, vals = [], []
    for bc in bcs:
        if isinstance(bc, Displacement):
            for comp, v in ((0, bc.ux), (1, bc.uy)):
                if v is None:
                    continue
                d = _where_dofs(basis, cmesh, bc.where, comp)
                dofs.append(d)
                vals.append(np.full(len(d), float(v)))
    if not dofs:
        raise ParameterError("boundary_conditions", "none fixed", "at least one prescribed displacement")
    d = np.concatenate(dofs)
    v = np.concatenate(vals)
    d, idx = np.unique(d, return_index=True)
    return d, v[idx]


def stiffness(basis: skfem.Basis, material):
    """Elastic stiffness matrix (fast vectorised assembler when available)."""
    try:
        from ..fem.assembly import ElasticityAssembler
    except ImportError:  # pragma: no cover - fallback
        from skfem.models.elasticity import linear_elasticity

        return skfem.asm(linear_elasticity(material.lam, material.mu), basis)
    return ElasticityAssembler(basis, material).stiffness()


def solve_linear(K, f, fixed, values, backend: str = "auto"):
    """Solve ``K u = f`` with ``u[fixed] = values``; returns (u, backend name).

    ``K`` is symmetric (a stiffness matrix). Its upper triangle is factorised
    with the prescribed DOFs eliminated in place (see :func:`_solve_upper`).
    """
    from scipy.sparse.linalg import splu

    try:
        from ..solvers.linear import _upper_with_diagonal
    except ImportError:  # pragma: no cover
        _upper_with_diagonal = None
    if _upper_with_diagonal is None:  # pragma: no cover - fallback without crackkit.solvers
        N = K.shape[0]
        free = np.setdiff1d(np.arange(N), fixed)
        u = np.zeros(N)
        u[fixed] = values
        rhs = f[free] - K[free][:, fixed] @ values
        try:
            lu = splu(K[free][:, free].tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0,
                      options={"SymmetricMode": True})
        except RuntimeError as exc:
            raise SolverError(f"the stiffness matrix is singular ({exc}); is the body held against rigid motion?")
        u[free] = lu.solve(rhs)
        if not np.all(np.isfinite(u)):
            raise SolverError("the linear solve returned non-finite values; is the body held against rigid motion?")
        return u, "superlu"
    K = sp.csr_matrix(K)
    if not K.has_canonical_format:
        K = K.copy()
        K.sum_duplicates()
    return _solve_upper(_upper_with_diagonal(K), f, fixed, values, backend)


def _solve_upper(U, f, fixed, values, backend: str = "auto"):
    """Solve ``A u = f``, ``u[fixed] = values``, ``A`` symmetric with upper triangle ``U``.

    The prescribed DOFs stay in the system: their rows and columns of ``U``
    are zeroed in place (a mask over the stored entries; the pattern is kept),
    their diagonal entries keep ``A``'s values ``d`` (so the pivots keep the
    matrix' scale) and their right-hand sides become ``d * values``; the
    coupling ``A[free, fixed] @ values`` moves to the right-hand side. The
    factorisation runs with ``check="auto"`` (PARDISO: a singularity probe
    only if pivots were perturbed, which a body not held against rigid
    motion always produces; SuperLU: always probed), so a floating body still
    raises :class:`SolverError`.
    """
    from ..solvers.linear import factorize

    N = U.shape[0]
    fixed = np.asarray(fixed, dtype=np.int64).ravel()
    values = np.broadcast_to(np.asarray(values, dtype=float), fixed.shape)
    f = np.asarray(f, dtype=float)
    first = U.indptr[:-1]
    diag = U.data[first]
    rhs = f.copy()
    if fixed.size:
        if np.any(values != 0.0):
            u0 = np.zeros(N)
            u0[fixed] = values
            rhs -= U @ u0 + U.T @ u0 - diag * u0
        d = diag[fixed].copy()
        bad = ~(d > 0)
        if np.any(bad):
            scale = float(np.abs(diag).max()) or 1.0
            d[bad] = scale
        isfixed = np.zeros(N, dtype=bool)
        isfixed[fixed] = True
        mask = np.repeat(isfixed, np.diff(U.indptr))     # entries of fixed rows
        mask |= isfixed[U.indices]                       # ... and of fixed columns
        U.data[mask] = 0.0
        U.data[first[fixed]] = d
        rhs[fixed] = d * values
    fac = factorize(U, backend=backend, upper=True, check="auto")
    try:
        u = fac.solve(rhs)
    finally:
        fac.close()
    u[fixed] = values
    if not np.all(np.isfinite(u)):
        raise SolverError("the linear solve returned non-finite values; is the body held against rigid motion?")
    return u, fac.backend


def formulation_choice(problem, order: int = 2) -> dict:
    """The material, kinematics and formulation a problem's solve uses.

    Returns
    -------
    dict
        ``material`` (the problem's material), ``solved`` (what the solver
        evaluates: linearised for small strain, ``linear-elastic`` promoted to
        ``saint-venant-kirchhoff`` for large deformation), ``large_deformation``,
        ``formulation`` (``"auto"`` resolved: mixed when the Poisson ratio exceeds
        :data:`crackkit.continuum.MIXED_NU_THRESHOLD` = 0.45 in plane strain with
        P2, as :class:`~crackkit.continuum.ContinuumModel` does), ``path``
        (``"linear"`` or ``"continuum"``) and ``notes``.
    """
    from ..continuum.model import MIXED_NU_THRESHOLD, resolve_material
    from ..materials.linear_elastic import LinearElastic
    from ..validate import boolean, choice

    params = getattr(problem, "params", {})
    large = boolean("large_deformation", params.get("large_deformation", False))
    requested = choice("formulation", params.get("formulation", "auto"), ("auto", "displacement", "mixed"))
    material = problem.material()
    solved, note = resolve_material(material, large)
    notes = [note] if note else []
    formulation = requested
    if requested == "auto":
        lin = solved.linearized() if hasattr(solved, "linearized") else solved
        nu = getattr(lin, "nu", None)
        plane = getattr(solved, "plane", "strain")
        mixed = nu is not None and float(nu) > MIXED_NU_THRESHOLD and plane == "strain" and order == 2
        formulation = "mixed" if mixed else "displacement"
        notes.append(f"formulation auto -> {formulation} (nu={nu}, threshold {MIXED_NU_THRESHOLD}, "
                     f"P{order})")
    fast = (not large and formulation == "displacement" and isinstance(solved, LinearElastic))
    return {"material": material, "solved": solved, "large_deformation": large,
            "formulation": formulation, "path": "linear" if fast else "continuum", "notes": notes}


def _scalar_dofs(basis: skfem.Basis, mesh, points: dict, where: str) -> np.ndarray:
    """Scalar dofs of a named point or boundary (all nodal and facet dofs on it)."""
    if where in points:
        return np.array([basis.nodal_dofs[0, points[where]]], dtype=np.int64)
    if where in mesh.boundaries:
        return np.asarray(basis.get_dofs(mesh.boundaries[where]).all(), dtype=np.int64)
    known = sorted(set(mesh.boundaries) | set(points))
    raise ParameterError("boundary", where, "one of " + ", ".join(known))


def apply_boundary_conditions(model, mesh, points: dict, bcs: list) -> None:
    """Put ``Traction``/``Displacement``/``PointForce`` conditions onto a ContinuumModel.

    Parameters
    ----------
    model : crackkit.continuum.ContinuumModel
        Built on ``mesh``.
    mesh : skfem.MeshTri
        With named boundaries (``mesh.boundaries``).
    points : dict
        Named points -> vertex index.
    bcs : list
        The problem's boundary conditions. Tractions are dead loads per unit
        reference length, prescribed displacements and loads are reached at
        load factor 1.
    """
    fixed_any = False
    for bc in bcs:
        if isinstance(bc, Traction):
            if bc.boundary not in mesh.boundaries:
                raise ParameterError("boundary", bc.boundary, "one of " + ", ".join(sorted(mesh.boundaries)))
            val = bc.value
            if callable(val):
                def traction(x, val=val):
                    tx, ty = val(x[0], x[1])
                    return np.stack([np.broadcast_to(np.asarray(tx, float), x[0].shape),
                                     np.broadcast_to(np.asarray(ty, float), x[0].shape)])
            else:
                traction = np.asarray(val, dtype=float)
            model.add_traction(mesh.boundaries[bc.boundary], traction)
        elif isinstance(bc, Displacement):
            for comp, v in ((0, bc.ux), (1, bc.uy)):
                if v is None:
                    continue
                s = _scalar_dofs(model.basis, mesh, points, bc.where)
                model.fix(2 * s + comp, float(v))
                fixed_any = True
        elif isinstance(bc, PointForce):
            if bc.point not in points:
                raise ParameterError("point", bc.point, "one of " + ", ".join(sorted(points)))
            s = int(model.basis.nodal_dofs[0, points[bc.point]])
            model.f_ext[2 * s] += bc.fx
            model.f_ext[2 * s + 1] += bc.fy
    if not fixed_any:
        raise ParameterError("boundary_conditions", "none fixed", "at least one prescribed displacement")


def solve_problem(problem, cracks=None, *, backend: str = "auto", sif_method: str = "interaction",
                  sif_radius: float | None = None, order: int = 2, mesh_overrides: dict | None = None,
                  load_steps: int | None = None) -> LinearSolution:
    """Mesh, solve and compute SIFs for ``problem`` (with ``cracks`` if given).

    The small-strain linear elastic displacement formulation takes the fast
    linear path; any other selection (``large_deformation``, the mixed
    formulation, a small-strain plug-in material) a continuum model solved by
    Newton (``load_steps`` initial increments, default 1 for small strain and
    4 for large deformation, with automatic cut-back). See the module
    docstring. The choice is in ``solution.formulation``,
    ``solution.large_deformation`` and ``solution.path``.

    Each tip's SIF carries ``valid`` and ``reason``
    (:func:`crackkit.fracture.sif.domain_validity`); for each tip whose domain does
    not fit the body a :class:`crackkit.errors.SifDomainWarning` is issued.
    """
    timings = {}
    t0 = time.perf_counter()
    cracks = problem.cracks() if cracks is None else cracks
    controls = {**problem.mesh_controls(), **(mesh_overrides or {})}
    cmesh = build_mesh(problem.domain(), cracks, **controls)
    t1 = time.perf_counter()
    timings["mesh"] = t1 - t0
    choice = formulation_choice(problem, order)
    bcs = problem.boundary_conditions()
    basis = displacement_basis(cmesh.mesh, order)
    if choice["path"] == "continuum":
        return _solve_continuum(problem, cmesh, basis, bcs, choice, order, timings, t1, sif_method,
                                sif_radius, load_steps)
    material = choice["solved"]
    from ..fem.assembly import ElasticityAssembler

    # the upper triangle only: what PARDISO factorises (half the entries of K)
    U = ElasticityAssembler(basis, material).upper_stiffness()
    f = load_vector(basis, cmesh, bcs)
    fixed, vals = dirichlet(basis, cmesh, bcs)
    t2 = time.perf_counter()
    timings["assembly"] = t2 - t1
    u, name = _solve_upper(U, f, fixed, vals, backend)
    del U
    t3 = time.perf_counter()
    timings["solve"] = t3 - t2
    sol = LinearSolution(cmesh, basis, material, u, f, timings, name, formulation="displacement",
                         large_deformation=False, solved_material=material, notes=list(choice["notes"]))
    sol.sifs = [compute_sif(basis, u, material, cmesh, tip, sif_method, sif_radius) for tip in cmesh.tips]
    timings["sif"] = time.perf_counter() - t3
    warn_invalid(cmesh, sol.sifs)
    return sol


def _solve_continuum(problem, cmesh, basis, bcs, choice, order, timings, t1, sif_method, sif_radius,
                     load_steps) -> LinearSolution:
    from ..continuum.model import ContinuumModel
    from ..continuum.newton import solve as newton
    from ..validate import integer

    large = choice["large_deformation"]
    model = ContinuumModel(cmesh.mesh, choice["material"], element="P2" if order == 2 else "P1",
                           formulation=choice["formulation"], large_deformation=large)
    apply_boundary_conditions(model, cmesh.mesh, cmesh.points, bcs)
    t2 = time.perf_counter()
    timings["assembly"] = t2 - t1
    steps = integer("load_steps", load_steps if load_steps is not None else (4 if large else 1), ge=1)
    res = newton(model, steps=steps)
    t3 = time.perf_counter()
    timings["solve"] = t3 - t2
    lin = model.material.linearized() if hasattr(model.material, "linearized") else model.material
    pressure = None
    if model.mixed:
        # P1 pressure dofs -> vertex values
        pressure = np.empty(cmesh.mesh.p.shape[1])
        pressure[:] = res.p[model.basis_p.nodal_dofs[0]]
    notes = list(dict.fromkeys([*choice["notes"], *res.notes]))
    notes.append(f"newton: {len(res.iterations)} increments, iterations {res.iterations}, "
                 f"{res.cutbacks} cut-backs")
    sol = LinearSolution(cmesh, basis, lin, np.array(res.u), model.f_ext[: model.n_u].copy(), timings,
                         "newton", formulation=model.formulation, large_deformation=model.large_deformation,
                         pressure=pressure, solved_material=model.material, notes=notes, continuum=res)
    sol.sifs = [compute_sif(basis, sol.u, lin, cmesh, tip, sif_method, sif_radius, pressure=pressure)
                for tip in cmesh.tips]
    timings["sif"] = time.perf_counter() - t3
    warn_invalid(cmesh, sol.sifs, stacklevel=3)
    return sol
