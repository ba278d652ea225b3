"""What one Newton needs of a model: the :class:`NonlinearModel` protocol and its optional hooks.

A model is the discretised physics (a continuum body, a cohesive model, a
contact system); the Newton of :mod:`crackkit.nonlinear.newton` and the load
stepper of :mod:`crackkit.nonlinear.stepping` know nothing else of it.

Required
--------
``ndofs``
    Number of unknowns.
``residual_and_tangent(x, state, *, increment, tangent) -> (r, K, trial)``
    The internal force ``r`` at ``x`` (the Newton subtracts the scaled dead
    load), the tangent ``K = dr/dx`` (sparse; ``None`` allowed when
    ``tangent`` is False) and the trial history ``trial`` for ``x`` starting
    from the **converged** history ``state`` (not modified). ``increment`` (an
    :class:`Increment`: the load parameters ``t0 -> t1`` and the converged
    start) serves rate terms; ``tangent`` is True, False (line searches: the
    residual only) or ``"secant"`` (see ``supports_secant_tangent``). Both
    keywords are optional in the signature: a model that does not declare them
    is called without them.

The prescribed DOFs and the dead load are given to the Newton with the model
(``fixed_dofs``, ``fixed_values``, ``f_ext``, scaled by the load parameter:
:class:`crackkit.nonlinear.NewtonSolver`); the free-DOF reduction of the
tangent is the Newton's (:class:`crackkit.nonlinear.factor.Reducer`).

Optional (looked up with ``getattr``; a model without them behaves as stated)
--------------------------------------------------------------------------------
``symmetric_tangent`` : bool, default True
    Selects the factorisation.
``supports_secant_tangent`` : bool, default False
    The model returns a symmetric positive definite secant tangent for
    ``tangent="secant"``: the Newton switches to it once the iterations cycle.
``reference_forces(trial) -> (primary, secondary)``
    Force scales of the convergence test beyond the dead load and the
    reactions (e.g. the absolute assembly of the element forces, the round-off
    floor of a nearly incompressible body; the scale of the pressure equations).
``secondary_dofs`` : array of int
    DOFs tested against the ``secondary`` scale (e.g. the pressures of a u-p
    formulation); the others against the ``primary`` one.
``commit(trial)``
    Turns a converged trial history into the committed one (the stepper calls it).
``snapshot() / restore(snap)``
    History kept on the model itself (contact friction anchors): the stepper
    takes a snapshot before an increment and restores it on a cut-back.
``freeze_events(frozen: bool)`` and ``events(trial) -> int``
    Event control (contact: the active set and stick/slip; cohesive:
    loading/unloading). ``events`` counts the switches the last evaluation
    made; ``freeze_events(True)`` keeps the current set for the following
    evaluations (the model's own hysteresis band decides what a switch is),
    ``freeze_events(False)`` releases it. See
    :class:`crackkit.nonlinear.options.NewtonOptions` ``freeze_after``.
``needs_augmentation() -> bool`` and ``augment()``
    An outer (augmented-Lagrangian, Uzawa) loop: once an iterate is nearly in
    equilibrium at the present multipliers, the Newton asks
    ``needs_augmentation()`` (a constraint still violated beyond its
    tolerance) and, if so, calls ``augment()`` (update the multipliers kept on
    the model), evaluates the same state again and iterates on with a fresh
    budget (``NewtonOptions`` ``max_augment``, ``augment_rtol``). Both or none.
``tangent_symmetric(trial) -> bool``
    Whether the tangent of the evaluation that returned ``trial`` is
    symmetric, for a model whose symmetry changes from one evaluation to the
    next (contact with friction); overrides ``symmetric_tangent``.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass
from typing import Any, Callable, Protocol, runtime_checkable

import numpy as np

__all__ = ["Increment", "NonlinearModel", "Committing", "Snapshotting", "EventControlled",
           "ReferenceForces", "Augmented", "accepts"]


@dataclass(frozen=True)
class Increment:
    """A load increment from ``lam0`` (converged) to ``lam1``.

    Attributes
    ----------
    lam0, lam1 : float
        Load parameters (the pseudo-time) at the start and at the end.
    u0 : ndarray
        The converged solution at ``lam0``.
    """

    lam0: float
    lam1: float
    u0: np.ndarray

    @property
    def dlam(self) -> float:
        """Load-parameter increment."""
        return self.lam1 - self.lam0

    @property
    def dt(self) -> float:
        """Pseudo-time increment (the load parameter is the pseudo-time)."""
        return self.lam1 - self.lam0


@runtime_checkable
class NonlinearModel(Protocol):
    """The required part of a model solved by the one Newton (see the module documentation)."""

    ndofs: int

    def residual_and_tangent(self, x: np.ndarray, state: Any, **kwargs: Any) -> tuple[np.ndarray, Any, Any]:
        """Internal force, tangent and trial history at ``x`` from the converged ``state``."""
        ...


@runtime_checkable
class Committing(Protocol):
    """A model whose converged trial history is turned into the committed one."""

    def commit(self, trial: Any) -> Any:
        """The committed history of a converged trial history."""
        ...


@runtime_checkable
class Snapshotting(Protocol):
    """A model that keeps history on itself, saved and restored around an increment."""

    def snapshot(self) -> Any:
        """A copy of the history kept on the model."""
        ...

    def restore(self, snap: Any) -> None:
        """Put back a :meth:`snapshot`."""
        ...


@runtime_checkable
class EventControlled(Protocol):
    """A model with discrete switches (active set, stick/slip) that the Newton may freeze."""

    def freeze_events(self, frozen: bool) -> None:
        """Keep (True) or release (False) the current set of switches."""
        ...

    def events(self, trial: Any) -> int:
        """Number of switches made by the evaluation that returned ``trial``."""
        ...


@runtime_checkable
class ReferenceForces(Protocol):
    """A model that supplies force scales of the convergence test."""

    def reference_forces(self, trial: Any) -> tuple[float, float]:
        """``(primary, secondary)`` force scales at the evaluation that returned ``trial``."""
        ...


@runtime_checkable
class Augmented(Protocol):
    """A model with an outer multiplier loop (augmented Lagrangian) driven by the Newton."""

    def needs_augmentation(self) -> bool:
        """Whether a constraint is still violated beyond its tolerance at the last evaluation."""
        ...

    def augment(self) -> None:
        """Update the multipliers (Uzawa) from the last evaluation."""
        ...


def accepts(fn: Callable, name: str) -> bool:
    """Whether ``fn`` takes the keyword ``name`` (or any keyword)."""
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False
    return name in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())
