"""Step records and the energy book of a contact run.

:class:`StepRecord` is one converged step (work, stored and dissipated
energies, the energy-balance error, pair resultants, reactions, diagnostics)
and its history row; :class:`ContactResult` the run and its summary;
:class:`WorkBook` the one energy book of the contact analyses
(:func:`crackkit.contact.solver.solve` and the contact-growth analysis,
:mod:`crackkit.analyses.contact_growth`): the last converged state, the
external work ``W_ext`` of a step to a new one (trapezoidal; the dead loads of
the seating step by the three-point rule of :func:`_dead_work`), the commit of
the friction and cohesive histories and the energies of the new state;
:func:`_reactions` the reactions at the prescribed dofs of each body.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .bodies import MultiBody
from .diagnostics import DIAGNOSTIC_COLUMNS
from .model import ContactModel

__all__ = ["StepRecord", "ContactResult", "WorkBook"]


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


class WorkBook:
    """The energy book of one contact model: work integral, history commits, energies.

    Holds the last converged state (time ``t``, solution ``x``, internal
    residual ``r_int`` -- read at the prescribed dofs -- dead loads ``f``,
    prescribed dofs ``fixed``, forces ``rig`` and offsets ``off`` of the rigid
    surfaces, and the state before it, ``t_prev``, ``x_prev``), the external
    work ``W`` up to it and the reference energy ``U0`` (all stored and
    dissipated energy at the first state). :meth:`step` books the work of a
    step to a new converged state, commits the friction and cohesive
    histories and moves the state on. ``W`` and ``U0`` survive
    :meth:`restart` (remeshing: the state of a new model).

    ``W_ext`` is the work of the reactions at the dofs prescribed at both ends
    of a step, of the dead loads and of the contact forces on moving rigid
    surfaces, each by the trapezoidal rule in time (the dead loads of the
    seating step optionally by the three-point rule of :func:`_dead_work`);
    ``U_S = U_el - U0`` with ``U_el`` the strain energy of the bodies plus the
    penalty energy of the contact layer, and the balance reads
    ``W_ext = U_S + U_coh + U_G + U_f``.

    Parameters
    ----------
    model : ContactModel
        The model at the first state.
    x : numpy.ndarray
        The first (converged) state, at time ``t``; its stored and dissipated
        energy is ``U0``.
    t : float
        Its time.
    """

    def __init__(self, model: ContactModel, x: np.ndarray, t: float = 0.0) -> None:
        self.W = 0.0
        self.U0 = 0.0
        self.restart(model, x, t)
        e = self.energies(x)
        self.U0 = e["U_el"] + e["U_coh"] + e["U_G"]

    def restart(self, model: ContactModel, x: np.ndarray, t: float) -> None:
        """Make ``x`` at ``t`` of ``model`` the last converged state (``W``, ``U0`` kept).

        Evaluates the residual at ``x`` (and so the contact points of the
        pairs); the state before it is forgotten.
        """
        mb = model.mb
        self.model = model
        self.fixed, _ = mb.fixed(t)
        self.r_int, _, _ = model.residual(x, t, tangent=False)
        self.t, self.x, self.f = t, x, mb.f_ext(t)
        self.rig, self.off = model.rigid_forces(), model.rigid_offsets(t)
        self.t_prev: float | None = None
        self.x_prev: np.ndarray | None = None

    def energies(self, x: np.ndarray, U_el: float | None = None) -> dict:
        """The energies of the evaluated state ``x`` at the committed histories.

        Parameters
        ----------
        x : numpy.ndarray
            The state, its contact points evaluated last.
        U_el : float, optional
            ``U_el`` if already known (read before a commit); by default
            evaluated now.

        Returns
        -------
        dict
            ``U_el`` (strain energy of the bodies plus the penalty energy at the
            last evaluated contact points), ``U_coh``, ``U_G`` (cohesive,
            recoverable and dissipated), ``U_f`` (friction dissipation) and
            ``U_S = U_el - U0``.
        """
        m, mb = self.model, self.model.mb
        if U_el is None:
            U_el = mb.energy(x) + m.stored_energy()
        return {"U_el": U_el, "U_coh": mb.cohesive_energy(x), "U_G": mb.cohesive_dissipation(),
                "U_f": float(sum(pr.dissipation for pr in m.pairs)), "U_S": U_el - self.U0}

    def _work(self, x_new: np.ndarray, t_new: float, r_int: np.ndarray, three_point: bool) -> tuple:
        """``W`` plus the work of the step to ``x_new``, and the new state's ``fixed``, ``f``, ``rig``, ``off``."""
        m, mb = self.model, self.model.mb
        fixed, _ = mb.fixed(t_new)
        f_new = mb.f_ext(t_new)
        dx = x_new - self.x
        both = np.intersect1d(fixed, self.fixed)
        W = self.W + 0.5 * float((r_int[both] + self.r_int[both]) @ dx[both])
        if three_point and self.x_prev is not None:
            W += _dead_work(mb, (self.t_prev, self.t, t_new), (self.x_prev, self.x, x_new))
        else:
            W += 0.5 * float((f_new + self.f) @ dx)
        rig, off = m.rigid_forces(), m.rigid_offsets(t_new)
        for a, b, o1, o0 in zip(rig, self.rig, off, self.off):
            W += 0.5 * float((a + b) @ (o1 - o0))
        return W, fixed, f_new, rig, off

    def commit(self, x: np.ndarray, t: float) -> dict:
        """Commit the friction (dissipation, anchors) and cohesive histories at the evaluated state ``x``.

        The contact points of the pairs and the trial cohesive history must be
        those of ``x`` at ``t``. Returns :meth:`energies` after the commit,
        with ``U_el`` (the penalty energy of the layer) read before it.
        """
        m, mb = self.model, self.model.mb
        U_el = mb.energy(x) + m.stored_energy()
        off = m.rigid_offsets(t)
        for pr in m.pairs:
            pr.commit(mb.displacement(x), off[-1 - pr.master.owner] if pr.master.owner < 0 else None)
        for _, ci in mb.interfaces:
            ci.commit()
        return self.energies(x, U_el)

    def step(self, x_new: np.ndarray, t_new: float, r_int: np.ndarray, *, three_point: bool = False) -> dict:
        """Book the step to the converged ``x_new``: work, commits; the new state becomes the last.

        Parameters
        ----------
        x_new : numpy.ndarray
            The new converged state; the contact points of the pairs and the
            trial cohesive history must be those of ``x_new`` (its residual
            evaluated last).
        t_new : float
            Its time.
        r_int : numpy.ndarray
            The internal residual at ``x_new`` (``model.residual(x_new, t_new)``).
        three_point : bool
            The work of the dead loads by :func:`_dead_work` (the quadratic
            through the previous, the last and the new state: the seating step)
            instead of the trapezoid; used only when there is a previous state.

        Returns
        -------
        dict
            The energies of :meth:`commit`, ``W_ext`` and the relative error of
            the balance, ``energy_error = |W_ext - U_S - U_coh - U_G - U_f| /
            max(|W_ext|, |U_S| + |U_coh| + |U_G| + |U_f|)``.
        """
        W, fixed, f_new, rig, off = self._work(x_new, t_new, r_int, three_point)
        e = self.commit(x_new, t_new)
        self.t_prev, self.x_prev = self.t, self.x
        self.t, self.x, self.r_int, self.f, self.fixed, self.rig, self.off = t_new, x_new, r_int, f_new, fixed, rig, off
        self.W = W
        U = abs(e["U_S"]) + abs(e["U_coh"]) + abs(e["U_G"]) + abs(e["U_f"])
        e["W_ext"] = W
        e["energy_error"] = abs(W - e["U_S"] - e["U_coh"] - e["U_G"] - e["U_f"]) / max(abs(W), U, 1e-300)
        return e
