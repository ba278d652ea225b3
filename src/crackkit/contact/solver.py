"""Quasi-static stepping of a multi-body contact model: Newton with line search and cut-back.

The Newton is the one of :mod:`crackkit.nonlinear` (:class:`crackkit.nonlinear.Newton`):
:func:`newton` runs it on the model at the time of the step (``_AtTime``, a
:class:`~crackkit.nonlinear.NonlinearModel`) with the settings of
:func:`newton_options`, which turn on the mechanisms described here; it and
one increment with its fallbacks, :func:`increment`, are in
:mod:`~crackkit.contact.equilibrium` (importable from here). The load
stepping is the one stepper of :mod:`crackkit.nonlinear`
(:class:`crackkit.nonlinear.LoadStepper`): :func:`solve` runs it over
:class:`ContactIncrements` (the increments from the secant prediction) with
the contact's event control (``accept``: a :class:`~crackkit.nonlinear.Redo`
on a first touch or a stick-slip transition), the seating nodes (``nodes``)
and the energy bookkeeping of every converged state (``on_converged``: the
:class:`~crackkit.contact.energy.WorkBook`, the step records).

Each step goes from ``t`` to ``t + dt``: the prescribed displacements and the
loads take their values at the new time, the contact search is redone on every
Newton iteration (large sliding), and the tangent is the bodies' block matrix
plus the consistent contact/friction tangent (non-symmetric with friction:
the linear solver is told so). The active set is free to change between
iterations; a backtracking line search on the residual norm (at most three
halvings, taken only when the residual grew) keeps active-set flips from
stalling the iteration, and when the iterates orbit a kink of the residual
(the best residual has not halved over three iterations: a point flipping
between stick and slip, or open and closed) every further step takes the
first of the lengths 1, 1/2, 1/4, 1/8 that lowers the residual. A step that fails (no convergence in ``max_iter``, an
inverted element, a singular matrix) is undone (displacements and friction
history) and retried with half the increment, down to ``dt_min``; the
increment grows back after easy steps.

At every converged step the friction history is committed (anchors moved by
the plastic slip, dissipation ``U_f`` accumulated), and so is the history of
the cohesive interfaces of the bodies (:mod:`crackkit.contact.cohesive`), and
the energy balance ``W_ext = U_S + U_coh + U_G + U_f`` is evaluated
(``U_coh``, ``U_G``: recoverable and dissipated cohesive energy, zero without
interfaces), with ``W_ext`` the work of the dead
loads, of the reactions at prescribed dofs and of the contact forces on moving
rigid surfaces (trapezoidal in time) and ``U_S`` the strain energy of the
bodies plus the penalty energy stored in the contact layer.

The model (:class:`PairSpec`, :class:`ContactSetup`, :class:`ContactModel`) is
in :mod:`~crackkit.contact.model`, the step records (:class:`StepRecord`,
:class:`ContactResult`) and the energy book (:class:`~crackkit.contact.energy.WorkBook`,
shared with the contact-growth analysis) in :mod:`~crackkit.contact.energy`;
the records and the model are importable from here as before.
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable

import numpy as np

from ..errors import ParameterError
from ..nonlinear import LoadStepper, NewtonOptions, NonlinearSolverError, Redo, StepResult
from .energy import ContactResult, StepRecord, WorkBook, _reactions
from .equilibrium import (FREEZE_RETRY, GUESS_ITER, _AtTime, _failed, _solve_free, increment,  # noqa: F401
                          newton, newton_options)
from .model import ContactModel, ContactSetup, PairSpec, _modulus  # noqa: F401 (re-exported)
from .segment import ContactPair, assemble_pairs  # noqa: F401 (re-exported)

__all__ = ["PairSpec", "ContactSetup", "ContactModel", "StepRecord", "ContactResult", "ContactIncrements",
           "event_jump", "increment", "newton", "newton_options", "solve", "stepping_options"]


class ContactIncrements:
    """The increments of a contact run, for :class:`crackkit.nonlinear.LoadStepper`.

    One increment is :func:`increment` from the converged state of the energy
    book (``book.x`` at ``book.t``), first from the secant extrapolation of
    the book's last two converged states (``predictor``, when the increment
    is at most :data:`MAX_SECANT_FACTOR` times the last; with
    ``multipliers``, the multipliers of augmented-Lagrangian pairs follow the
    same secant: :meth:`converged` keeps the last two).

    Parameters
    ----------
    book : WorkBook
        The energy book of the run (its model is the model stepped).
    max_iter, rtol, backend, freeze_after
        Newton controls of :func:`increment`.
    predictor : bool
        Start from the secant extrapolation (retried from the last state if it fails).
    multipliers : bool
        Extrapolate the multipliers too.

    Attributes
    ----------
    started : float
        ``time.perf_counter()`` at the start of the last increment (the wall time of a step).
    """

    def __init__(self, book: WorkBook, *, max_iter: int = 30, rtol: float = 1e-8, backend: str = "auto",
                 freeze_after: int | None = None, predictor: bool = True, multipliers: bool = True) -> None:
        self.book = book
        self.max_iter, self.rtol, self.backend, self.freeze_after = max_iter, rtol, backend, freeze_after
        self.predictor, self.multipliers = predictor, multipliers
        self.started = 0.0
        self._lam: list | None = None       # multipliers of the last converged state
        self._lam_prev: list | None = None  # and of the one before

    def solve_increment(self, u: Any, state: Any, lam0: float, lam1: float, snapshot: Any) -> StepResult:
        """:func:`increment` to ``t = lam1`` from the book's converged state (``u``), restoring ``snapshot``."""
        self.started = time.perf_counter()
        book = self.book
        model = book.model
        guess = None
        factor = (lam1 - book.t) / (book.t - book.t_prev) if book.x_prev is not None and book.t > book.t_prev \
            else math.inf
        if self.predictor and factor <= MAX_SECANT_FACTOR:
            # secant predictor: extrapolate the last increment (steady sliding converges at once)
            guess = book.x + factor * (book.x - book.x_prev)
            if self.multipliers and self._lam_prev is not None:  # the multipliers follow the same secant
                model.predict_multipliers(self._lam_prev, self._lam, factor)
        ok, x, its, hist, why = increment(model, book.x, lam1, snapshot, guess=guess, max_iter=self.max_iter,
                                          rtol=self.rtol, backend=self.backend, freeze_after=self.freeze_after)
        return StepResult(ok, x, None, lam0, lam1, iterations=its, reason="" if ok else model.newton_reason,
                          message=why, residuals=hist)

    def converged(self) -> None:
        """Keep the multipliers of the state just booked (for the next prediction)."""
        self._lam_prev, self._lam = self._lam, self.book.model.multipliers()


#: the secant predictor extrapolates at most this many times the last increment (one shortened by an
#: event location predicts nothing about the full increment after it: start from the converged state)
MAX_SECANT_FACTOR = 2.5


def stepping_options(t_end: float, steps: int, dt_min: float | None = None) -> NewtonOptions:
    """The settings of :class:`crackkit.nonlinear.LoadStepper` of a contact schedule ``0 -> t_end`` in ``steps``.

    Returns
    -------
    NewtonOptions
        Increments ``dt0 = t_end / steps`` (the first and the largest), halved
        on failure down to ``dt_min`` (default ``dt0 / 64``), grown by 1.5
        after two increments in a row of at most ten iterations; a target
        within ``1e-9 dt0`` of the end is the end, the run ends within
        ``1e-12 t_end`` of it.
    """
    dt0 = t_end / steps
    dt_min = dt0 / 64 if dt_min is None else dt_min
    return NewtonOptions(initial_increment=dt0, min_increment=min(dt_min, dt0), max_increment=dt0, cutback=0.5,
                         grow=1.5, easy_iterations=10, easy_streak=2, end_snap=1e-9 * dt0,
                         end_tolerance=1e-12 * t_end)


def event_jump(pairs: list, forces: dict, before: dict) -> float:
    """The event measure of a step: ``inf`` if a pair first touches, else the largest change of a
    frictional pair's slipping fraction of its active points (``forces``, ``before``: the pair
    resultants after and before the step)."""
    jump = 0.0
    for pr in pairs:
        a, b_ = forces[pr.name], before[pr.name]
        if b_["active"] == 0 and a["active"] > 0:
            jump = np.inf  # first touch inside the step: resolve the onset in time
        if pr.mu > 0:
            fa = a["slipping"] / max(a["active"], 1)
            fb = b_["slipping"] / max(b_["active"], 1)
            jump = max(jump, abs(fa - fb))
    return jump


def solve(model: ContactModel, *, t_end: float = 1.0, steps: int = 10, max_iter: int = 30, rtol: float = 1e-8,
          dt_min: float | None = None, backend: str = "auto", on_step: Callable | None = None,
          progress: Callable | None = None, x0: np.ndarray | None = None,
          event_fraction: float | None = 0.25, event_min: float = 1.0 / 16,
          predictor: bool = True, seat_substeps: int = 0, freeze_after: int | None = None) -> ContactResult:
    """Run the schedule ``0 -> t_end`` in ``steps`` increments (cut back on failure).

    The one load stepper (:class:`crackkit.nonlinear.LoadStepper`, settings
    :func:`stepping_options`) over :class:`ContactIncrements`; the event
    control is its ``accept`` callback (a :class:`~crackkit.nonlinear.Redo`,
    not a cut-back), the seating states its ``nodes``, the energy book and the
    step records its ``on_converged`` callback. A run whose increment falls
    below ``dt_min`` returns unconverged with the reason in ``stop_reason``.

    Parameters
    ----------
    model : ContactModel
    t_end : float
    steps : int
    max_iter, rtol : Newton controls.
    dt_min : float, optional
        Smallest increment (default ``t_end / steps / 64``).
    backend : str
        Linear solver back-end.
    on_step : callable, optional
        ``on_step(result, record)`` after each converged step (output writers).
    progress : callable, optional
        ``progress(step, total, message)``.
    event_fraction : float, optional
        Stick-slip event control: a converged step in which the slipping
        fraction of the active points of a frictional pair changes by more than
        this is redone with half the increment (down to ``event_min * t_end /
        steps``), so that the transitions from stick to slip, where the
        response is not smooth in time, are resolved; so is a step in which a
        pair first touches. ``None`` switches it off.
    event_min : float
    predictor : bool
        Start each Newton iteration from the secant extrapolation of the last
        two converged states (retried from the last state if it fails).
    seat_substeps : int
        With seated bodies (held by contact only, loaded from first touch),
        the first step is preceded by this many internal equilibrium states at
        ``dt0 / 2**k`` (``k = seat_substeps .. 1``). They are quadrature nodes
        of the work integral, not steps (not recorded): from first touch the
        load-point displacement grows like ``P (c - ln P)`` (Hertz), whose
        trapezoidal work over one increment from zero is off by
        ``1 / (2 (c - ln P))`` of it, whatever the increment. On the geometric
        nodes, and with the work of the dead loads integrated by the three-point
        rule of :func:`~crackkit.contact.energy._dead_work`, the first step is within a few 0.1 %.
        Friction is committed at every node (they are states of the path).
        Default ``0`` (off): conforming contact (a flat block on a plane) is
        linear from touch and needs none; :class:`ContactSetup` says it.
    freeze_after : int, optional
        Event control of the Newton (:func:`newton`); off by default: at 4 it
        took the wedge-splitting step 2 from 27 to 22 iterations but made the
        default Hertz case cut back (4 -> 15 steps, same final state).
    """
    if steps < 1:
        raise ParameterError("steps", steps, "an integer >= 1")
    dt0 = t_end / steps
    dt_min = dt0 / 64 if dt_min is None else dt_min
    mb = model.mb
    if x0 is None:  # a fresh start: no friction history, no dissipation
        for pr in model.pairs:
            pr.reset()
        for _, ci in mb.interfaces:
            ci.reset()
    x = np.zeros(mb.ndofs) if x0 is None else x0.copy()
    x = model.seat(x, 0.0)
    # equilibrium at t = 0 (initial penetrations): the work integrals start from it. Not for
    # seated bodies: they touch with a negligible force by construction, and pushing them
    # off would leave them free (singular) for the first step.
    if not any(b.seat is not None for b in mb.bodies):
        ok0, x_eq, _, _, _ = newton(model, x, 0.0, max_iter=max_iter, rtol=rtol, backend=backend)
        if ok0:
            x = x_eq
    res = ContactResult(model, x)
    # the state at t = 0 for the work integrals; U0: all stored and dissipated energy at t = 0
    book = WorkBook(model, x, 0.0)
    # internal nodes of the seating step (see ``seat_substeps``)
    inner = [min(dt0, t_end) * 0.5**k for k in range(seat_substeps, 0, -1)] \
        if seat_substeps > 0 and any(b.seat is not None for b in mb.bodies) else []
    if not t_end > 0:
        return res
    incs = ContactIncrements(book, max_iter=max_iter, rtol=rtol, backend=backend, freeze_after=freeze_after,
                             predictor=predictor)
    stepper = LoadStepper(incs, stepping_options(t_end, steps, dt_min), model)
    run = _Run(res, incs, stepper, dt0, steps, event_fraction, event_min, bool(inner), on_step, progress)
    try:
        stepper.run(x, None, t_end, nodes=inner, accept=run.accept, on_converged=run.on_converged,
                    keep_steps=False)
    except NonlinearSolverError as err:
        if err.reason != "min-increment":
            raise
        res.converged = False
        res.stop_reason = (f"step to t={err.last.lam1:.6g} failed ({err.last.message}); "
                           f"increment below dt_min={dt_min:.3g}")
    res.cutbacks = stepper.result.cutbacks
    return res


class _Run:
    """The callbacks of :func:`solve`'s stepper: event control and the bookkeeping of a converged state."""

    def __init__(self, res: ContactResult, incs: ContactIncrements, stepper: LoadStepper, dt0: float, steps: int,
                 event_fraction: float | None, event_min: float, seating: bool, on_step: Callable | None,
                 progress: Callable | None) -> None:
        self.res, self.incs, self.stepper, self.book, self.model = res, incs, stepper, incs.book, incs.book.model
        self.dt0, self.steps, self.event_fraction, self.event_min = dt0, steps, event_fraction, event_min
        self.seating = seating  # until the first recorded step: dead-load work by the three-point rule
        self.on_step, self.progress = on_step, progress
        self.prev_forces = {pr.name: pr.forces() for pr in self.model.pairs}  # contact state at t = 0
        self.r_int: np.ndarray | None = None
        self.diag: dict = {}
        self.pair_forces: dict = {}

    def accept(self, step: StepResult) -> bool | Redo:
        """Bookkeeping at the converged state (``model.pairs[*].last`` holds its points); event control.

        A step (not a seating node) in which a pair first touches or the slipping
        fraction of a frictional pair changes by more than ``event_fraction`` is
        redone with half the increment (at least ``event_min * dt0``).
        """
        model, x_new, t_new = self.model, step.u, step.lam1
        self.r_int, _, _ = model.residual(x_new, t_new, tangent=False)
        self.diag = model.diagnostics(x_new)
        self.pair_forces = {pr.name: pr.forces() for pr in model.pairs}
        dt = self.stepper.increment
        if not step.node and self.event_fraction is not None and dt > self.event_min * self.dt0 * (1 + 1e-9):
            if event_jump(model.pairs, self.pair_forces, self.prev_forces) > self.event_fraction:
                return Redo(max(0.5 * (t_new - step.lam0), self.event_min * self.dt0))
        return True

    def on_converged(self, step: StepResult) -> None:
        """The work of the step, the friction and cohesive commits (the trial history), the energies, the record."""
        res, book, model, x_new, t_new = self.res, self.book, self.model, step.u, step.lam1
        e = book.step(x_new, t_new, self.r_int, three_point=self.seating)
        self.incs.converged()
        if step.node:  # a quadrature node of the seating step: carry the state on, record nothing
            self.prev_forces = self.pair_forces
            res.x = x_new
            return
        self.seating = False
        res.cutbacks = self.stepper.result.cutbacks
        rec = StepRecord(len(res.steps) + 1, t_new, step.iterations, res.cutbacks, e["W_ext"], e["U_S"], e["U_f"],
                         e["energy_error"], self.pair_forces, _reactions(model, self.r_int, book.fixed),
                         time.perf_counter() - self.incs.started, step.residuals, e["U_coh"], e["U_G"],
                         bool(model.mb.interfaces), self.diag)
        res.steps.append(rec)
        self.prev_forces = self.pair_forces
        res.x = x_new
        if self.on_step is not None:
            self.on_step(res, rec)
        if self.progress is not None:
            self.progress(int(round(t_new / self.dt0)), self.steps, f"t={t_new:.4g} its={step.iterations}")
