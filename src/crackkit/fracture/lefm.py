"""Fracture analysis of one configuration: mesh, assemble, solve and read the tips.

Two paths, chosen from the problem's material selection (``material``,
``large_deformation``, ``formulation``, see :class:`crackkit.problems.base.Problem`):

*linear* (small strain, a linear elastic material, displacement formulation):
    the fast assembler (:class:`crackkit.fem.elasticity.ElasticityAssembler`, the upper
    triangle) and one sparse solve with the prescribed DOFs eliminated in place
    (:func:`crackkit.fem.solve.solve_upper`).
*continuum* (anything else: finite strain, the mixed u-p formulation, a
    small-strain plug-in material): a :class:`crackkit.continuum.ContinuumModel`
    on the cracked mesh with the problem's boundary conditions
    (:func:`crackkit.fem.conditions.apply_boundary_conditions`), solved by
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
import skfem

from ..continuum.model import MIXED_NU_THRESHOLD, ContinuumModel, resolve_material
from ..continuum.newton import solve as newton
from ..errors import GeometryError  # noqa: F401 (re-exported)
from ..fem.basis import displacement_basis
from ..fem.conditions import apply_boundary_conditions, dirichlet, load_vector
from ..fem.elasticity import ElasticityAssembler
from ..fem.solve import solve_upper
from ..materials.linear_elastic import LinearElastic
from ..mesh import CrackMesh, build_mesh
from ..validate import boolean, integer
from ..validate import choice as one_of
from .sif import compute_sif, warn_invalid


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
    params = problem.params
    large = boolean("large_deformation", params.get("large_deformation", False))
    requested = one_of("formulation", params.get("formulation", "auto"), ("auto", "displacement", "mixed"))
    material = problem.material()
    solved, note = resolve_material(material, large)
    notes = [note] if note else []
    formulation = requested
    if requested == "auto":
        lin = solved.linearized()
        nu = getattr(lin, "nu", None)
        plane = getattr(solved, "plane", "strain")
        mixed = nu is not None and float(nu) > MIXED_NU_THRESHOLD and plane == "strain" and order == 2
        formulation = "mixed" if mixed else "displacement"
        notes.append(f"formulation auto -> {formulation} (nu={nu}, threshold {MIXED_NU_THRESHOLD}, "
                     f"P{order})")
    fast = (not large and formulation == "displacement" and isinstance(solved, LinearElastic))
    return {"material": material, "solved": solved, "large_deformation": large,
            "formulation": formulation, "path": "linear" if fast else "continuum", "notes": notes}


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
    # the upper triangle only: what PARDISO factorises (half the entries of K)
    U = ElasticityAssembler(basis, material).upper_stiffness()
    f = load_vector(basis, cmesh, bcs)
    fixed, vals = dirichlet(basis, cmesh, bcs)
    t2 = time.perf_counter()
    timings["assembly"] = t2 - t1
    u, name = solve_upper(U, f, fixed, vals, backend)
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
    lin = model.material.linearized()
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
