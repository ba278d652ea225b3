"""The mechanisms the contact Newton brought into crackkit.nonlinear (NewtonOptions and protocol hooks)."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp

from crackkit.errors import ParameterError
from crackkit.nonlinear import Newton, NewtonOptions


class OneDof:
    """``r = g(x) - f`` on DOF 1 (DOF 0 fixed at zero); ``g`` raises outside its domain."""

    def __init__(self, g, dg, domain=lambda x: True):
        self.ndofs = 2
        self.g, self.dg, self.domain = g, dg, domain

    def residual_and_tangent(self, u, state, *, tangent=True):
        x = float(u[1])
        if not self.domain(x):
            raise FloatingPointError(f"x = {x:.3g} is outside the domain")
        r = np.array([0.0, self.g(x)])
        K = sp.csr_matrix(np.array([[1.0, 0.0], [0.0, self.dg(x)]]))
        return r, (K if tangent is not False else None), {"x": x}


def _hyperbola():
    """``r = 1 - 1/x`` (root 1), defined for x > 0: from x = 3 the full Newton step lands at -3."""
    return OneDof(lambda x: 1.0 - 1.0 / x, lambda x: 1.0 / x**2, lambda x: x > 0.0)


def test_an_update_that_leaves_the_domain_fails_or_is_halved():
    u0 = np.array([0.0, 3.0])
    st = Newton(_hyperbola(), [0], [0.0], line_search="none").solve(u0, None, 0.0, 0.0)
    assert not st.converged and st.reason == "non-finite" and "outside the domain" in st.cause
    st = Newton(_hyperbola(), [0], [0.0], line_search="none", halve_on_error=8).solve(u0, None, 0.0, 0.0)
    assert st.converged and st.u[1] == pytest.approx(1.0, rel=1e-10)


def test_backtracking_rescues_a_full_step_that_grows_the_residual():
    """``atan`` from x = 1.5: the plain Newton diverges, the halved step converges."""
    m = OneDof(math.atan, lambda x: 1.0 / (1.0 + x * x))
    u0 = np.array([0.0, 1.5])
    plain = Newton(m, [0], [0.0], line_search="none", max_iter=10, divergence=None).solve(u0, None, 0.0, 0.0)
    assert not plain.converged
    st = Newton(m, [0], [0.0], line_search="backtrack", ls_max=3, max_iter=10).solve(u0, None, 0.0, 0.0)
    assert st.converged and abs(st.u[1]) < 1e-10 and st.iterations <= 5


class Chatter:
    """``k u + s eps = f`` with a switch ``s = +-1`` flipping at every tangent evaluation."""

    def __init__(self, eps=1e-3):
        self.ndofs, self.eps, self.s, self.flips = 2, eps, 1.0, 0

    def residual_and_tangent(self, u, state, *, tangent=True):
        if tangent is not False:
            self.s, self.flips = -self.s, 1
        r = np.array([0.0, 2.0 * u[1] + self.s * self.eps])
        return r, sp.csr_matrix(np.diag([1.0, 2.0])), None

    def events(self, trial):
        return self.flips


def test_a_state_stalled_on_events_is_accepted_below_event_rtol():
    kw = dict(line_search="none", max_iter=20, tolerance="max", energy_test=False)
    st = Newton(Chatter(), [0], [0.0], f_ext=[0.0, 4.0], **kw).solve(np.zeros(2), None, 0.0, 1.0)
    assert not st.converged and not st.event_accepted
    st = Newton(Chatter(), [0], [0.0], f_ext=[0.0, 4.0], event_rtol=1e-3, event_after=8, cycle_window=3,
                **kw).solve(np.zeros(2), None, 0.0, 1.0)
    assert st.converged and st.event_accepted and st.iterations == 8
    assert st.residuals[-1] <= 1e-3 * 4.0


class SlowThroughSwitches:
    """``2 u = f`` solved with the tangent 5 (residual x 0.6 per iteration), its events switching or not."""

    def __init__(self, switching: bool):
        self.ndofs, self.switching = 2, switching

    def residual_and_tangent(self, u, state, *, tangent=True):
        return np.array([0.0, 2.0 * u[1]]), sp.csr_matrix(np.diag([1.0, 5.0])), None

    def events(self, trial):
        return int(self.switching)


@pytest.mark.parametrize("switching", [True, False])
def test_the_budget_spent_while_events_switch_is_accepted_below_event_rtol(switching):
    # 0.6**20 = 3.7e-5 of the force 4: below event_rtol, far above rtol, and never stalled (no cycling),
    # so only the end of the budget with the events still switching accepts it
    kw = dict(line_search="none", max_iter=20, tolerance="max", energy_test=False, event_rtol=1e-3,
              event_after=8, cycle_window=3)
    st = Newton(SlowThroughSwitches(switching), [0], [0.0], f_ext=[0.0, 4.0], **kw).solve(
        np.zeros(2), None, 0.0, 1.0)
    assert st.converged is switching and st.event_accepted is switching
    assert st.residuals[-1] == pytest.approx(4.0 * 0.6**20, rel=1e-9)
    if switching:
        assert st.iterations == 20 and st.u[1] == pytest.approx(2.0 * (1 - 0.6**20), rel=1e-12)


class Uzawa:
    """A spring held at ``u = 1`` by a penalty ``k_p`` with a multiplier: ``r = k u + <lam + k_p (u - 1)>``."""

    def __init__(self, kp=10.0, tol=1e-6):
        self.ndofs, self.kp, self.tol, self.lam, self.updates = 2, kp, tol, 0.0, 0
        self.x = 0.0

    def residual_and_tangent(self, u, state, *, tangent=True):
        self.x = float(u[1])
        p = self.lam + self.kp * (self.x - 1.0)
        r = np.array([0.0, 1.0 * self.x + max(p, 0.0)])
        K = sp.csr_matrix(np.diag([1.0, 1.0 + (self.kp if p > 0 else 0.0)]))
        return r, K, None

    def needs_augmentation(self):
        return self.x - 1.0 > self.tol

    def augment(self):
        self.lam = max(self.lam + self.kp * (self.x - 1.0), 0.0)
        self.updates += 1


def test_the_augmented_lagrangian_loop_updates_until_the_constraint_holds():
    m = Uzawa()
    st = Newton(m, [0], [0.0], f_ext=[0.0, 5.0], line_search="none", max_iter=4,
                max_augment=30).solve(np.zeros(2), None, 0.0, 1.0)
    assert st.converged and st.augmentations == m.updates > 4   # each update with a fresh budget of 4
    assert st.u[1] - 1.0 <= 1e-6 and m.lam == pytest.approx(4.0, rel=1e-5)
    capped = Uzawa()
    st = Newton(capped, [0], [0.0], f_ext=[0.0, 5.0], line_search="none", max_iter=4,
                max_augment=2).solve(np.zeros(2), None, 0.0, 1.0)
    assert st.converged and st.augmentations == 2 and st.u[1] - 1.0 > 1e-6   # accepted, still too deep


def test_the_cycling_step_lengths_are_validated_and_the_defaults_keep_the_former_newton():
    o = NewtonOptions()
    assert (o.tolerance, o.cycle_steps, o.halve_on_error, o.thaw_rule, o.event_rtol, o.cycle_window) == \
        ("sum", None, 0, "accept", None, 2)
    with pytest.raises(ParameterError):
        NewtonOptions(cycle_steps=())
    with pytest.raises(ParameterError):
        NewtonOptions(thaw_rule="never")
    with pytest.raises(ParameterError):
        NewtonOptions(tolerance="min")
    assert NewtonOptions(divergence=None).divergence is None
