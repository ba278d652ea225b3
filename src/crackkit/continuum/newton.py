"""Newton-Raphson with load stepping and automatic cut-back for :class:`ContinuumModel`.

The iteration is the one Newton of :mod:`crackkit.nonlinear` (the kept,
refactorised factorisation; the stepper's cut-back and regrowth): the
:class:`ContinuumSystem` adapter presents a :class:`ContinuumModel` as a
:class:`~crackkit.nonlinear.protocol.NonlinearModel` (the pressures as the
secondary DOFs with their own force scale, the absolute assembly of the element
forces as the reference force of the displacement equations), and
:func:`solve` keeps its former settings and result.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from ..linalg import factorize
from ..nonlinear import NewtonOptions, NewtonSolver, NonlinearSolverError, StepResult
from ..validate import integer, number
from .model import ContinuumModel

__all__ = ["solve", "ContinuumResult", "ContinuumSystem", "linear_solve"]


def linear_solve(A: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` with a sparse direct solver.

    Uses :func:`crackkit.linalg.factorize` (``backend="auto"``), else SuperLU.
    Works for the symmetric indefinite saddle-point systems of the mixed
    formulation.
    """
    try:
        fac = factorize(A, backend="auto", symmetric=True)  # hyperelastic tangents are symmetric
    except (NotImplementedError, AttributeError, TypeError):
        fac = None
    if fac is not None:
        x = np.asarray(fac.solve(b), dtype=float)
    else:
        try:
            x = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD").solve(b)
        except RuntimeError as exc:  # "Factor is exactly singular"
            raise SolverError(f"the tangent matrix is singular ({exc}); is the body fixed "
                              "against rigid motion?") from None
    if not np.all(np.isfinite(x)):
        raise SolverError("the linear solve produced non-finite values (singular tangent?)")
    return x


class ContinuumSystem:
    """A :class:`ContinuumModel` as a :class:`~crackkit.nonlinear.protocol.NonlinearModel`.

    Parameters
    ----------
    model : ContinuumModel
        The body; it has no history (``state`` is ignored, the trial history
        is the assembly's ``info``).
    """

    symmetric_tangent = True

    def __init__(self, model: ContinuumModel) -> None:
        self.model = model
        self.ndofs = int(model.ndofs)
        #: the pressures (mixed formulation), tested against their own scale ``ref_p``
        self.secondary_dofs = np.arange(model.n_u, self.ndofs)

    def residual_and_tangent(self, x: np.ndarray, state: Any, *, tangent: bool | str = True) -> tuple:
        """Internal force, tangent and the assembly's reference magnitudes (``info``) at ``x``."""
        r, K, info = self.model.assemble(x, tangent=tangent is not False)
        return r, K, info

    def reference_forces(self, info: dict) -> tuple[float, float]:
        """``(ref_u, ref_p)``: the absolute assembly of the element forces and the pressure-equation scale."""
        return float(info.get("ref_u", 0.0)), float(max(info.get("ref_p", 0.0), 1e-300))


@dataclass
class ContinuumResult:
    """Outcome of :func:`solve`.

    Attributes
    ----------
    x : numpy.ndarray
        All unknowns: displacement (interleaved, ``n_u``) then pressure.
    formulation : str
        ``"displacement"`` or ``"mixed"`` (the one actually used).
    large_deformation : bool
        Finite-strain kinematics used.
    dofs : int
        Number of unknowns (displacement + pressure).
    load_factors : list of float
        Converged load factors, starting with 0.
    iterations : list of int
        Newton iterations of each converged increment.
    cutbacks : int
        Number of increments that failed and were halved.
    history : list of numpy.ndarray
        The solution at each converged load factor (if recorded).
    reactions : list of numpy.ndarray
        Internal forces at the prescribed dofs at each converged load factor.
    strain_energy : float
        Stored energy at the end.
    notes : list of str
        Choices and substitutions made.
    """

    model: ContinuumModel
    x: np.ndarray
    formulation: str
    large_deformation: bool
    dofs: int
    load_factors: list[float] = field(default_factory=list)
    iterations: list[int] = field(default_factory=list)
    cutbacks: int = 0
    history: list[np.ndarray] = field(default_factory=list)
    reactions: list[np.ndarray] = field(default_factory=list)
    strain_energy: float = 0.0
    notes: list[str] = field(default_factory=list)

    @property
    def u(self) -> np.ndarray:
        """Displacement dofs (interleaved ``u_x, u_y``)."""
        return self.x[: self.model.n_u]

    @property
    def p(self) -> np.ndarray | None:
        """Pressure dofs (mixed formulation) or None."""
        return self.x[self.model.n_u:] if self.model.mixed else None

    def displacement_at(self, points: Any) -> np.ndarray:
        """Displacement at reference points (2, n)."""
        return self.model.displacement_at(self.x, points)

    def external_work(self) -> float:
        """Work of the dead loads and the prescribed displacements, trapezoidal in the steps.

        Needs the recorded history; exact up to the trapezoidal rule over the
        load increments.
        """
        if len(self.history) != len(self.load_factors):
            raise SolverError("external_work needs solve(..., record=True)")
        m = self.model
        dofs, _ = m.prescribed()
        W = 0.0
        for k in range(1, len(self.history)):
            du = self.history[k] - self.history[k - 1]
            lam = 0.5 * (self.load_factors[k] + self.load_factors[k - 1])
            W += lam * float(m.f_ext @ du)
            if dofs.size:
                W += 0.5 * float((self.reactions[k] + self.reactions[k - 1]) @ du[dofs])
        return W


def solve(model: ContinuumModel, *, steps: int = 1, max_iter: int = 25, rtol: float = 1e-9,
          atol: float = 1e-13, min_increment: float = 1e-4, grow: bool = True,
          record: bool = False) -> ContinuumResult:
    """Solve for equilibrium at load factor 1 with Newton-Raphson.

    The dead loads (``model.f_ext``) and prescribed displacements are scaled
    by a load factor going from 0 to 1 in ``steps`` equal increments. An
    increment whose Newton iterations fail (no convergence in ``max_iter``,
    a non-finite value, an inverted element, a singular tangent) is undone and
    halved, down to ``min_increment``; after two easy increments (six
    iterations or fewer) the increment grows again by 1.5 (not beyond the
    initial one) if ``grow``. The iteration is the one Newton of
    :mod:`crackkit.nonlinear` (no line search; the factorisation's analysis is
    reused over the run).

    Parameters
    ----------
    model : ContinuumModel
        The discretised body with its loads and constraints.
    steps : int
        Initial number of equal load increments.
    max_iter : int
        Newton iterations per increment.
    rtol, atol : float
        Convergence when the free-dof residual norm is below
        ``rtol * max(|f_ext|, |f_int|_abs) + atol``, where ``|f_int|_abs``
        assembles the absolute element contributions (the round-off floor, which
        matters for the ill-conditioned displacement formulation at nu -> 1/2),
        and, mixed, the pressure residual is below ``rtol`` times its scale plus ``atol``.
    min_increment : float
        Smallest load-factor increment before giving up.
    grow : bool
        Let the increment grow back after cut-backs.
    record : bool
        Keep the solution at every converged load factor (for work integrals).

    Returns
    -------
    ContinuumResult

    Raises
    ------
    SolverError
        When the increment falls below ``min_increment``.
    """
    steps = integer("steps", steps, ge=1)
    max_iter = integer("max_iter", max_iter, ge=1)
    rtol = number("rtol", rtol, gt=0.0)
    atol = number("atol", atol, ge=0.0)
    min_increment = number("min_increment", min_increment, gt=0.0)
    fixed, fixed_vals = model.prescribed()
    d0 = 1.0 / steps
    options = NewtonOptions(max_iter=max_iter, rtol=rtol, atol=atol, line_search="none", energy_test=False,
                            divergence=1e300, initial_increment=d0, max_increment=d0,
                            min_increment=min(min_increment, d0), cutback=0.5, grow=1.5 if grow else 1.0,
                            easy_iterations=6, easy_streak=2, end_snap=1e-12)
    newton = NewtonSolver(ContinuumSystem(model), fixed, fixed_vals, model.f_ext, options)
    order = np.searchsorted(newton.fixed, np.asarray(fixed, dtype=np.int64))  # back to model.prescribed()

    x = np.zeros(model.ndofs)
    res = ContinuumResult(model=model, x=x, formulation=model.formulation,
                          large_deformation=model.large_deformation, dofs=model.ndofs,
                          notes=list(model.notes))
    res.load_factors.append(0.0)
    if record:
        res.history.append(x.copy())
        res.reactions.append(np.zeros(order.size))

    def converged(step: StepResult) -> None:
        res.load_factors.append(step.lam1)
        res.iterations.append(step.iterations)
        if record:
            res.history.append(step.u.copy())
            # the internal forces at the prescribed dofs: residual plus the dead load there
            res.reactions.append((step.reactions + step.lam1 * newton.f_ext[newton.fixed])[order])

    try:
        run = newton.run(x, None, 1.0, on_converged=converged)
    except NonlinearSolverError as err:
        last = err.last
        res.cutbacks = err.result.cutbacks  # type: ignore[attr-defined]
        raise SolverError(
            f"Newton failed at load factor {last.lam1:.6g} (from {last.lam0:.6g}): {last.message}; the "
            f"increment fell below min_increment={min_increment:g} after {res.cutbacks} "
            "cut-backs") from None
    res.cutbacks = run.cutbacks
    res.x = run.u
    res.strain_energy = model.energy(run.u)
    return res
