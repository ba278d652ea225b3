"""Per-step diagnostics of a contact solve and the event counters of its Newton.

Within one increment the :class:`EventTracker` of a :class:`~crackkit.contact.solver.ContactModel`
compares the contact state of successive tangent evaluations (the Newton
iterations) on the fixed key grid of each pair
(:meth:`~crackkit.contact.segment.ContactPair.key_state`): a key that opens or
closes is an *active-set flip*, one that stays closed and changes between
stick and slip a *stick/slip flip*. :func:`step_diagnostics` adds, at a state,
the slave points found inside a master body (the inside test of
:func:`~crackkit.contact.search.closest_master`), the deepest penetration
over the slave element size and the smallest ``det F`` of the bodies
(``det(I + grad u)`` at the quadrature points, for small-strain bodies too).
:func:`diagnose` turns them into the reasons a failing step gives.
"""
from __future__ import annotations

from typing import Any, Sequence

import numpy as np

__all__ = ["EventTracker", "min_det_f", "pair_diagnostics", "step_diagnostics", "diagnose", "DIAGNOSTIC_COLUMNS",
           "PENETRATION_LIMIT"]

#: the columns every contact ``history.csv`` row carries
DIAGNOSTIC_COLUMNS = ("active_flips", "slip_flips", "inside_points", "penetration_over_h", "min_det_F")

#: a penetration beyond this fraction of the slave element size is reported as a failure cause
PENETRATION_LIMIT = 0.1


class EventTracker:
    """Active-set and stick/slip flips between the Newton iterations of one increment.

    Parameters
    ----------
    n_pairs : int
        Number of contact pairs.
    """

    def __init__(self, n_pairs: int) -> None:
        self.n_pairs = int(n_pairs)
        self.reset()

    def reset(self) -> None:
        """Forget the states and the counts (the start of an increment)."""
        self._state: list[tuple[np.ndarray, np.ndarray] | None] = [None] * self.n_pairs
        self.active_flips = 0
        self.slip_flips = 0
        #: flips (active + stick/slip) made by each evaluation of the increment
        self.per_evaluation: list[int] = []

    def update(self, pairs: Sequence[Any]) -> int:
        """Compare the pairs' last evaluation with the previous one; the number of flips it made."""
        if len(pairs) != self.n_pairs:
            self.n_pairs = len(pairs)
            self._state = [None] * self.n_pairs
        made = 0
        for k, pr in enumerate(pairs):
            act, slip = pr.key_state()
            old = self._state[k]
            if old is not None and len(old[0]) == len(act):
                a = int(np.count_nonzero(old[0] != act))
                s = int(np.count_nonzero(old[0] & act & (old[1] != slip)))
                self.active_flips += a
                self.slip_flips += s
                made += a + s
            self._state[k] = (act, slip)
        self.per_evaluation.append(made)
        return made

    @property
    def last(self) -> int:
        """Flips made by the last evaluation (0 before any)."""
        return self.per_evaluation[-1] if self.per_evaluation else 0


def min_det_f(model: Any, x: np.ndarray) -> tuple[float, str]:
    """Smallest ``det(I + grad u)`` over the quadrature points of the bodies, and the body's name."""
    mb = model.mb
    best, where = np.inf, ""
    for i, b in enumerate(mb.bodies):
        H = b.model.grad_u(np.asarray(x[mb.offsets[i]:mb.offsets[i + 1]], float))
        J = (1.0 + H[0, 0]) * (1.0 + H[1, 1]) - H[0, 1] * H[1, 0]
        j = float(J.min()) if J.size else np.inf
        if j < best:
            best, where = j, b.name
    return float(best), where


def pair_diagnostics(pair: Any) -> dict:
    """Inside points, the deepest penetration over the slave element size and where it is (last evaluation)."""
    pts = pair.last
    if pts is None or len(pts.gap) == 0:
        return {"inside_points": 0, "penetration_over_h": 0.0, "where": (np.nan, np.nan)}
    ratio = -pts.gap / pair.slave.L0[pts.facet]
    k = int(np.argmax(ratio))
    inside = int(np.count_nonzero(pts.inside)) if len(pts.inside) == len(pts.gap) else 0
    return {"inside_points": inside, "penetration_over_h": float(max(ratio[k], 0.0)),
            "where": (float(pts.x[k, 0]), float(pts.x[k, 1]))}


def step_diagnostics(model: Any, x: np.ndarray) -> dict:
    """The diagnostic columns at the state of the pairs' last evaluation (``x`` for ``det F``).

    Returns
    -------
    dict
        :data:`DIAGNOSTIC_COLUMNS` (flips counted over the increment so far),
        ``"{pair}:inside_points"`` and ``"{pair}:penetration_over_h"`` per pair.
    """
    tr = model.tracker
    out: dict = {"active_flips": tr.active_flips, "slip_flips": tr.slip_flips, "inside_points": 0,
                 "penetration_over_h": 0.0}
    for pr in model.pairs:
        d = pair_diagnostics(pr)
        out["inside_points"] += d["inside_points"]
        out["penetration_over_h"] = max(out["penetration_over_h"], d["penetration_over_h"])
        out[f"{pr.name}:inside_points"] = d["inside_points"]
        out[f"{pr.name}:penetration_over_h"] = d["penetration_over_h"]
    out["min_det_F"] = min_det_f(model, x)[0]
    return out


def diagnose(model: Any, x: np.ndarray, start_inside: int | None = None) -> str:
    """Which diagnostics went wrong at the state ``x`` of a failing iteration, and where ("" if none).

    Reported: ``det F <= 0`` (an inverted element: the body), a penetration
    beyond :data:`PENETRATION_LIMIT` of the slave element size (the pair and
    the point), flips in the last three iterations (the active set or the
    stick/slip state still switching) and points found inside a master body
    since the first iteration (``start_inside``: their number then).
    """
    why = []
    j, body = min_det_f(model, x)
    if j <= 0:
        why.append(f"det F = {j:.3g} <= 0 in body {body!r}")
    inside = 0
    for pr in model.pairs:
        d = pair_diagnostics(pr)
        inside += d["inside_points"]
        if d["penetration_over_h"] > PENETRATION_LIMIT:
            why.append(f"penetration {d['penetration_over_h']:.3g} of the slave element size on pair "
                       f"{pr.name!r} at ({d['where'][0]:.4g}, {d['where'][1]:.4g})")
    recent = model.tracker.per_evaluation[-3:]
    if sum(recent) > 0:
        why.append(f"the contact set still switches ({sum(recent)} active-set / stick-slip flips over the "
                   f"last {len(recent)} iterations; {model.tracker.active_flips} + {model.tracker.slip_flips} "
                   f"in the step)")
    if start_inside is not None and inside > start_inside:
        why.append(f"{inside - start_inside} slave points newly found inside a master body")
    return "; ".join(why)
