"""A linear elastic body with cohesive interfaces on (parts of) its crack faces.

:class:`CohesiveModel` couples the P2 small-strain bulk of :mod:`crackkit.fracture.lefm`
with one :class:`~crackkit.cohesive.interface.CohesiveInterface` per crack on
the crack faces outside the crack's traction-free part, and provides what the
generic Newton solver (:class:`crackkit.nonlinear.NewtonSolver`)
needs: ``residual_and_tangent(u, state, increment, tangent)`` with the
sparsity pattern of bulk plus interfaces built once per mesh (the cohesive
element matrices are scattered into it directly), the prescribed DOFs of the
problem's ``Displacement`` conditions and the dead loads of its tractions and
point forces (both scaled by the load parameter), and the energy terms of the
balance ``W_ext = U_S + U_G + U_visc + U_coh``:

``U_S``
    strain energy ``u . K u / 2``;
``U_G``
    dissipation of the cohesive law (``law.dissipated_energy``);
``U_coh``
    recoverable elastic energy of the interfaces, ``sum w (t_n d_n + t_t d_t) / 2``
    (every built-in law unloads along the secant to the origin, so this is
    what an unloading point gives back; it includes the compression penalty);
``U_visc``
    energy dissipated by the optional viscous regularisation (Gao & Bower
    2004): ``t += eta d(delta)/dt`` with the load parameter as pseudo-time,
    integrated by backward Euler, so each increment dissipates
    ``(eta / dt) Ddelta . M Ddelta`` exactly.

The state handed to the solver is a tuple with one history dict per
interface; :meth:`CohesiveModel.commit` stores a converged one in the
interfaces. All quantities are per the out-of-plane ``thickness``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np
import scipy.sparse as sp
import skfem

from ..errors import GeometryError, ParameterError
from ..geometry import CrackPath
from ..mesh import CrackMesh
from ..fem.basis import displacement_basis
from ..fem.bc import Displacement
from ..fem.conditions import component_dofs, dirichlet, load_vector
from ..fem.elasticity import stiffness
from ..validate import number
from .interface import CohesiveInterface, project_on_polyline
from .base import UncoupledLaw
from ..fem.fields import nodal_stress

__all__ = ["CohesiveCrack", "CohesiveModel", "crack_face_pairs", "where_dofs"]

State = tuple


@dataclass(frozen=True)
class CohesiveCrack:
    """A crack path whose faces are cohesive except on a traction-free part.

    Parameters
    ----------
    path : CrackPath
        The whole geometric crack: pre-crack and cohesive segments.
    free : ((x, y), (x, y)) or None
        Ends of the traction-free part, two points on the path (e.g. the
        mouth and the pre-crack tip); ``None``: cohesive everywhere. Kept as
        points so that growth at either end does not move it.
    grow_ends : tuple of int
        Ends of the path (0 or -1) at which new cohesive segments are
        inserted; empty for a fixed path (e.g. a DCB's mid-plane).
    """

    path: CrackPath
    free: tuple | None = None
    grow_ends: tuple = ()

    def __post_init__(self):
        if self.free is not None:
            a, b = (tuple(float(v) for v in p) for p in self.free)
            object.__setattr__(self, "free", (a, b))
        ends = tuple(int(e) for e in self.grow_ends)
        for e in ends:
            if e not in self.path.tip_ends:
                raise ParameterError("grow_ends", self.grow_ends, f"tip ends of the path {self.path.tip_ends}")
        object.__setattr__(self, "grow_ends", ends)

    def free_interval(self) -> tuple[float, float] | None:
        """Arc-length range of the traction-free part along the present path."""
        if self.free is None:
            return None
        s = project_on_polyline(np.array(self.free).T, self.path.points.T)
        return float(min(s)), float(max(s))

    def extended(self, end: int, da: float, angle: float) -> "CohesiveCrack":
        """The crack grown by a cohesive segment of length ``da`` at ``end``, global ``angle``."""
        return replace(self, path=self.path.extend(end, da, angle))


def where_dofs(basis: skfem.Basis, cmesh: CrackMesh, where: str, comp: int) -> np.ndarray:
    """Global DOFs of component ``comp`` on a named boundary or at a named point (:func:`~crackkit.fem.conditions.component_dofs`)."""
    return component_dofs(basis, cmesh.mesh, cmesh.points, where, comp)


def crack_face_pairs(cmesh: CrackMesh, index: int, crack: CohesiveCrack | None = None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paired '+' and '-' facets of crack ``index`` outside its traction-free part.

    Returns
    -------
    plus, minus : ndarray of int
        Facet indices, paired and ordered by arc length along the path.
    s : ndarray
        Arc length of each pair's midpoint.
    """
    mesh = cmesh.mesh
    path = cmesh.cracks[index].points.T
    fp = np.asarray(mesh.boundaries[f"crack{index}_plus"], dtype=np.int64)
    fm = np.asarray(mesh.boundaries[f"crack{index}_minus"], dtype=np.int64)
    if fp.size != fm.size:
        raise GeometryError(f"crack {index}: {fp.size} '+' and {fm.size} '-' facets; the faces do not pair")
    mid = lambda f: mesh.p[:, mesh.facets[:, f]].mean(axis=1)  # noqa: E731
    mp, mm = mid(fp), mid(fm)
    sp_, sm = project_on_polyline(mp, path), project_on_polyline(mm, path)
    op, om = np.argsort(sp_, kind="stable"), np.argsort(sm, kind="stable")
    fp, fm, mp, mm, s = fp[op], fm[om], mp[:, op], mm[:, om], sp_[op]
    size = np.hypot(*np.diff(mesh.p[:, mesh.facets[:, fp]], axis=1)[:, 0]) if fp.size else np.zeros(0)
    if fp.size and np.any(np.hypot(*(mp - mm)) > 1e-6 * size):
        raise GeometryError(f"crack {index}: the '+' and '-' facets do not coincide pairwise")
    if crack is not None:
        iv = crack.free_interval()
        if iv is not None:
            tol = 1e-9 * max(cmesh.cracks[index].length, 1.0)
            keep = (s < iv[0] - tol) | (s > iv[1] + tol)
            fp, fm, s = fp[keep], fm[keep], s[keep]
    return fp, fm, s


class _UnitLaw:
    """Linear law with unit stiffness (``t = delta``): gives the interface 'mass' matrix."""

    name = "unit"

    def initial_state(self, shape=()):
        return {}

    def evaluate(self, delta_n, delta_t, state):
        dn, dt = np.broadcast_arrays(np.asarray(delta_n, float), np.asarray(delta_t, float))
        D = np.zeros((2, 2) + dn.shape)
        D[0, 0] = D[1, 1] = 1.0
        return dn, dt, D, {}

    def dissipated_energy(self, state):
        return 0.0

    def damage(self, state):
        return 0.0

    def is_broken(self, state):
        return False


class _SecantLaw:
    """A law's tractions with its secant tangent (the unloading tangent of the trial history)."""

    def __init__(self, law: Any):
        self.law = law
        self.name = getattr(law, "name", "law")

    def evaluate(self, delta_n, delta_t, state):
        t_n, t_t, _, trial = self.law.evaluate(delta_n, delta_t, state)
        _, _, D, _ = self.law.evaluate(delta_n, delta_t, trial)
        return t_n, t_t, D, trial

    def __getattr__(self, key):
        return getattr(self.law, key)


class CohesiveModel:
    """Linear elastic bulk with cohesive interfaces: residual, tangent, loads and energies.

    Parameters
    ----------
    cmesh : CrackMesh
        The mesh (crack faces opened; see :func:`crackkit.mesh.build_mesh`).
    material : LinearElastic
        Bulk material (small strain).
    law : cohesive law
        Traction-separation law of every interface.
    cracks : sequence of CohesiveCrack
        One per crack of ``cmesh``, telling which faces are cohesive.
    bcs : list
        ``Displacement`` (values at load parameter 1), ``Traction`` and
        ``PointForce`` (dead loads at load parameter 1).
    thickness : float
        Out-of-plane thickness (forces and energies are per the whole width).
    order : {1, 2}
        Bulk interpolation (and interface order).
    quadrature : str
        Interface quadrature (default Lobatto: nodal integration).
    viscosity : float
        Viscous regularisation ``eta`` (traction x pseudo-time / opening), >= 0.
    """

    symmetric_tangent = True
    #: ``residual_and_tangent(..., tangent="secant")`` gives the secant tangent (for cycling iterations)
    supports_secant_tangent = True

    def __init__(self, cmesh: CrackMesh, material: Any, law: Any, cracks: Sequence[CohesiveCrack], bcs: list,
                 *, thickness: float = 1.0, order: int = 2, quadrature: str = "lobatto", viscosity: float = 0.0):
        self.cmesh = cmesh
        self.material = material.linearized()
        self.law = law
        self.cracks = list(cracks)
        if len(self.cracks) != len(cmesh.cracks):
            raise ParameterError("cracks", len(self.cracks), f"one CohesiveCrack per mesh crack ({len(cmesh.cracks)})")
        self.thickness = number("thickness", thickness, gt=0.0)
        self.viscosity = number("viscosity", viscosity, ge=0.0)
        self.bcs = list(bcs)
        self.basis = displacement_basis(cmesh.mesh, order)
        self.ndofs = int(self.basis.N)
        Kb = (stiffness(self.basis, self.material) * self.thickness).tocsr()
        Kb.sum_duplicates()
        Kb.sort_indices()
        self.K_bulk = Kb
        self.f_ext = load_vector(self.basis, cmesh, self.bcs) * self.thickness
        if any(isinstance(bc, Displacement) for bc in self.bcs):
            self.fixed, self.fixed_values = dirichlet(self.basis, cmesh, self.bcs)
        else:
            self.fixed, self.fixed_values = np.zeros(0, np.int64), np.zeros(0)
        self.interfaces: list[CohesiveInterface | None] = []
        self.arclength: list[np.ndarray | None] = []
        for i, c in enumerate(self.cracks):
            fp, fm, _ = crack_face_pairs(cmesh, i, c)
            if fp.size == 0:
                self.interfaces.append(None)
                self.arclength.append(None)
                continue
            ci = CohesiveInterface.from_skfem(self.basis, fp, fm, law, quadrature=quadrature,
                                              thickness=self.thickness)
            self.interfaces.append(ci)
            self.arclength.append(ci.quadrature_arclength(cmesh.cracks[i].points.T))
        self.symmetric_tangent = self._law_is_symmetric(law)
        self._build_pattern()

    # -- setup ------------------------------------------------------------------------
    @staticmethod
    def _law_is_symmetric(law: Any) -> bool:
        return isinstance(law, UncoupledLaw)

    @property
    def active(self) -> list[tuple[int, CohesiveInterface]]:
        """``(crack index, interface)`` of the cracks that have cohesive faces."""
        return [(i, ci) for i, ci in enumerate(self.interfaces) if ci is not None]

    def _build_pattern(self) -> None:
        N = self.ndofs
        Kb = self.K_bulk
        rows = [np.repeat(np.arange(N), np.diff(Kb.indptr))]
        cols = [Kb.indices.astype(np.int64)]
        for _, ci in self.active:
            rows.append(ci.rows)
            cols.append(ci.cols)
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        P = sp.csr_matrix((np.ones(r.size), (r, c)), shape=(N, N))
        P.sum_duplicates()
        P.sort_indices()
        self._indptr, self._indices = P.indptr, P.indices
        keys = np.repeat(np.arange(N, dtype=np.int64), np.diff(P.indptr)) * N + P.indices
        self._nnz = keys.size
        pos_b = np.searchsorted(keys, rows[0] * N + cols[0])
        self._base = np.bincount(pos_b, weights=Kb.data, minlength=self._nnz)
        self._pos = {}
        self._mass = {}
        for i, ci in self.active:
            pos = np.searchsorted(keys, ci.rows.astype(np.int64) * N + ci.cols)
            self._pos[i] = pos
        if self.viscosity > 0.0:
            self._build_mass()

    def _build_mass(self) -> None:
        """Interface 'mass' matrices ``int B^T B dS`` (in the fixed pattern), for the viscous term."""
        N = self.ndofs
        for i, ci in self.active:
            unit = CohesiveInterface(ci.X, ci.dofs_plus, ci.dofs_minus, _UnitLaw(), ndofs=N,
                                     quadrature=ci.quadrature, n_points=ci.nqp, thickness=ci.thickness)
            _, Me, _ = unit.assemble_local(np.zeros(N), {})
            M = np.bincount(self._pos[i], weights=Me.ravel(), minlength=self._nnz)
            self._mass[i] = sp.csr_matrix((M, self._indices, self._indptr), shape=(N, N))

    def set_viscosity(self, eta: float) -> None:
        """Change the viscous regularisation ``eta`` (e.g. to stabilise a few increments)."""
        self.viscosity = number("viscosity", eta, ge=0.0)
        if self.viscosity > 0.0 and not self._mass:
            self._build_mass()

    def initial_state(self) -> State:
        """Virgin history of every interface."""
        return tuple(ci.law.initial_state((ci.nseg, ci.nqp)) if ci is not None else {} for ci in self.interfaces)

    def committed_state(self) -> State:
        """The interfaces' committed histories."""
        return tuple(ci.state if ci is not None else {} for ci in self.interfaces)

    def commit(self, state: State) -> State:
        """Store a converged history in the interfaces; returns it."""
        for ci, st in zip(self.interfaces, state):
            if ci is not None:
                ci.commit(st)
        return self.committed_state()

    # -- the solver's interface ------------------------------------------------------
    def residual_and_tangent(self, u: np.ndarray, state: State, increment: Any = None, tangent: bool = True):
        """Internal force, tangent (fixed pattern) and trial history at ``u``.

        ``increment`` (:class:`crackkit.nonlinear.Increment`) supplies the
        pseudo-time step and the converged displacement for the viscous term.
        ``tangent``: True (consistent), False (none) or ``"secant"`` (the laws'
        secant: every point on its unloading line through the trial history;
        symmetric positive definite in tension).
        """
        u = np.asarray(u, dtype=float)
        r = self.K_bulk @ u
        secant = tangent == "secant"
        tangent = bool(tangent)
        data = self._base.copy() if tangent else None
        trial = []
        for i, ci in enumerate(self.interfaces):
            if ci is None:
                trial.append({})
                continue
            if secant:
                law = ci.law
                ci.law = _SecantLaw(law)
                try:
                    f, Ke, new = ci.assemble_local(u, state[i], tangent=True)
                finally:
                    ci.law = law
            else:
                f, Ke, new = ci.assemble_local(u, state[i], tangent=tangent)
            r += f
            if tangent:
                data += np.bincount(self._pos[i], weights=Ke.ravel(), minlength=self._nnz)
            trial.append(new)
        k = self._viscous_factor(increment)
        if k > 0.0:
            du = u - increment.u0
            for i, M in self._mass.items():
                r += k * (M @ du)
                if tangent:
                    data += k * M.data
        K = sp.csr_matrix((data, self._indices, self._indptr), shape=(self.ndofs, self.ndofs)) if tangent else None
        return r, K, tuple(trial)

    def _viscous_factor(self, increment: Any) -> float:
        if self.viscosity <= 0.0 or increment is None:
            return 0.0
        dt = abs(float(increment.dt))
        return self.viscosity / dt if dt > 0.0 else 0.0

    def viscous_dissipation(self, u: np.ndarray, u0: np.ndarray, dt: float) -> float:
        """Energy the viscous term dissipates over an increment (backward Euler, exact)."""
        if self.viscosity <= 0.0 or dt == 0.0:
            return 0.0
        du = np.asarray(u) - np.asarray(u0)
        return float(sum(du @ (M @ du) for M in self._mass.values()) * self.viscosity / abs(dt))

    # -- loads and measures ---------------------------------------------------------
    def dofs(self, where: str, comp: int) -> np.ndarray:
        """DOFs of component ``comp`` on a named boundary or point."""
        return where_dofs(self.basis, self.cmesh, where, comp)

    # -- energies ------------------------------------------------------------------
    def strain_energy(self, u: np.ndarray) -> float:
        """``U_S = u . K u / 2`` (whole width)."""
        return 0.5 * float(u @ (self.K_bulk @ u))

    def dissipated_energy(self, state: State | None = None) -> float:
        """``U_G``: energy dissipated by the cohesive law so far."""
        state = self.committed_state() if state is None else state
        return float(sum(ci.dissipated_energy(state[i]) for i, ci in self.active))

    def cohesive_elastic_energy(self, u: np.ndarray, state: State | None = None) -> float:
        """Recoverable energy of the interfaces, ``sum w (t . delta) / 2``."""
        state = self.committed_state() if state is None else state
        total = 0.0
        for i, ci in self.active:
            lr = ci.local_response(u, state[i])
            total += float(np.sum(ci.weights * 0.5 * (lr["t_n"] * lr["delta_n"] + lr["t_t"] * lr["delta_t"])))
        return total

    def energies(self, u: np.ndarray, state: State | None = None) -> dict[str, float]:
        """``U_S``, ``U_G`` and ``U_coh`` at a converged ``(u, state)``."""
        return {"U_S": self.strain_energy(u), "U_G": self.dissipated_energy(state),
                "U_coh": self.cohesive_elastic_energy(u, state)}

    # -- damage along the paths -----------------------------------------------------
    def damage_profile(self, index: int, state: State | None = None) -> dict[str, np.ndarray] | None:
        """Arc length, damage, broken flags and positions of crack ``index``'s cohesive points."""
        ci = self.interfaces[index]
        if ci is None:
            return None
        st = ci.state if state is None else state[index]
        return {"s": self.arclength[index].ravel(), "damage": ci.damage(st).ravel(),
                "broken": ci.is_broken(st).ravel(), "xy": ci.quadrature_points().reshape(2, -1),
                "weights": ci.weights.ravel(),
                "dissipated": (ci.law.dissipated_energy(st) * np.ones_like(ci.weights)).ravel()}

    def stress(self, u: np.ndarray) -> np.ndarray:
        """Vertex stresses (sxx, syy, sxy), the nodal averages of :func:`crackkit.fem.fields.nodal_stress`."""
        return nodal_stress(self.basis, u, self.material)

    def describe(self) -> dict:
        """Sizes for summaries."""
        return {"dofs": self.ndofs, "elements": int(self.cmesh.mesh.t.shape[1]),
                "cohesive_segments": int(sum(ci.nseg for _, ci in self.active)),
                "nnz": int(self._nnz), "viscosity": self.viscosity}
