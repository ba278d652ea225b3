"""Equilibrium of a contact model at one time: the contact Newton and the attempts of one increment.

:func:`newton` runs the one Newton of :mod:`crackkit.nonlinear`
(:class:`crackkit.nonlinear.Newton`) on the model at the time of the step
(``_AtTime``, a :class:`~crackkit.nonlinear.NonlinearModel`) with the
settings of :func:`newton_options`; :func:`increment` is one increment with
its fallbacks (the predicted start, the last converged state, the contact set
held). The load stepping over them is :func:`crackkit.contact.solver.solve`
(the one stepper, :class:`crackkit.nonlinear.LoadStepper`). All are
importable from :mod:`crackkit.contact.solver` as before.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..nonlinear import KeptFactorization, Newton, NewtonOptions, Reducer
from .diagnostics import diagnose
from .model import ContactModel

__all__ = ["FREEZE_RETRY", "GUESS_ITER", "increment", "newton", "newton_options"]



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
                   max_augment: int = 12, augment_rtol: float = 1e-3, event_rtol: float | None = 1e-3,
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
           max_augment: int = 12, augment_rtol: float = 1e-3, event_rtol: float | None = 1e-3,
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
    residual is below ``augment_rtol`` of its scale (near equilibrium at the
    present multipliers; the default 1e-3, the event tolerance, makes it an
    inexact Uzawa update that saves the iterations from there to full
    convergence, while the state accepted still meets the
    residual and penetration tolerances) and a pair still penetrates beyond its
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
    balance of the step measures what it costs. ``model.newton_reason`` is the
    failure reason of the Newton (:data:`crackkit.nonlinear.FAILURE_REASONS`,
    ``""`` on convergence).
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
    model.newton_reason = step.reason  # why the last Newton failed ("" when it converged)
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
