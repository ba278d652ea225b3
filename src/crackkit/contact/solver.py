"""Quasi-static stepping of a multi-body contact model: Newton with line search and cut-back.

The Newton is the one of :mod:`crackkit.nonlinear` (:class:`crackkit.nonlinear.Newton`):
:func:`newton` runs it on the model at the time of the step (``_AtTime``, a
:class:`~crackkit.nonlinear.NonlinearModel`) with the settings of
:func:`newton_options`, which turn on the mechanisms described here.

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

import time
from typing import Callable

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError
from ..nonlinear import KeptFactorization, Newton, NewtonOptions, Reducer
from .diagnostics import diagnose
from .energy import ContactResult, StepRecord, WorkBook, _reactions
from .model import ContactModel, ContactSetup, PairSpec, _modulus  # noqa: F401 (re-exported)
from .segment import ContactPair, assemble_pairs  # noqa: F401 (re-exported)

__all__ = ["PairSpec", "ContactSetup", "ContactModel", "StepRecord", "ContactResult", "increment", "newton",
           "newton_options", "solve"]


def _solve_free(model: ContactModel, K: sp.spmatrix, free: np.ndarray, b: np.ndarray, backend: str,
                symmetric: bool) -> np.ndarray:
    """Solve the free-DOF block of ``K`` for ``b`` as the Newton does (for ``benchmarks/bench_contact_cost.py``).

    The free-DOF submatrix is gathered by a cached index map
    (:class:`crackkit.nonlinear.Reducer`) and factorised by the factorisation
    kept on the model (:class:`crackkit.nonlinear.KeptFactorization`, the one
    :func:`newton` refactorises): PARDISO refactorises on the same pattern
    without a new ordering and symbolic analysis.
    """
    cache = model.__dict__.setdefault("_linear_cache", {})
    red = cache.get("reducer")
    if red is None or red.free.size != free.size or red.n != K.shape[0] or not np.array_equal(red.free, free):
        red = cache["reducer"] = Reducer(free, K.shape[0])
    kept = cache.get("kept")
    if kept is None:
        kept = cache["kept"] = KeptFactorization()
    fac = kept.factor(red.reduce(K), backend=backend, symmetric=symmetric, check=False)
    return fac.solve(b)


class _AtTime:
    """The contact model at the time ``t`` of one increment as a :class:`crackkit.nonlinear.NonlinearModel`.

    The residual is the bodies' internal force plus the contact and friction
    forces (:meth:`ContactModel.residual`, the contact search redone at every
    evaluation), the tangent their consistent tangent; its symmetry follows the
    evaluation (``tangent_symmetric``: friction and some cohesive laws make it
    non-symmetric). The force scales of the convergence test are the
    assembled element forces (``ref_u``, with the contact forces) and the
    volume-strain integral of the pressure equations (``ref_p``). The event
    hooks are the model's (active set and stick/slip, counted on
    ``model.tracker``), the augmentation hooks those of its augmented-Lagrangian
    pairs, counted on ``model.augmentations``. ``start_inside`` is the number
    of contact points inside the master at the first evaluation (for the
    diagnostics of a failure).
    """

    def __init__(self, model: ContactModel, t: float) -> None:
        self.model = model
        self.t = t
        self.ndofs = model.mb.ndofs
        self.secondary_dofs = np.flatnonzero(~model.mb.u_mask)
        self.start_inside: int | None = None
        if model.augmented:
            self.needs_augmentation = model.needs_augmentation
            self.augment = self._augment

    def residual_and_tangent(self, x: np.ndarray, state: object, *, tangent: bool | str = True):
        """``(r, K, info)`` of :meth:`ContactModel.residual` at ``x`` (``info`` is the trial)."""
        r, K, info = self.model.residual(x, self.t, tangent=bool(tangent))
        if self.start_inside is None:
            self.start_inside = sum(int(np.count_nonzero(pr.last.inside)) for pr in self.model.pairs
                                    if pr.last is not None)
        return r, K, info

    def tangent_symmetric(self, info: dict) -> bool:
        """Whether the tangent of the evaluation that returned ``info`` is symmetric."""
        return not info["nonsym"]

    def reference_forces(self, info: dict) -> tuple[float, float]:
        """``(ref_u, ref_p)`` of the evaluation."""
        return info["ref_u"], info["ref_p"]

    def freeze_events(self, frozen: bool) -> None:
        """Hold or release the gap and stick/slip state of the pairs (:meth:`ContactModel.freeze_events`)."""
        self.model.freeze_events(frozen)

    def events(self, info: object) -> int:
        """Flips made by the last tangent evaluation."""
        return self.model.tracker.last

    def _augment(self) -> None:
        self.model.augment()  # reads model.augmentations (the first update of the increment is plain Uzawa)
        self.model.augmentations += 1


def newton_options(*, max_iter: int = 30, rtol: float = 1e-8, atol: float = 1e-14, backend: str = "auto",
                   line_search: bool = True, freeze_after: int | None = None, max_thaws: int = 2,
                   max_augment: int = 12, augment_rtol: float = 1e-5, event_rtol: float | None = 1e-3,
                   event_after: int = 8, scales: tuple[float, float] = (0.0, 0.0)) -> NewtonOptions:
    """The settings of :class:`crackkit.nonlinear.Newton` that make it the contact Newton of :func:`newton`.

    Parameters
    ----------
    max_iter, rtol, atol, backend, line_search, freeze_after, max_thaws, max_augment, augment_rtol, \
event_rtol, event_after
        As in :func:`newton`.
    scales : tuple of float
        :meth:`ContactModel.scales` (force ``E' L`` and volume-strain
        integral ``L^2`` of the bodies): ``1e-12`` of them are the round-off
        floors of a step that loads nothing (a body moved rigidly before it
        touches).

    Returns
    -------
    NewtonOptions
        The test ``|r_u| <= max(rtol max(|f_ext|, ref_u), atol + 1e-12 E' L)``
        (no reactions, no force memory, no energy test), the pressures against
        ``ref_p``; the ``"backtrack"`` line search (three halvings), the step
        lengths ``1, 1/2, 1/4, 1/8`` when the iterations cycle (window of three),
        eight halvings of an update that inverted an element, the ``"iterate"``
        thaw rule, the event acceptance and the augmentation; no divergence
        test; the factorisation unchecked (a singular one raises in the solve).
    """
    floor_u, floor_p = scales
    floor_u, floor_p = 1e-12 * floor_u, 1e-12 * floor_p
    return NewtonOptions(max_iter=max_iter, rtol=rtol, atol=atol + floor_u, atol_secondary=atol + floor_p,
                         tolerance="max", roundoff=0.0, reaction_scale=False, energy_test=False,
                         line_search="backtrack" if line_search else "none", ls_max=3, halve_on_error=8,
                         cycle_window=3, cycle_steps=(1.0, 0.5, 0.25, 0.125), divergence=None, backend=backend,
                         check_singular=False, reuse_analysis=True, freeze_after=freeze_after, max_thaws=max_thaws,
                         thaw_rule="iterate", event_rtol=event_rtol, event_after=event_after,
                         max_augment=max_augment, augment_rtol=augment_rtol)


def newton(model: ContactModel, x0: np.ndarray, t: float, *, max_iter: int = 30, rtol: float = 1e-8,
           atol: float = 1e-14, backend: str = "auto", line_search: bool = True,
           guess: np.ndarray | None = None, freeze_after: int | None = None, max_thaws: int = 2,
           max_augment: int = 12, augment_rtol: float = 1e-5, event_rtol: float | None = 1e-3,
           event_after: int = 8):
    """Equilibrium at time ``t`` from ``x0``: ``(ok, x, iterations, residual history, message)``.

    The one Newton of :mod:`crackkit.nonlinear` (:class:`crackkit.nonlinear.Newton`
    with :func:`newton_options`) on the model at time ``t`` (the prescribed
    values and loads at ``t``); the factorisation is kept on the model across
    iterations and increments (:class:`crackkit.nonlinear.KeptFactorization`:
    PARDISO refactorises on the same pattern, and analyses again when contact
    pairs becoming active change it).

    ``guess`` (a predicted solution) replaces ``x0`` as the starting point of
    the iteration; ``x0`` is what a failure returns.

    Convergence: ``|r_u| <= rtol max(|f_ext|, ref_u)`` or ``<= atol + 1e-12 E' L``
    (``ref_u``: the assembled element and contact forces, ``E' L``:
    :meth:`ContactModel.scales`, the round-off floor of a step that loads
    nothing), and the pressure residual likewise against ``ref_p``.

    Line search: a step that grew the residual is halved (at most three
    times); when the iterates orbit a kink of the residual (the best residual
    has not halved over three iterations: a point flipping between stick and
    slip, or open and closed) every further step takes the first of the
    lengths 1, 1/2, 1/4, 1/8 that lowers the residual. An update that inverts
    an element is halved back towards the last admissible state (at most
    eight times). ``line_search=False`` switches the first two off.

    Event control: after ``freeze_after`` iterations, if the contact set still
    switched in the last two, the gap and stick/slip state of the pairs is held
    (:meth:`ContactModel.freeze_events`: switches only beyond the hysteresis
    bands of the pairs). A state converged while held is released and tested
    again (the Newton iterates on if the released set moves), at most
    ``max_thaws`` times; after that the held equilibrium is accepted (its
    switches chatter within the bands). ``None`` switches it off. The flips of
    the increment are counted on ``model.tracker``; a failure's message names
    the diagnostics that went wrong (:func:`crackkit.contact.diagnostics.diagnose`).

    Augmented Lagrangian pairs (:mod:`crackkit.contact.augmented`): once the
    residual is below ``augment_rtol`` of its scale (a nearly converged state
    at the present multipliers) and a pair still penetrates beyond its
    tolerance, its multipliers are updated (Uzawa) and the iteration goes on,
    each update with a fresh budget of ``max_iter`` iterations, at most
    ``max_augment`` updates (then the state is accepted and its penetration
    reported in the diagnostics). ``model.augmentations`` counts the updates
    of the increment.

    Contact events cannot hold the iteration hostage: after ``event_after``
    iterations, a state at which the iteration has stalled (the best residual
    of the last three iterations not half the best before: points flipping
    between open and closed or stick and slip, or switching master facet at a
    vertex) and whose residual is below ``event_rtol`` of the force scale is
    accepted (``model.event_accepted`` is set; ``None`` switches it off; the
    default 1e-3 is five times stricter than the residual tolerance of
    Abaqus/Standard, 5e-3 of the time-averaged force). The residual left is
    the force of the chattering points, bounded by that tolerance; the energy
    balance of the step measures what it costs.
    """
    model.tracker.reset()
    model.event_accepted = False
    model.augmentations = 0
    try:
        opts = newton_options(max_iter=max_iter, rtol=rtol, atol=atol, backend=backend, line_search=line_search,
                              freeze_after=freeze_after, max_thaws=max_thaws, max_augment=max_augment,
                              augment_rtol=augment_rtol, event_rtol=event_rtol, event_after=event_after,
                              scales=model.scales())
        fixed, vals = model.mb.fixed(t)
        at = _AtTime(model, t)
        cache = model.__dict__.setdefault("_linear_cache", {})
        kept = cache.get("kept")
        if kept is None:
            kept = cache["kept"] = KeptFactorization()
        solver = Newton(at, fixed, vals, f_ext=model.mb.f_ext(t), options=opts, factorization=kept)
        step = solver.solve(x0, None, 0.0, 1.0, u_start=guess)
    finally:
        model.freeze_events(False)
    model.event_accepted = step.event_accepted
    if step.converged:
        return True, step.u, step.iterations, step.residuals, ""
    why = step.cause
    if step.reason == "max-iterations":
        why = f"no convergence in {max_iter} iterations (residual {step.residuals[-1]:.3g})"
    return _failed(model, x0, step.u, step.iterations, step.residuals, why, at.start_inside)


def _failed(model: ContactModel, x0: np.ndarray, x: np.ndarray, it: int, hist: list, why: str,
            start_inside: int | None):
    """The failure tuple of :func:`newton`, its message extended by the diagnostics at ``x``."""
    try:
        diag = diagnose(model, x, start_inside)
    except Exception:  # the diagnostics must never hide the failure itself
        diag = ""
    return False, x0, it, hist, f"{why} [{diag}]" if diag else why


#: iterations after which the event-controlled retry of :func:`increment` holds the contact set
FREEZE_RETRY = 4

#: iteration budget (per multiplier update) of :func:`increment`'s first attempt, from the secant
#: prediction; the retry from the last converged state has the full ``max_iter``
GUESS_ITER = 15


def increment(model: ContactModel, x: np.ndarray, t: float, snap, *, guess: np.ndarray | None = None,
              freeze_after: int | None = None, guess_iter: int | None = GUESS_ITER, **newton_options):
    """One increment to ``t`` from the converged ``x``: :func:`newton` with its fallbacks.

    From the predicted ``guess`` first (at most ``guess_iter`` iterations per
    multiplier update, :data:`GUESS_ITER`: a prediction that does not converge
    quickly is not worth the full budget), then (state restored from ``snap``)
    from ``x``; if that fails too while its contact set was still switching
    (chattering active set or stick/slip states) and event control was off,
    once more from ``x`` with the contact set held after
    :data:`FREEZE_RETRY` iterations (the severe-discontinuity iterations of
    the major codes), before the caller cuts the increment back. Returns ``newton``'s tuple, the
    iterations of every attempt summed.
    """
    max_iter = newton_options.pop("max_iter", 30)
    tries = [(guess, freeze_after, max_iter if guess_iter is None else min(guess_iter, max_iter))] \
        if guess is not None else []
    tries.append((None, freeze_after, max_iter))
    spent = 0
    for k, (start, freeze, budget) in enumerate(tries):
        if k:
            model.restore(snap)
        ok, x_new, its, hist, why = newton(model, x, t, guess=start, freeze_after=freeze, max_iter=budget,
                                           **newton_options)
        spent += its
        if ok:
            return ok, x_new, spent, hist, why
    if freeze_after is None and any(model.tracker.per_evaluation[-3:]):
        # the last attempt failed while its contact set was still switching: hold it
        model.restore(snap)
        ok, x_new, its, hist, why = newton(model, x, t, freeze_after=FREEZE_RETRY, max_iter=max_iter,
                                           **newton_options)
        spent += its
    return ok, x_new, spent, hist, why


def solve(model: ContactModel, *, t_end: float = 1.0, steps: int = 10, max_iter: int = 30, rtol: float = 1e-8,
          dt_min: float | None = None, backend: str = "auto", on_step: Callable | None = None,
          progress: Callable | None = None, x0: np.ndarray | None = None,
          event_fraction: float | None = 0.25, event_min: float = 1.0 / 16,
          predictor: bool = True, seat_substeps: int = 0, freeze_after: int | None = None) -> ContactResult:
    """Run the schedule ``0 -> t_end`` in ``steps`` increments (cut back on failure).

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
    prev_forces = {pr.name: pr.forces() for pr in model.pairs}  # contact state at t = 0
    lam, lam_prev = None, None  # multipliers of the last two converged states (augmented Lagrangian)
    t, dt, easy, n = 0.0, dt0, 0, 0
    # internal nodes of the seating step (see ``seat_substeps``)
    inner = [min(dt0, t_end) * 0.5**k for k in range(seat_substeps, 0, -1)] \
        if seat_substeps > 0 and any(b.seat is not None for b in mb.bodies) else []
    seating = bool(inner)  # until the first recorded step: dead-load work by the three-point rule
    while t < t_end - 1e-12 * t_end:
        hidden = bool(inner)
        t_new = inner[0] if hidden else min(t_end, t + dt)
        if t_end - t_new < 1e-9 * dt0:
            t_new = t_end
        snap = model.snapshot()
        t0 = time.perf_counter()
        guess = None
        if predictor and book.x_prev is not None and book.t > book.t_prev:
            # secant predictor: extrapolate the last increment (steady sliding converges at once)
            factor = (t_new - book.t) / (book.t - book.t_prev)
            guess = book.x + factor * (book.x - book.x_prev)
            if lam_prev is not None:  # augmented Lagrangian: the multipliers follow the same secant
                model.predict_multipliers(lam_prev, lam, factor)
        ok, x_new, its, hist, why = increment(model, book.x, t_new, snap, guess=guess, max_iter=max_iter,
                                              rtol=rtol, backend=backend, freeze_after=freeze_after)
        if not ok and hidden:
            # an internal node that does not converge: drop the rest, step on as usual
            model.restore(snap)
            inner.clear()
            dt = min(dt0, t_end) - t
            continue
        if not ok:
            model.restore(snap)
            res.cutbacks += 1
            dt = 0.5 * (t_new - t)
            easy = 0
            if dt < dt_min:
                res.converged = False
                res.stop_reason = f"step to t={t_new:.6g} failed ({why}); increment below dt_min={dt_min:.3g}"
                break
            continue
        # converged: bookkeeping at the new state (model.pairs[*].last holds its points)
        r_int, _, _ = model.residual(x_new, t_new, tangent=False)
        diag = model.diagnostics(x_new)
        pair_forces = {pr.name: pr.forces() for pr in model.pairs}
        if not hidden and event_fraction is not None and dt > event_min * dt0 * (1 + 1e-9):
            jump = 0.0
            for pr in model.pairs:
                a, b_ = pair_forces[pr.name], prev_forces[pr.name]
                if b_["active"] == 0 and a["active"] > 0:
                    jump = np.inf  # first touch inside the step: resolve the onset in time
                if pr.mu > 0:
                    fa = a["slipping"] / max(a["active"], 1)
                    fb = b_["slipping"] / max(b_["active"], 1)
                    jump = max(jump, abs(fa - fb))
            if jump > event_fraction:
                model.restore(snap)
                dt = max(0.5 * (t_new - t), event_min * dt0)
                easy = 0
                continue
        # work of the step, friction and cohesive commits (the trial history of x_new), energies
        e = book.step(x_new, t_new, r_int, three_point=seating)
        lam_prev, lam = lam, model.multipliers()
        if hidden:  # a quadrature node of the seating step: carry the state on, record nothing
            inner.pop(0)
            prev_forces = pair_forces
            res.x = x_new
            t = t_new
            if not inner:
                dt = min(dt0, t_end) - t  # the first recorded step ends on the schedule
            continue
        seating = False
        n += 1
        rec = StepRecord(n, t_new, its, res.cutbacks, e["W_ext"], e["U_S"], e["U_f"], e["energy_error"], pair_forces,
                         _reactions(model, r_int, book.fixed), time.perf_counter() - t0, hist, e["U_coh"], e["U_G"],
                         bool(mb.interfaces), diag)
        res.steps.append(rec)
        prev_forces = pair_forces
        res.x = x_new
        if on_step is not None:
            on_step(res, rec)
        if progress is not None:
            progress(int(round(t_new / dt0)), steps, f"t={t_new:.4g} its={its}")
        if n == 1 and seat_substeps > 0 and abs(t_new - min(dt0, t_end)) < 1e-12 * dt0:
            dt = dt0  # after the internal nodes of the seating step: back on the schedule
        t = t_new
        easy = easy + 1 if its <= 10 else 0
        if easy >= 2 and dt < dt0:
            dt = min(dt0, 1.5 * dt)
            easy = 0
    return res
