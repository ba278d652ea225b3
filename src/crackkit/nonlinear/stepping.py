"""The one load stepper: cut-back, regrowth, event location, quadrature nodes and jumps over limit points.

:class:`LoadStepper` follows the load parameter (the pseudo-time) with
adaptive increments over an :class:`IncrementSolver`, the solver of one
increment (a Newton and its retries). A failed increment is cut back by
``cutback`` (down to ``min_increment``); after ``easy_streak`` increments in a
row of at most ``easy_iterations`` iterations the increment grows by ``grow``
(up to ``max_increment``). A model that keeps history on itself
(``snapshot``/``restore``, see :mod:`crackkit.nonlinear.protocol`) is
restored before every retry. The callbacks of :meth:`LoadStepper.run` are
the analysis' hooks: ``accept`` (event location: reject a converged increment
and retry it shorter, by a factor or with the increment a :class:`Redo`
gives), ``on_converged`` (the bookkeeping of a converged state: energies,
records), ``stop`` and ``commit``; ``nodes`` are load parameters solved first
(quadrature nodes of the first increment). Under displacement control a
softening model may have local limit points; ``jumps`` then tries plain
Newton beyond them.

:class:`NewtonSolver` is :class:`~crackkit.nonlinear.newton.Newton` with
:meth:`NewtonSolver.run`: the stepper over its own increments (a failed one
retried once with the fallback line search). The contact analyses
(:func:`crackkit.contact.solver.solve`, the contact-growth analysis) run the
stepper over the contact Newton.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from ..validate import number
from .newton import Newton
from .options import NewtonOptions, NonlinearSolverError, RunResult, StepResult

__all__ = ["IncrementSolver", "LoadStepper", "NewtonSolver", "Redo"]


@dataclass(frozen=True)
class Redo:
    """A verdict of ``accept``: reject the converged increment and retry it with ``increment``.

    Unlike a factor (a cut-back: counted in :attr:`RunResult.cutbacks`), a redo
    is event location, not a failure: it is recorded as ``"redo"`` in
    :attr:`RunResult.failures` but not counted as a cut-back, and the increment
    it gives is taken as it is (no ``min_increment`` test).

    Attributes
    ----------
    increment : float
        The size of the retried increment (> 0).
    """

    increment: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "increment", number("increment", self.increment, gt=0.0))


class IncrementSolver(Protocol):
    """What :class:`LoadStepper` needs to solve one increment.

    Required: ``solve_increment(u, state, lam0, lam1, snapshot) -> StepResult``,
    equilibrium at ``lam1`` from the converged ``(u, state)`` at ``lam0``, with
    any retries of its own (the model's history put back with
    ``model.restore(snapshot)`` between them; ``snapshot`` is None for a
    model without the hook). ``StepResult.attempts`` lists the failures of the
    attempts before the last one (recorded when the increment fails).

    Optional: ``remember(step)`` (an accepted increment: force memory, secant
    predictor), ``solve_jump(u, state, lam0, lam1) -> StepResult`` (plain
    Newton, for ``options.jumps``).
    """

    def solve_increment(self, u: Any, state: Any, lam0: float, lam1: float, snapshot: Any) -> StepResult:
        """Equilibrium at ``lam1`` from the converged ``(u, state)`` at ``lam0``."""
        ...


class LoadStepper:
    """Adaptive increments of the load parameter over an :class:`IncrementSolver`.

    Parameters
    ----------
    increments : IncrementSolver
        The solver of one increment.
    options : NewtonOptions
        Its stepping fields: ``initial_increment``, ``min_increment``,
        ``max_increment``, ``cutback``, ``grow``, ``easy_iterations``,
        ``easy_streak``, ``end_snap``, ``end_tolerance``, ``jumps``.
    model : object, optional
        The model whose ``snapshot``/``restore`` hooks (if any) keep its
        history across retries.

    Attributes
    ----------
    increment : float
        The present increment (read by the callbacks, e.g. an event test on
        the increment asked for rather than the one taken at the end).
    easy : int
        Easy increments in a row so far.
    result : RunResult or None
        The run in progress (read by the callbacks: ``cutbacks``).
    model : object
        As given; :meth:`restart` may replace it.
    """

    def __init__(self, increments: Any, options: NewtonOptions, model: Any = None) -> None:
        self.increments = increments
        self.options = options
        self.model = model
        self.increment = float(options.initial_increment)
        self.easy = 0
        self.result: RunResult | None = None
        self._restart: tuple | None = None

    def restart(self, u: Any, state: Any, lam: float, model: Any = None) -> None:
        """Go on from another converged state (called by ``on_converged``: remeshing, insertion).

        After the callback returns, the run continues from ``(u, state)`` at
        ``lam`` (which may lie behind the increment just accepted) of
        ``model`` (default: the same model), keeping the increment and the
        easy streak.
        """
        self._restart = (u, state, float(lam))
        if model is not None:
            self.model = model

    def run(self, u: Any, state: Any, lam_end: float, *, lam_start: float = 0.0,
            increment: float | None = None, nodes: Sequence[float] = (),
            on_converged: Callable[[StepResult], None] | None = None,
            accept: Callable[[StepResult], bool | float | Redo] | None = None,
            stop: Callable[[StepResult], bool] | None = None,
            commit: Callable[[Any], Any] | None = None, keep_steps: bool = True) -> RunResult:
        """Follow the load parameter from ``lam_start`` to ``lam_end`` with adaptive increments.

        Parameters
        ----------
        u, state
            Converged solution and history at ``lam_start``.
        lam_end : float
            Final load parameter (may be below ``lam_start`` for unloading).
        increment : float, optional
            First increment (default ``options.initial_increment``).
        nodes : sequence of float
            Load parameters inside the first increment, solved one after the
            other before it (e.g. geometric nodes of a work integral). Their
            states are accepted (``StepResult.node``: ``on_converged`` is
            called, ``accept`` too, but they count neither as easy increments
            nor for ``stop``); the first failed or rejected node ends them (the
            model restored, not a cut-back). The first increment then ends at
            ``lam_start`` plus the first increment (clipped to ``lam_end``),
            and once it is taken the increment is the first one again.
        on_converged : callable, optional
            Called with each accepted :class:`StepResult` (after ``commit``);
            it may change the model and go on from another state
            (:meth:`restart`).
        accept : callable, optional
            Called with each converged increment before it is accepted; return
            True to accept, a factor in (0, 1) to reject it and retry with the
            increment scaled by it (a cut-back), or a :class:`Redo` to retry
            it with the increment it gives (event location: e.g. a damage onset
            that was overshot, a first touch).
        stop : callable, optional
            Called after each accepted increment; True ends the run there.
        commit : callable, optional
            Turns a converged trial history into the committed one (e.g. the
            model's ``commit``); default: the trial history itself.
        keep_steps : bool
            Keep every accepted :class:`StepResult` in :attr:`RunResult.steps`
            (False: a long run that books its states in ``on_converged``
            does not hold every solution vector).

        Returns
        -------
        RunResult

        Notes
        -----
        Jumps: under displacement control a softening model may have *local*
        limit points (a discretised process zone releasing a node can snap
        back by a small amount). No equilibrium exists just beyond them, so
        cutting the increment back cannot help; with ``options.jumps`` set,
        the run then tries plain Newton (``solve_jump`` of the increment
        solver) to the load parameters ``lam + m * initial_increment`` for
        ``m`` in ``jumps`` and accepts the first that converges
        (``StepResult.jump``). The energy the structure releases in the jump
        is not stored anywhere: an energy balance over the run shows it.

        Raises
        ------
        NonlinearSolverError
            With reason ``min-increment`` when the increment had to be cut below
            ``options.min_increment`` (and no jump converged); the error's
            ``last`` is the last failed attempt. The committed ``(u, state)``
            of the run up to then are in the error's ``result`` attribute.
        """
        o = self.options
        lam = float(lam_start)
        lam_end = float(lam_end)
        direction = 1.0 if lam_end >= lam else -1.0
        d0 = float(o.initial_increment if increment is None else increment)
        d = self.increment = min(max(d0, o.min_increment), o.max_increment)
        out = self.result = RunResult(np.asarray(u, dtype=float).copy(), state, lam)
        tol = 1e-12 * max(abs(lam_end - lam), 1.0) if o.end_tolerance is None else o.end_tolerance
        first = lam + direction * min(d, abs(lam_end - lam))  # the end of the first increment
        inner = [float(v) for v in nodes]
        self._restart = None
        taken = 0  # accepted increments that are not nodes
        self.easy = 0
        remember = getattr(self.increments, "remember", None)
        while direction * (lam_end - lam) > tol:
            d = self.increment
            node = bool(inner)
            target = inner[0] if node else lam + direction * d
            if direction * (lam_end - target) < o.snap:
                target = lam_end
            snap = self._snapshot()
            step = self.increments.solve_increment(out.u, out.state, lam, target, snap)
            if not step.converged:
                out.failures.extend(step.attempts)
            step.node = node
            verdict: bool | float | Redo = True
            if step.converged and accept is not None:
                verdict = accept(step)
                if isinstance(verdict, (bool, np.bool_)) or verdict is None:
                    verdict = bool(verdict)
                elif not isinstance(verdict, Redo) and float(verdict) >= 1.0:
                    verdict = True
            if node and not (step.converged and verdict is True):
                # a node that fails ends the nodes: on to the end of the first increment
                self._restore(snap)
                inner.clear()
                self.increment = direction * (first - lam)
                continue
            if step.converged and verdict is True:
                if remember is not None:
                    remember(step)
                out.u = step.u
                out.state = commit(step.state) if commit is not None else step.state
                lam = target
                out.lam = lam
                if keep_steps:
                    out.steps.append(step)
                if on_converged is not None:
                    on_converged(step)
                lam = self._restarted(out, lam)
                if node:
                    inner.pop(0)
                    if not inner:
                        self.increment = direction * (first - lam)
                    continue
                taken += 1
                if nodes and taken == 1 and abs(target - first) < 1e-12 * abs(d0):
                    self.increment = d = min(max(d0, o.min_increment), o.max_increment)  # back on the schedule
                self.easy = self.easy + 1 if step.iterations <= o.easy_iterations else 0
                if self.easy >= o.easy_streak and d < o.max_increment:
                    self.increment = min(o.max_increment, d * o.grow)
                    self.easy = 0
                if stop is not None and stop(step):
                    out.stopped = True
                    return out
                continue
            self.easy = 0
            self._restore(snap)
            if isinstance(verdict, Redo):  # event location: retry with the increment asked for
                out.failures.append("redo")
                self.increment = float(verdict.increment)
                continue
            out.cutbacks += 1
            if step.converged:  # rejected by accept(): retry with a smaller increment
                factor = float(verdict) if verdict not in (False, None) else o.cutback
                if not 0.0 < factor < 1.0:
                    factor = o.cutback
                out.failures.append("rejected")
                new_d = abs(target - lam) * factor
            else:
                out.failures.append(step.reason)
                new_d = abs(target - lam) * o.cutback
            if new_d < o.min_increment and o.jumps and step.reason != "rejected":
                jumped = self._jump(out, lam, lam_end, direction)
                if jumped is not None:
                    if remember is not None:
                        remember(jumped)
                    out.u = jumped.u
                    out.state = commit(jumped.state) if commit is not None else jumped.state
                    lam = jumped.lam1
                    out.lam = lam
                    if keep_steps:
                        out.steps.append(jumped)
                    out.jumps += 1
                    if on_converged is not None:
                        on_converged(jumped)
                    lam = self._restarted(out, lam)
                    if stop is not None and stop(jumped):
                        out.stopped = True
                        return out
                    self.increment = float(o.initial_increment)
                    continue
            if new_d < o.min_increment:
                why = step.message if not step.converged else "the accept() callback kept rejecting the increment"
                err = NonlinearSolverError(
                    "min-increment",
                    f"the load increment fell below min_increment={o.min_increment:g} at load parameter "
                    f"{lam:.6g} after {out.cutbacks} cut-backs; last failure: "
                    f"{step.reason or 'rejected'}: {why}", step)
                err.result = out  # type: ignore[attr-defined]
                raise err
            self.increment = new_d
        return out

    def _restarted(self, out: RunResult, lam: float) -> float:
        """The load parameter to go on from: ``lam``, or that of a :meth:`restart` (its state put in ``out``)."""
        if self._restart is None:
            return lam
        out.u, out.state, lam = self._restart
        out.lam = lam
        self._restart = None
        return lam

    def _snapshot(self) -> Any:
        """The history the model keeps on itself (``snapshot`` hook), or None."""
        take = getattr(self.model, "snapshot", None)
        return take() if callable(take) and callable(getattr(self.model, "restore", None)) else None

    def _restore(self, snap: Any) -> None:
        if snap is not None:
            self.model.restore(snap)

    def _jump(self, out: RunResult, lam: float, lam_end: float, direction: float) -> StepResult | None:
        """Try the increments ``options.jumps`` (``solve_jump``) beyond a local limit point."""
        o = self.options
        tried = set()
        for m in o.jumps:
            target = lam + direction * m * o.initial_increment
            if direction * (target - lam_end) > 0:
                target = lam_end
            if target in tried:
                continue
            tried.add(target)
            snap = self._snapshot()
            step = self.increments.solve_jump(out.u, out.state, lam, target)
            if not step.converged:
                out.failures.append(f"jump-{step.reason}")
                self._restore(snap)
                continue
            step.jump = True
            return step
        return None


class NewtonSolver(Newton):
    """Newton-Raphson with line search, load stepping, cut-back and growth.

    Takes the parameters of :class:`~crackkit.nonlinear.newton.Newton` (the model,
    the prescribed DOFs and their values, the dead load, the options); :meth:`run`
    steps the load parameter (:class:`LoadStepper` over :meth:`solve_increment`).
    """

    def run(self, u: Any, state: Any, lam_end: float, *, lam_start: float = 0.0,
            increment: float | None = None,
            on_converged: Callable[[StepResult], None] | None = None,
            accept: Callable[[StepResult], bool | float | Redo] | None = None,
            stop: Callable[[StepResult], bool] | None = None,
            commit: Callable[[Any], Any] | None = None) -> RunResult:
        """Follow the load parameter from ``lam_start`` to ``lam_end`` with adaptive increments.

        :meth:`LoadStepper.run` (its parameters, result, notes and errors)
        over this solver's increments; the kept factorisation is released at
        the end.
        """
        try:
            return LoadStepper(self, self.options, self.model).run(
                u, state, lam_end, lam_start=lam_start, increment=increment, on_converged=on_converged,
                accept=accept, stop=stop, commit=commit)
        finally:
            self.close()  # the kept factorisation (reuse_analysis): do not hold its memory after the run

    def solve_increment(self, u: Any, state: Any, lam0: float, lam1: float, snapshot: Any) -> StepResult:
        """:meth:`solve`, retried once with ``options.fallback_line_search`` (the model restored) if it fails."""
        o = self.options
        step = self.solve(u, state, lam0, lam1)
        if not step.converged and o.fallback_line_search not in (None, o.line_search):
            first = step
            if snapshot is not None:
                self.model.restore(snapshot)
            step = self.using(line_search=o.fallback_line_search).solve(u, state, lam0, lam1)
            if not step.converged:
                step.attempts.append(f"{o.line_search}-{first.reason}")
        return step

    def solve_jump(self, u: Any, state: Any, lam0: float, lam1: float) -> StepResult:
        """:meth:`solve` as plain Newton (no line search, ``options.jump_iterations`` iterations)."""
        o = self.options
        return self.using(line_search="none", max_iter=o.jump_iterations).solve(u, state, lam0, lam1)
