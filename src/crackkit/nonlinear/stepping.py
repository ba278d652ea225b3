"""The load stepper of the one Newton: cut-back, regrowth, event location and jumps over limit points.

:class:`NewtonSolver` is :class:`~crackkit.nonlinear.newton.Newton` with
:meth:`NewtonSolver.run`: follow the load parameter with adaptive increments.
A failed increment is retried once with the fallback line search, then cut
back by ``cutback`` (down to ``min_increment``); after ``easy_streak``
increments in a row of at most ``easy_iterations`` iterations the increment
grows by ``grow`` (up to ``max_increment``). A model that keeps history on
itself (``snapshot``/``restore``, see :mod:`crackkit.nonlinear.protocol`) is
restored before every retry. Under displacement control a softening model may
have local limit points; ``jumps`` then tries plain Newton beyond them.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .newton import Newton
from .options import NonlinearSolverError, RunResult, StepResult

__all__ = ["NewtonSolver"]


class NewtonSolver(Newton):
    """Newton-Raphson with line search, load stepping, cut-back and growth.

    Takes the parameters of :class:`~crackkit.nonlinear.newton.Newton` (the model,
    the prescribed DOFs and their values, the dead load, the options); :meth:`run`
    steps the load parameter.
    """

    def run(self, u: Any, state: Any, lam_end: float, *, lam_start: float = 0.0,
            increment: float | None = None,
            on_converged: Callable[[StepResult], None] | None = None,
            accept: Callable[[StepResult], bool | float] | None = None,
            stop: Callable[[StepResult], bool] | None = None,
            commit: Callable[[Any], Any] | None = None) -> RunResult:
        """Follow the load parameter from ``lam_start`` to ``lam_end`` with adaptive increments.

        Parameters
        ----------
        u, state
            Converged solution and history at ``lam_start``.
        lam_end : float
            Final load parameter (may be below ``lam_start`` for unloading).
        increment : float, optional
            First increment (default ``options.initial_increment``).
        on_converged : callable, optional
            Called with each accepted :class:`StepResult` (after ``commit``).
        accept : callable, optional
            Called with each converged increment before it is accepted; return
            True to accept, or a factor in (0, 1) to reject it and retry with the
            increment scaled by it (event location: e.g. a damage onset that was
            overshot).
        stop : callable, optional
            Called after each accepted increment; True ends the run there.
        commit : callable, optional
            Turns a converged trial history into the committed one (e.g. the
            model's ``commit``); default: the trial history itself.

        Returns
        -------
        RunResult

        Notes
        -----
        Jumps: under displacement control a softening model may have *local*
        limit points (a discretised process zone releasing a node can snap
        back by a small amount). No equilibrium exists just beyond them, so
        cutting the increment back cannot help; with ``options.jumps`` set,
        the run then tries plain Newton (no line search, up to
        ``jump_iterations`` iterations) to the load parameters
        ``lam + m * initial_increment`` for ``m`` in ``jumps`` and accepts the
        first that converges (``StepResult.jump``). The energy the structure
        releases in the jump is not stored anywhere: an energy balance over the
        run shows it (it is what a dynamic analysis would dissipate).

        Raises
        ------
        NonlinearSolverError
            With reason ``min-increment`` when the increment had to be cut below
            ``options.min_increment`` (and no jump converged); the error's ``last`` is the last failed
            attempt. The committed ``(u, state)`` of the run up to then are in
            the error's ``result`` attribute.
        """
        try:
            return self._run(u, state, lam_end, lam_start=lam_start, increment=increment,
                             on_converged=on_converged, accept=accept, stop=stop, commit=commit)
        finally:
            self.close()  # the kept factorisation (reuse_analysis): do not hold its memory after the run

    def _run(self, u: Any, state: Any, lam_end: float, *, lam_start: float, increment: float | None,
             on_converged: Callable[[StepResult], None] | None, accept: Callable[[StepResult], bool | float] | None,
             stop: Callable[[StepResult], bool] | None, commit: Callable[[Any], Any] | None) -> RunResult:
        """The body of :meth:`run`."""
        o = self.options
        lam = float(lam_start)
        lam_end = float(lam_end)
        direction = 1.0 if lam_end >= lam else -1.0
        d = float(o.initial_increment if increment is None else increment)
        d = min(max(d, o.min_increment), o.max_increment)
        out = RunResult(np.asarray(u, dtype=float).copy(), state, lam)
        span = max(abs(lam_end - lam), 1.0)
        easy = 0
        while direction * (lam_end - lam) > 1e-12 * span:
            target = lam + direction * d
            if direction * (lam_end - target) < o.snap:
                target = lam_end
            snap = self._snapshot()
            step = self.solve(out.u, out.state, lam, target)
            if not step.converged and o.fallback_line_search not in (None, o.line_search):
                first = step
                self._restore(snap)
                step = self.using(line_search=o.fallback_line_search).solve(out.u, out.state, lam, target)
                if not step.converged:
                    out.failures.append(f"{o.line_search}-{first.reason}")
            verdict: bool | float = True
            if step.converged and accept is not None:
                verdict = accept(step)
                if isinstance(verdict, (bool, np.bool_)) or verdict is None:
                    verdict = bool(verdict)
                elif float(verdict) >= 1.0:
                    verdict = True
            if step.converged and verdict is True:
                self.remember(step)
                out.u = step.u
                out.state = commit(step.state) if commit is not None else step.state
                lam = target
                out.lam = lam
                out.steps.append(step)
                if on_converged is not None:
                    on_converged(step)
                easy = easy + 1 if step.iterations <= o.easy_iterations else 0
                if easy >= o.easy_streak and d < o.max_increment:
                    d = min(o.max_increment, d * o.grow)
                    easy = 0
                if stop is not None and stop(step):
                    out.stopped = True
                    return out
                continue
            out.cutbacks += 1
            easy = 0
            self._restore(snap)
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
                    self.remember(jumped)
                    out.u = jumped.u
                    out.state = commit(jumped.state) if commit is not None else jumped.state
                    lam = jumped.lam1
                    out.lam = lam
                    out.steps.append(jumped)
                    out.jumps += 1
                    if on_converged is not None:
                        on_converged(jumped)
                    if stop is not None and stop(jumped):
                        out.stopped = True
                        return out
                    d = float(o.initial_increment)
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
            d = new_d
        return out

    def _snapshot(self) -> Any:
        """The history the model keeps on itself (``snapshot`` hook), or None."""
        take = getattr(self.model, "snapshot", None)
        return take() if callable(take) and callable(getattr(self.model, "restore", None)) else None

    def _restore(self, snap: Any) -> None:
        if snap is not None:
            self.model.restore(snap)

    def _jump(self, out: "RunResult", lam: float, lam_end: float, direction: float) -> StepResult | None:
        """Try the increments ``options.jumps`` (plain Newton, no line search) beyond a local limit point."""
        o = self.options
        saved = (o.line_search, o.max_iter)
        try:
            o.line_search, o.max_iter = "none", o.jump_iterations
            tried = set()
            for m in o.jumps:
                target = lam + direction * m * o.initial_increment
                if direction * (target - lam_end) > 0:
                    target = lam_end
                if target in tried:
                    continue
                tried.add(target)
                snap = self._snapshot()
                step = self.solve(out.u, out.state, lam, target)
                if not step.converged:
                    out.failures.append(f"jump-{step.reason}")
                    self._restore(snap)
                    continue
                step.jump = True
                return step
        finally:
            o.line_search, o.max_iter = saved
        return None


