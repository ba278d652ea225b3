"""Line searches of the one Newton: the energy (Crisfield) and the residual (Armijo) searches.

Both take ``evaluate(eta) -> (r, trial)`` (the full residual and trial history
at ``u + eta du``, or ``(None, None)`` where the model cannot be evaluated or
the residual is not finite) and return ``(eta, r, trial, ok, failure_reason)``.
"""
from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .options import NewtonOptions

__all__ = ["line_search", "step_lengths"]

Evaluate = Callable[[float], tuple[Any, Any]]
Outcome = tuple[float, Any, Any, bool, str]


def line_search(kind: str, evaluate: Evaluate, du: np.ndarray, free: np.ndarray, s0: float, rn: float,
                o: NewtonOptions) -> Outcome:
    """Step length along ``du``.

    Parameters
    ----------
    kind : {"energy", "residual", "none"}
        See :class:`~crackkit.nonlinear.options.NewtonOptions` ``line_search``.
    evaluate : callable
        ``evaluate(eta) -> (r, trial)``, ``(None, None)`` on failure.
    du : ndarray
        The Newton direction on the free DOFs.
    free : ndarray of int
        The free DOFs.
    s0 : float
        ``du . r_f(u)`` (negative for a descent direction of the energy).
    rn : float
        ``|r_f(u)|``.
    o : NewtonOptions

    Returns
    -------
    tuple
        ``(eta, r, trial, ok, failure_reason)``; ``r`` and ``trial`` are None
        when the step was not evaluated (``kind="none"``, a full step).
    """
    if kind == "none":
        return 1.0, None, None, True, ""
    if kind == "energy":
        return _energy(evaluate, du, free, s0, o)
    return _residual(evaluate, free, rn, o)


def _energy(evaluate: Evaluate, du: np.ndarray, free: np.ndarray, s0: float, o: NewtonOptions) -> Outcome:
    """A zero of ``s(eta) = du . r(u + eta du)``: extrapolation once, then regula falsi (Illinois)."""
    if not s0 < 0.0:  # not a descent direction of the energy: take the full step
        return 1.0, None, None, True, ""
    eta1 = 1.0
    r1, t1 = evaluate(eta1)
    if r1 is None:
        return _backtrack_nonfinite(evaluate, o)
    s1 = float(du @ r1[free])
    if abs(s1) <= o.ls_tol * abs(s0):
        return 1.0, r1, t1, True, ""
    # bracket the zero of s(eta): (0, s0 < 0) and (eta, s(eta))
    ea, sa, eb, sb = 0.0, s0, eta1, s1
    best = (abs(s1), eta1, r1, t1)
    if sb < 0.0:  # extrapolate once towards the zero
        e2 = min(o.ls_max_step, eb * sa / (sa - sb) if sa != sb else o.ls_max_step)
        e2 = max(e2, eb)
        if e2 > eb:
            r2, t2 = evaluate(e2)
            if r2 is not None:
                s2 = float(du @ r2[free])
                if abs(s2) < best[0]:
                    best = (abs(s2), e2, r2, t2)
                if abs(s2) <= o.ls_tol * abs(s0):
                    return e2, r2, t2, True, ""
                if s2 > 0.0:
                    ea, sa, eb, sb = eb, sb, e2, s2
        if sb < 0.0:
            return best[1], best[2], best[3], True, ""
    side = 0
    for _ in range(o.ls_max - 1):
        e = (ea * sb - eb * sa) / (sb - sa)
        e = min(max(e, ea + 0.05 * (eb - ea)), eb - 0.05 * (eb - ea))
        rr, tr = evaluate(e)
        if rr is None:
            eb, sb = e, abs(sa)
            continue
        s = float(du @ rr[free])
        if abs(s) < best[0]:
            best = (abs(s), e, rr, tr)
        if abs(s) <= o.ls_tol * abs(s0):
            return e, rr, tr, True, ""
        if s < 0.0:
            ea, sa = e, s
            if side == -1:
                sb *= 0.5
            side = -1
        else:
            eb, sb = e, s
            if side == 1:
                sa *= 0.5
            side = 1
    if best[1] >= o.ls_min and best[0] < abs(s0):
        return best[1], best[2], best[3], True, ""
    return 0.0, None, None, False, ""


def _residual(evaluate: Evaluate, free: np.ndarray, rn: float, o: NewtonOptions) -> Outcome:
    """Backtracking on ``phi = |r_f|^2``: Armijo with ``c = 1e-4`` and quadratic interpolation."""
    phi0 = rn * rn
    eta = 1.0
    best = None
    for _ in range(o.ls_max):
        rr, tr = evaluate(eta)
        if rr is None:
            eta *= 0.5
            if eta < o.ls_min:
                break
            continue
        phi = float(rr[free] @ rr[free])
        if best is None or phi < best[0]:
            best = (phi, eta, rr, tr)
        if phi <= (1.0 - 2e-4 * eta) * phi0:
            return eta, rr, tr, True, ""
        # minimiser of the quadratic through phi0, phi'(0) = -2 phi0 and phi(eta)
        denom = phi - phi0 + 2.0 * eta * phi0
        e_new = eta * eta * phi0 / denom if denom > 0 else 0.5 * eta
        eta = float(np.clip(e_new, 0.1 * eta, 0.5 * eta))
        if eta < o.ls_min:
            break
    if best is not None and best[0] < phi0 and best[1] >= o.ls_min:
        return best[1], best[2], best[3], True, ""
    return 0.0, None, None, False, ""


def _backtrack_nonfinite(evaluate: Evaluate, o: NewtonOptions) -> Outcome:
    """Halve the step until the model can be evaluated (a full step left its domain)."""
    eta = 0.5
    while eta >= o.ls_min:
        rr, tr = evaluate(eta)
        if rr is not None:
            return eta, rr, tr, True, ""
        eta *= 0.5
    return 0.0, None, None, False, "non-finite residual along the whole Newton direction"


def step_lengths(evaluate: Evaluate, free: np.ndarray, steps: tuple, rn: float) -> float:
    """The cycling fallback by step lengths (``NewtonOptions.cycle_steps``).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(eta) -> (r, trial)``, ``(None, None)`` on failure.
    free : ndarray of int
        The free DOFs.
    steps : tuple of float
        The step lengths, in the order they are tried (e.g. ``(1, 0.5, 0.25, 0.125)``).
    rn : float
        ``|r_f(u)|``, the residual norm to lower.

    Returns
    -------
    float
        The first step length whose residual norm is below ``rn``, else the
        one with the smallest residual norm (the first one if none could be
        evaluated): a point flipping between two branches (stick and slip,
        open and closed) makes the Newton orbit a kink of the residual, which
        a shorter step breaks.
    """
    best = (np.inf, float(steps[0]))
    for alpha in steps:
        rr, _ = evaluate(alpha)
        if rr is None:
            continue
        nt = float(np.linalg.norm(rr[free]))
        if nt < best[0]:
            best = (nt, alpha)
        if nt < rn:
            break
    return best[1]
