"""The one nonlinear layer: one Newton and one load stepper over one model protocol.

:mod:`~crackkit.nonlinear.protocol` says what a model provides
(:class:`NonlinearModel` and the optional hooks: secant tangent, reference
forces, commit, snapshot/restore, event control, augmentation); :mod:`~crackkit.nonlinear.newton`
is the Newton of one increment (line search, residual and energy-norm
convergence test, backtracking, cycling fallback, event control and the
acceptance of a stalled state, the augmented-Lagrangian outer loop, the kept PARDISO
factorisation); :mod:`~crackkit.nonlinear.stepping` is the load stepper
(cut-back, regrowth, event location, jumps over local limit points).
The continuum (:func:`crackkit.continuum.newton.solve`), the cohesive
analysis and the contact Newton (:func:`crackkit.contact.solver.newton`) run on it.
"""
from __future__ import annotations

from .factor import KeptFactorization, Reducer
from .newton import Newton
from .options import (FAILURE_REASONS, LINE_SEARCHES, ROUNDOFF, THAW_RULES, TOLERANCES, NewtonOptions,
                      NonlinearSolverError, RunResult, StepResult)
from .protocol import Increment, NonlinearModel
from .stepping import NewtonSolver

__all__ = ["FAILURE_REASONS", "LINE_SEARCHES", "ROUNDOFF", "THAW_RULES", "TOLERANCES", "Increment", "KeptFactorization",
           "Newton", "NewtonOptions", "NewtonSolver", "NonlinearModel", "NonlinearSolverError", "Reducer", "RunResult",
           "StepResult"]
