"""One Newton increment for every nonlinear model of crackkit: :class:`Newton`.

The model is a :class:`~crackkit.nonlinear.protocol.NonlinearModel`; the
loading is the load parameter ``lam`` scaling the dead load ``f_ext`` and the
values of the prescribed DOFs (``u[fixed] = lam * fixed_values``: displacement
control when the values are non-zero, supports when they are zero). The
pseudo-time is the load parameter.

One increment (:meth:`Newton.solve`) starts from the last converged
``(u, state)``, sets the prescribed DOFs and iterates ``K_ff du = -r_f`` with an
optional line search (:mod:`crackkit.nonlinear.linesearch`). It converges when

* the residual norm on the free DOFs is below ``rtol`` times the force scale
  (the largest of the dead load, the reactions at the prescribed DOFs,
  ``force_scale``, the largest force scale of the accepted increments so far
  and the model's ``reference_forces``) plus ``atol`` (or below
  :data:`~crackkit.nonlinear.options.ROUNDOFF` times the increment's initial
  residual: round-off); a model with ``secondary_dofs`` (pressures) has them
  tested against its secondary scale; and
* (``energy_test``) the energy norm of the remaining correction,
  ``|r_k . K^-1 r_k|`` (with the last factorised tangent), is below ``etol``
  times the larger of the first iteration's ``|du_1 . r_0|`` and the work
  scale ``|u . r_int(u)|``, so ``etol ~ rtol^2``.

When the iterations cycle (the best residual has not halved in two
iterations: a cohesive point switching between loading and unloading, a
contact point between stick and slip), a model with
``supports_secant_tangent`` is asked for its secant tangent for the rest of
the increment; otherwise the residual line search takes over. With
``freeze_after`` and a model with the ``freeze_events`` hook, switching is
frozen after that many iterations (event control, see
:class:`~crackkit.nonlinear.options.NewtonOptions`).

Further mechanisms, off by default (:class:`~crackkit.nonlinear.options.NewtonOptions`):
the ``"backtrack"`` line search (the full step, halved after its evaluation
while it grew the residual); ``cycle_steps``, step lengths tried whenever the
iterations cycle (instead of the sticky secant/residual fallback); the
halving of an update whose evaluation raised (``halve_on_error``: an
inverted element) back towards the last admissible iterate; the acceptance
of a state stalled on events below ``event_rtol`` of the force scale after
``event_after`` iterations; the ``"iterate"`` thaw rule; an
augmented-Lagrangian outer loop through the optional ``needs_augmentation()``
/ ``augment()`` hooks, with a fresh budget of ``max_iter`` iterations per
update; the ``"max"`` tolerance rule with its own round-off floors, and a
force scale without the reactions. The contact Newton,
:func:`crackkit.contact.solver.newton`, is this one with them on.

The iteration evaluates first and then tests: ``it`` counts the corrections
solved; a state is accepted only after at least one.

It never commits anything: it returns the trial ``(u, state)``. Failures say
why: ``max-iterations``, ``divergence``, ``singular-matrix``, ``line-search``,
``non-finite``. The free-DOF reduction is cached for the sparsity pattern and
the factorisation is kept and refactorised
(:class:`~crackkit.nonlinear.factor.KeptFactorization`, ``reuse_analysis``);
:meth:`Newton.close` releases it. The load stepper with cut-back, regrowth
and jumps is :class:`crackkit.nonlinear.stepping.NewtonSolver`.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ParameterError, SolverError
from ..linalg import Factorization
from ..validate import integer
from .factor import KeptFactorization, Reducer
from .linesearch import line_search, step_lengths
from .options import NewtonOptions, StepResult
from .protocol import Increment, accepts

__all__ = ["Newton"]


class Newton:
    """Newton-Raphson for one increment, with line search and event control.

    Parameters
    ----------
    model : NonlinearModel
        See :mod:`crackkit.nonlinear.protocol`.
    fixed_dofs : array_like of int
        Prescribed DOFs.
    fixed_values : array_like of float
        Their values at load parameter 1 (scaled by ``lam``).
    f_ext : array_like, optional
        Dead load at load parameter 1 (scaled by ``lam``).
    options : NewtonOptions, optional
    factorization : KeptFactorization, optional
        The kept factorisation to refactorise (e.g. one kept by the model
        across the Newtons of its increments); default a new one.
    **kwargs
        Instead of ``options``: its fields.
    """

    def __init__(self, model: Any, fixed_dofs: Any = (), fixed_values: Any = None, f_ext: Any = None,
                 options: NewtonOptions | None = None, factorization: KeptFactorization | None = None,
                 **kwargs: Any) -> None:
        self.model = model
        if options is not None and kwargs:
            raise ParameterError("options", "both", "either options or keyword settings")
        self.options = options if options is not None else NewtonOptions(**kwargs)
        n = integer("ndofs", getattr(model, "ndofs"), ge=1)
        self.ndofs = n
        fixed = np.asarray(fixed_dofs, dtype=np.int64).ravel()
        if fixed.size and (fixed.min() < 0 or fixed.max() >= n):
            raise ParameterError("fixed_dofs", fixed, f"DOF indices in [0, {n})")
        values = np.zeros(fixed.size) if fixed_values is None else np.asarray(fixed_values, dtype=float)
        values = np.broadcast_to(values, fixed.shape).astype(float)
        fixed, idx = np.unique(fixed, return_index=True)
        self.fixed = fixed
        self.fixed_values = values[idx]
        self.free = np.setdiff1d(np.arange(n), fixed)
        self.f_ext = np.zeros(n) if f_ext is None else np.asarray(f_ext, dtype=float)
        if self.f_ext.shape != (n,):
            raise ParameterError("f_ext", self.f_ext.shape, f"a vector of shape ({n},)")
        fn = model.residual_and_tangent
        self._pass_increment = accepts(fn, "increment")
        self._pass_tangent = accepts(fn, "tangent")
        #: the model offers a secant tangent (``tangent="secant"``) for cycling iterations
        self._secant = bool(getattr(model, "supports_secant_tangent", False)) and self._pass_tangent
        self._reducer = Reducer(self.free, n)
        self.symmetric = bool(getattr(model, "symmetric_tangent", True))
        # the free DOFs tested against the model's secondary force scale (e.g. pressures)
        secondary = np.zeros(n, dtype=bool)
        if getattr(model, "secondary_dofs", None) is not None:
            secondary[np.asarray(model.secondary_dofs, dtype=np.int64)] = True
        self._second = secondary[self.free]
        self._first = ~self._second
        self._refs = getattr(model, "reference_forces", None)
        self._freeze = getattr(model, "freeze_events", None)
        self._events = getattr(model, "events", None)
        self._needs_augmentation = getattr(model, "needs_augmentation", None)
        self._augment = getattr(model, "augment", None)
        self._symmetric_of = getattr(model, "tangent_symmetric", None)
        self._previous: tuple[float, np.ndarray] | None = None  # (dlam, du) of the last converged increment
        #: largest force scale of the accepted increments (keeps the tolerance meaningful when the
        #: reactions fall to zero, e.g. once a specimen is broken)
        self.force_memory = 0.0
        self._kept = KeptFactorization(self.options.reuse_analysis) if factorization is None else factorization
        #: ``factorizations`` = ``analyses`` (full: ordering, symbolic and numerical) + ``refactorizations``
        #: (numerical only, reusing the analysis of the same sparsity pattern)
        self.stats = {"assemblies": 0, "residuals": 0, "factorizations": 0, "analyses": 0,
                      "refactorizations": 0}

    # -- model calls ------------------------------------------------------------
    def _call(self, u: np.ndarray, state: Any, inc: Increment, tangent: bool | str) -> tuple:
        kw: dict[str, Any] = {}
        if self._pass_increment:
            kw["increment"] = inc
        if self._pass_tangent:
            kw["tangent"] = tangent
        self.stats["assemblies" if tangent is not False else "residuals"] += 1
        r, K, trial = self.model.residual_and_tangent(u, state, **kw)
        r = np.asarray(r, dtype=float)
        if r.shape != (self.ndofs,):
            raise ParameterError("residual", r.shape, f"a vector of shape ({self.ndofs},)")
        return r, K, trial

    def _factor(self, K: Any, trial: Any = None) -> Factorization:
        """The factorised free-DOF tangent; refactorises the kept one when ``reuse_analysis``.

        ``trial`` is the trial history of the evaluation that returned ``K``
        (for the model's ``tangent_symmetric`` hook).
        """
        o = self.options
        Kff = self._reducer.reduce(K)
        self._kept.reuse = o.reuse_analysis
        before = dict(self._kept.stats)
        symmetric = self.symmetric if self._symmetric_of is None else bool(self._symmetric_of(trial))
        try:
            return self._kept.factor(Kff, backend=o.backend, symmetric=symmetric, check=o.check_singular)
        finally:
            for k, v in self._kept.stats.items():
                self.stats[k] += v - before[k]

    @property
    def _fac(self) -> Factorization | None:
        """The kept factorisation, None once released (read by the tests of the reuse)."""
        return self._kept.current

    def close(self) -> None:
        """Release the kept factorisation (if any); the solver stays usable."""
        self._kept.close()

    def prescribed(self, lam: float) -> np.ndarray:
        """Values of the prescribed DOFs at load parameter ``lam``."""
        return lam * self.fixed_values

    def using(self, **settings: Any) -> "Using":
        """This solver with some options changed for one :meth:`solve` call: ``s.using(max_iter=50).solve(...)``."""
        return Using(self, settings)

    _with = using  # the former private name

    def remember(self, step: StepResult) -> None:
        """Record an accepted increment (force scale memory, secant predictor)."""
        dl = step.lam1 - step.lam0
        if step.converged:
            self.force_memory = max(self.force_memory, step.force_scale)
        if step.converged and dl != 0.0:
            self._previous = (dl, step.u - step.u0)

    # -- the convergence test ---------------------------------------------------
    def _norms(self, r: np.ndarray) -> tuple[float, float, float]:
        """``(|r_f|, |r_f| of the primary DOFs, |r_f| of the secondary DOFs)``."""
        rf = r[self.free]
        if not self._second.any():
            n = float(np.linalg.norm(rf))
            return n, n, 0.0
        a, b = float(np.linalg.norm(rf[self._first])), float(np.linalg.norm(rf[self._second]))
        return float(math.hypot(a, b)), a, b

    def _reference(self, trial: Any) -> tuple[float, float]:
        if self._refs is None:
            return 0.0, 0.0
        p, s = self._refs(trial)
        return float(p), float(s)

    def _set_frozen(self, frozen: bool) -> None:
        if self._freeze is not None:
            self._freeze(frozen)

    # -- one increment ------------------------------------------------------------
    def solve(self, u0: Any, state0: Any, lam0: float, lam1: float, *, u_start: Any = None) -> StepResult:
        """Equilibrium at ``lam1`` starting from the converged ``(u0, state0)`` at ``lam0``.

        Parameters
        ----------
        u0, state0
            Converged solution and history at ``lam0`` (not modified).
        lam0, lam1 : float
            Load parameters (``lam1 == lam0`` restores equilibrium at a fixed load,
            e.g. after remeshing).
        u_start : array_like, optional
            First iterate (its prescribed DOFs are overwritten); default ``u0``
            (or the secant predictor).

        Returns
        -------
        StepResult
            Never raises for a failed Newton iteration: ``converged`` is False and
            ``reason`` says why.
        """
        try:
            return self._solve(u0, state0, lam0, lam1, u_start)
        finally:
            self._set_frozen(False)
            if not self.options.reuse_analysis:
                self.close()

    def _solve(self, u0: Any, state0: Any, lam0: float, lam1: float, u_start: Any) -> StepResult:
        o = self.options
        u0 = np.asarray(u0, dtype=float)
        inc = Increment(float(lam0), float(lam1), u0)
        if u_start is not None:
            u = np.array(u_start, dtype=float, copy=True)
        else:
            u = u0.copy()
            if o.predictor == "secant" and self._previous is not None and self._previous[0] != 0.0:
                dl, du_prev = self._previous
                u = u + (inc.dlam / dl) * du_prev
        u[self.fixed] = self.prescribed(lam1)
        f = lam1 * self.f_ext
        free = self.free
        res = StepResult(False, u, None, inc.lam0, inc.lam1, u0=u0)
        fnorm = float(np.linalg.norm(f[free][self._first]))

        def scale_of(r: np.ndarray, trial: Any) -> tuple[float, float]:
            react = float(np.linalg.norm(r[self.fixed])) if o.reaction_scale and self.fixed.size else 0.0
            ref_p, ref_s = self._reference(trial)
            return max(fnorm, react, o.force_scale, self.force_memory, ref_p), ref_s

        def evaluate_at(x: np.ndarray, mode: bool | str) -> tuple:
            r_int, K, trial = self._call(x, state0, inc, mode)
            if self._events is not None:
                res.events.append(int(self._events(trial)))
            return r_int, K, trial

        def evaluate(eta: float, u: np.ndarray, du: np.ndarray, mode: bool | str) -> tuple:
            trial_u = u.copy()
            trial_u[free] = u[free] + eta * du
            try:
                rr, _, tr = self._call(trial_u, state0, inc, False if self._pass_tangent else mode)
            except (SolverError, FloatingPointError):
                return None, None
            rr = rr - f
            if not np.all(np.isfinite(rr)):
                return None, None
            return rr, tr

        it = start = h0 = 0                   # solves done; the iteration and residual index of the last augment
        first = True
        #: the residual the last update started from: None (nothing to undo: the start, an augment, a
        #: release), inf (an update not backtracked) or its value ("backtrack")
        prev: float | None = None
        u_prev = du = fac = e_ref = None
        r0 = r0_first = 0.0
        back = 0                              # halvings of the present update
        mode: bool | str = True
        cycle_start = 0
        frozen_at = None                      # the iteration at which switching was frozen
        augmenting = self._augment is not None and self._needs_augmentation is not None
        while True:
            try:
                r_int, K, trial = evaluate_at(u, mode)
            except (SolverError, FloatingPointError) as exc:
                if prev is not None and u_prev is not None and back < o.halve_on_error:
                    back += 1  # the update left the model's domain (an inverted element): halve it
                    u[free] = u_prev[free] + 0.5**back * du
                    continue
                if first:
                    return self._fail(res, "non-finite", f"the model could not be evaluated at the start: {exc}",
                                      0, str(exc))
                return self._fail(res, "non-finite", f"iteration {it}: the model failed: {exc}", it, str(exc))
            r = r_int - f
            if not np.all(np.isfinite(r)):
                return self._fail(res, "non-finite", "non-finite residual at the start of the increment" if first
                                  else f"iteration {it}: non-finite residual", it, "non-finite residual")
            rn, rn1, rn2 = self._norms(r)
            if prev is not None and rn > prev and back < o.ls_max:
                back += 1  # "backtrack": the full step grew the residual
                u[free] = u_prev[free] + 0.5**back * du
                continue
            back = 0
            res.residuals.append(rn)
            F, F2 = scale_of(r, trial)
            res.force_scale = F
            if first:
                r0, r0_first, first = max(rn, F), rn1, False
            iterate_on = False
            if it > 0:
                ok1 = o.primary_ok(rn1, F, r0_first)
                # the budget spent while the events still switch: accept within their tolerance too
                at_budget = it - start >= o.max_iter and self._events is not None and any(res.events[-3:])
                if (not ok1 and o.event_rtol is not None and it - start >= o.event_after
                        and rn1 <= o.event_rtol * F and (at_budget or o.cycles(res.residuals[h0:]))):
                    ok1 = res.event_accepted = True  # stalled on events within their tolerance: accept
                ok_r = ok1 and o.secondary_ok(rn2, F2)
                if (augmenting and res.augmentations < o.max_augment and it > start
                        and (rn1 <= o.augment_rtol * F or ok_r) and self._needs_augmentation()):
                    # nearly in equilibrium at these multipliers, but the model wants an update: iterate on
                    self._augment()
                    res.augmentations += 1
                    start, h0, prev = it, len(res.residuals), None
                    continue
                ok_e = not o.energy_test
                if ok_r and o.energy_test:
                    # energy norm of the remaining correction, r K^-1 r, with the last factorisation
                    energy = abs(float(fac.solve(r[free]) @ r[free])) if rn > 0 else 0.0
                    res.energies.append(energy)
                    # relative to the first correction, or to the work scale |u . r_int| (tiny increments)
                    ok_e = energy <= o.etol * max(e_ref, abs(float(u @ r_int)), 1e-300)
                if ok_r and ok_e and frozen_at is not None and at_budget and res.event_accepted:
                    res.frozen = True  # no budget left to release the held set: its equilibrium stands
                elif ok_r and ok_e and frozen_at is not None:
                    # converged with the switches frozen: release them and check the state found
                    self._set_frozen(False)
                    frozen_at = None
                    res.thaws += 1
                    if o.thaw_rule == "iterate":  # evaluated again as any iterate
                        prev = None
                        continue
                    r_t, K_t, trial_t = evaluate_at(u, mode)
                    rt = r_t - f
                    _, t1, t2 = self._norms(rt)
                    Ft, Ft2 = scale_of(rt, trial_t)
                    if o.primary_ok(t1, Ft, r0_first) and o.secondary_ok(t2, Ft2):
                        r_int, K, trial, r = r_t, K_t, trial_t, rt
                    elif res.thaws <= o.max_thaws and it < o.max_iter:
                        r_int, K, trial, r = r_t, K_t, trial_t, rt  # the released set moved: iterate on
                        rn, rn1, rn2 = self._norms(r)
                        res.residuals.append(rn)
                        iterate_on = True
                    else:
                        res.frozen = True  # the frozen equilibrium (the switches chatter within the tolerance)
                if ok_r and ok_e and not iterate_on:
                    res.converged = True
                    res.iterations = it
                    res.u = u
                    res.state = trial
                    res.reactions = (r[self.fixed]).copy()
                    return res
                if not iterate_on and o.divergence is not None and (rn > o.divergence * max(r0, F)
                                                                    or not math.isfinite(rn)):
                    return self._fail(res, "divergence", f"iteration {it}: the residual grew to {rn:.3g} "
                                      f"(from {r0:.3g})", it)
            if it - start >= o.max_iter:
                return self._fail(res, "max-iterations", f"no convergence in {o.max_iter} iterations (residual "
                                  f"{rn:.3g}, force scale {res.force_scale:.3g}, tolerance "
                                  f"{o.rtol * res.force_scale + o.atol:.3g})", it)
            # event control: freeze switching after freeze_after iterations while it still switches
            thaws_left = res.thaws < o.max_thaws if o.thaw_rule == "iterate" else res.thaws <= o.max_thaws
            if (o.freeze_after is not None and self._freeze is not None and frozen_at is None
                    and it >= o.freeze_after and thaws_left and (self._events is None or any(res.events[-2:]))):
                self._set_frozen(True)  # from the state just evaluated
                frozen_at = it + 1
            try:
                fac = self._factor(K, trial)
                du = fac.solve(-r[free])
            except SolverError as exc:
                return self._fail(res, "singular-matrix", f"iteration {it + 1}: the tangent is singular: {exc}",
                                  it, str(exc))
            if not np.all(np.isfinite(du)):
                return self._fail(res, "non-finite", f"iteration {it + 1}: non-finite Newton correction", it,
                                  "non-finite update")
            s0 = float(du @ r[free])
            if e_ref is None:
                e_ref = abs(s0)
            kind = o.line_search
            hist = res.residuals[h0:]
            cycling = kind != "none" and o.cycles(hist)
            eta = None
            if o.cycle_steps is not None:
                if cycling:  # tested afresh at every iteration: the first step length that lowers the residual
                    eta = step_lengths(lambda e: evaluate(e, u, du, mode), free, o.cycle_steps, rn)
            else:
                # cycling (no halving of the best residual in cycle_window iterations, e.g. a point
                # switching between loading and unloading): the fallback takes over for the increment
                if cycling and not res.cycling:
                    res.cycling = True
                    cycle_start = it
                    if self._secant:  # switch to the model's secant tangent: SPD, no branch switching
                        mode = "secant"
                        r_int, K, trial = evaluate_at(u, mode)
                        try:
                            fac = self._factor(K, trial)
                            du = fac.solve(-r[free])
                        except SolverError as exc:
                            return self._fail(res, "singular-matrix", f"iteration {it + 1}: the secant tangent "
                                              f"is singular: {exc}", it, str(exc))
                        s0 = float(du @ r[free])
                if res.cycling and o.cycle_iterations is not None and it - cycle_start > o.cycle_iterations:
                    return self._fail(res, "max-iterations", f"no convergence: the iterations cycle (between "
                                      f"branches of the model) and {o.cycle_iterations} more with the fallback "
                                      f"did not converge (residual {rn:.3g})", it)
                if res.cycling and not self._secant:
                    kind = "residual"
            if eta is not None:
                prev = math.inf  # the chosen step length is not backtracked
            elif kind == "backtrack":
                eta, prev = 1.0, rn  # the full step, halved after its evaluation if the residual grew
            else:
                eta, _, _, ok, why = line_search(kind, lambda e: evaluate(e, u, du, mode), du, free, s0, rn, o)
                if not ok:
                    if rn <= o.rtol * res.force_scale + o.atol:  # round-off regime: no decrease possible
                        eta, ok = 1.0, True
                    else:
                        return self._fail(res, why or "line-search",
                                          f"iteration {it + 1}: {why or 'the line search found no acceptable step'} "
                                          f"(residual {rn:.3g})", it + 1)
                prev = math.inf
            res.line_search_steps.append(eta)
            if o.halve_on_error or kind == "backtrack":
                u_prev = u.copy()
            u[free] += eta * du
            it += 1

    def _fail(self, res: StepResult, reason: str, message: str, iterations: int = 0, cause: str = "") -> StepResult:
        res.converged = False
        res.reason = reason
        res.message = message
        res.cause = cause
        res.iterations = iterations
        res.state = None
        return res


class Using:
    """``solver.using(**options).solve(...)``: one call with some options changed, then restored."""

    def __init__(self, solver: Newton, settings: dict) -> None:
        self.solver = solver
        self.settings = settings

    def solve(self, *args: Any, **kwargs: Any) -> StepResult:
        """:meth:`Newton.solve` with the changed options."""
        o = self.solver.options
        saved = {k: getattr(o, k) for k in self.settings}
        try:
            for k, v in self.settings.items():
                setattr(o, k, v)
            return self.solver.solve(*args, **kwargs)
        finally:
            for k, v in saved.items():
                setattr(o, k, v)
