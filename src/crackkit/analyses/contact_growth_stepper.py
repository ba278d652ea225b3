"""Time stepping of one contact model, for the contact-growth analysis.

:class:`_Stepper` runs the contact Newton (:func:`crackkit.contact.solver.increment`)
step by step and books every converged state in the energy book of the
contact analyses, :class:`crackkit.contact.energy.WorkBook` (the one of
:func:`crackkit.contact.solver.solve`): the external work ``W_ext``, the commit
of the friction and cohesive histories, the energies. Used by
:func:`crackkit.analyses.contact_growth.grow_contact`.
"""
from __future__ import annotations

import numpy as np

from ..contact.energy import WorkBook
from ..contact.solver import ContactModel, increment

__all__: list[str] = []


class _Stepper(WorkBook):
    """One model's time stepping on its energy book (:class:`~crackkit.contact.energy.WorkBook`).

    The book's work ``W`` and reference energy ``U0`` (all stored and
    dissipated energy at ``t = 0``) survive remeshing; :meth:`restart`
    re-reads the state of a new model. On top of the book the stepper keeps
    the pair resultants ``forces`` and the diagnostics ``diag`` of the last
    converged state, and ``r_new``, the internal residual of the state of the
    last successful :meth:`attempt`.

    Parameters
    ----------
    model : ContactModel
        The model at ``t``.
    x : numpy.ndarray
        Its converged state.
    t : float
        The time.
    max_iter, rtol, backend
        Newton controls of :func:`crackkit.contact.solver.increment`.
    """

    def __init__(self, model: ContactModel, x: np.ndarray, t: float, *, max_iter: int, rtol: float, backend: str):
        self.max_iter, self.rtol, self.backend = max_iter, rtol, backend
        super().__init__(model, x, t)

    def restart(self, model: ContactModel, x: np.ndarray, t: float) -> None:
        """Make ``x`` at ``t`` of ``model`` the last converged state (``W``, ``U0`` kept)."""
        super().restart(model, x, t)
        self.r_new = self.r_int
        self.forces = {pr.name: pr.forces() for pr in model.pairs}
        #: diagnostics of the last converged state (:meth:`ContactModel.diagnostics`)
        self.diag = model.diagnostics(x)

    @property
    def state(self) -> dict:
        """The last converged state: ``t``, ``x``, ``r_int``, ``f``, ``fixed``, ``rig``, ``off`` (a new dict)."""
        return {"t": self.t, "x": self.x, "r_int": self.r_int, "f": self.f, "fixed": self.fixed, "rig": self.rig,
                "off": self.off}

    def attempt(self, t_new: float, predictor: bool = True):
        """One increment to ``t_new`` (:func:`crackkit.contact.solver.increment`: secant guess first).

        Returns ``(ok, x, iterations, message, snapshot)``.
        """
        m = self.model
        snap = m.snapshot()
        guess = None
        if predictor and self.x_prev is not None and self.t > self.t_prev:
            guess = self.x + (t_new - self.t) / (self.t - self.t_prev) * (self.x - self.x_prev)
        ok, x, its, _, why = increment(m, self.x, t_new, snap, guess=guess, max_iter=self.max_iter,
                                       rtol=self.rtol, backend=self.backend)
        if ok:  # the trial histories and contact points of the converged state
            self.r_new, _, _ = m.residual(x, t_new, tangent=False)
            self.diag = m.diagnostics(x)
        return ok, x, its, why, snap

    def accept(self, x_new: np.ndarray, t_new: float) -> dict:
        """Book the step to ``x_new`` of the last :meth:`attempt` (:meth:`WorkBook.step`); its energies."""
        e = self.step(x_new, t_new, self.r_new)
        self.forces = {pr.name: pr.forces() for pr in self.model.pairs}
        return e
