"""Step records and energy bookkeeping of a contact run.

:class:`StepRecord` is one converged step (work, stored and dissipated
energies, the energy-balance error, pair resultants, reactions, diagnostics)
and its history row; :class:`ContactResult` the run and its summary;
:func:`_reactions` the reactions at the prescribed dofs of each body and
:func:`_dead_work` the work of the dead loads over the seating step (three-point
rule), both for the energy balance of :func:`crackkit.contact.solver.solve`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bodies import MultiBody
from .diagnostics import DIAGNOSTIC_COLUMNS
from .model import ContactModel

__all__ = ["StepRecord", "ContactResult"]


@dataclass
class StepRecord:
    step: int
    t: float
    iterations: int
    cutbacks: int
    W_ext: float
    U_S: float
    U_f: float
    energy_error: float
    pairs: dict
    reactions: dict
    time_s: float
    residuals: list = field(default_factory=list)
    #: recoverable and dissipated energy of the cohesive interfaces (0 without them)
    U_coh: float = 0.0
    U_G: float = 0.0
    #: whether the model has cohesive interfaces (``row`` then has ``U_coh``, ``U_G``)
    cohesive: bool = False
    #: per-step diagnostics (:func:`crackkit.contact.diagnostics.step_diagnostics`)
    diagnostics: dict = field(default_factory=dict)

    def row(self) -> dict:
        r = {"step": self.step, "t": self.t, "iterations": self.iterations, "cutbacks": self.cutbacks,
             "W_ext": self.W_ext, "U_S": self.U_S, "U_f": self.U_f, "energy_error": self.energy_error,
             "time_s": self.time_s}
        if self.cohesive:
            r["U_coh"] = self.U_coh
            r["U_G"] = self.U_G
        for name, f in self.pairs.items():
            for k in ("normal", "tangential", "active", "slipping", "max_penetration", "max_elastic_slip"):
                r[f"{name}:{k}"] = f[k]
        for k, v in self.reactions.items():
            r[k] = v
        for k in DIAGNOSTIC_COLUMNS:
            r[k] = self.diagnostics.get(k, 0)
        r.update({k: v for k, v in self.diagnostics.items() if k not in r})
        return r


@dataclass
class ContactResult:
    model: ContactModel
    x: np.ndarray
    steps: list[StepRecord] = field(default_factory=list)
    cutbacks: int = 0
    converged: bool = True
    stop_reason: str = "end of schedule"
    extra: dict = field(default_factory=dict)

    @property
    def U_f(self) -> float:
        return self.steps[-1].U_f if self.steps else 0.0

    def summary(self) -> dict:
        last = self.steps[-1] if self.steps else None
        its = [s.iterations for s in self.steps]
        out = {"steps": len(self.steps), "stop_reason": self.stop_reason, "converged": self.converged,
               "cutbacks": self.cutbacks, "newton_iterations": its,
               "mean_iterations": float(np.mean(its)) if its else 0.0}
        if last is not None:
            out.update({"W_ext": last.W_ext, "U_S": last.U_S, "U_f": last.U_f,
                        "max_energy_error": max(s.energy_error for s in self.steps),
                        "pairs": last.pairs, "reactions": last.reactions})
            if self.model.mb.interfaces:
                out.update({"U_coh": last.U_coh, "U_G": last.U_G})
            tot_n = sum(f["normal"] for f in last.pairs.values())
            tot_t = sum(f["tangential"] for f in last.pairs.values())
            out["normal_force"] = tot_n
            out["tangential_force"] = tot_t
            out["max_penetration"] = max((f["max_penetration"] for f in last.pairs.values()), default=0.0)
        out.update(self.extra)
        return out


def _reactions(model: ContactModel, r_int: np.ndarray, fixed: np.ndarray) -> dict:
    out = {}
    for i, b in enumerate(model.mb.bodies):
        lo, hi = model.mb.offsets[i], model.mb.offsets[i] + b.model.n_u
        sel = fixed[(fixed >= lo) & (fixed < hi)]
        rx = r_int[sel[(sel - lo) % 2 == 0]].sum()
        ry = r_int[sel[(sel - lo) % 2 == 1]].sum()
        out[f"{b.name}:Rx"] = float(rx)
        out[f"{b.name}:Ry"] = float(ry)
    return out



def _dead_work(mb: MultiBody, ts: tuple[float, float, float], xs: tuple) -> float:
    """Work of the dead loads from ``ts[1]`` to ``ts[2]``, ``int f(t) . du``.

    ``u(t)`` is the quadratic through the three converged states ``xs`` at
    ``ts`` (distinct times, any spacing); the loads are evaluated exactly at
    three Gauss points of the interval. Third order in the increment, against
    second for the trapezoid; used on the geometric nodes of the seating step.
    """
    t0, t1, t2 = ts
    x0, x1, x2 = xs
    g, w = np.polynomial.legendre.leggauss(3)
    W = 0.0
    for gi, wi in zip(g, w):
        tau = t1 + 0.5 * (gi + 1.0) * (t2 - t1)
        # derivative of the Lagrange quadratic at tau
        d0 = ((tau - t1) + (tau - t2)) / ((t0 - t1) * (t0 - t2))
        d1 = ((tau - t0) + (tau - t2)) / ((t1 - t0) * (t1 - t2))
        d2 = ((tau - t0) + (tau - t1)) / ((t2 - t0) * (t2 - t1))
        du = d0 * x0 + d1 * x1 + d2 * x2
        W += 0.5 * (t2 - t1) * wi * float(mb.f_ext(tau) @ mb.displacement(du))
    return W
