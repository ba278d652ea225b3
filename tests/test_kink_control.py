"""The kink control of insertion growth (crackkit.fracture.kink_control).

References: the linear response of a criterion's kink to the direction laid, ``theta(phi) =
-k (phi - phi_*)``. ``k = 1`` is the criterion's own response (``k_II = K_II + theta K_I / 2`` after a
kink ``theta``: the wanted direction does not move), for which laying the criterion's kink is exact;
for a load that turns the crack back (``k > 1``) the explicit step multiplies the misalignment by
``1 - k`` per step, the secant's root removes it from the third onset on.
"""
from __future__ import annotations

import math

import pytest
from hypothesis import given, strategies as st

from crackkit.errors import ParameterError
from crackkit.fracture.kink_control import CriterionKink, SecantKink, make_kink_control


def _walk(control, k: float, phi_star: float, phi0: float = 0.0, steps: int = 8) -> list[float]:
    """The directions laid under the linear response ``theta = -k (phi - phi_star)``."""
    phi, out = phi0, []
    for _ in range(steps):
        theta = -k * (phi - phi_star)
        phi += control.step("tip", phi, theta).laid
        out.append(phi)
    return out


def test_explicit_steps_over_correct_by_one_minus_k():
    k, star = 2.7, math.radians(0.3)
    phis = _walk(CriterionKink(), k, star)
    errs = [p - star for p in phis]
    for a, b in zip(errs, errs[1:]):
        assert b == pytest.approx((1 - k) * a, rel=1e-9)     # alternating, growing by |1 - k| = 1.7


def test_secant_lays_the_criterion_kink_at_the_first_two_onsets_then_the_root():
    k, star = 2.7, math.radians(0.3)
    c = SecantKink()
    phis = _walk(c, k, star)
    assert phis[0] == pytest.approx(star * k, rel=1e-12)        # the criterion's kink: 0 + k phi_*
    assert all(abs(p - star) < 1e-12 for p in phis[1:])         # the secant's root of the linear response


def test_the_criterion_response_gives_back_the_criterion_kink():
    c = SecantKink()
    phi, star = 0.0, math.radians(5.0)
    for _ in range(6):                       # k = 1: theta = phi_* - phi, laid whole
        theta = star - phi
        s = c.step(0, phi, theta)
        assert s.k == pytest.approx(1.0) and s.laid == pytest.approx(theta)
        phi += s.laid


def test_response_is_bounded_and_kept_below_the_smallest_turn():
    d = math.radians
    c = SecantKink(k_max=4.0, min_turn=d(0.1))
    c.step(0, 0.0, d(1.0))
    s = c.step(0, d(1.0), d(-30.0))                  # k = (30 + 1) / 1 = 31 -> k_max
    assert s.k == 4.0 and s.laid == pytest.approx(d(-7.5))
    s = c.step(0, d(-6.5), d(-20.0))                 # k = -(-20 + 30) / -7.5 = 1.33
    assert s.k == pytest.approx(10.0 / 7.5) and s.laid == pytest.approx(d(-15.0))
    s = c.step(0, d(-21.5), d(-10.0))                # k = -(-10 + 20) / -15 < 0 -> 1
    assert s.k == 1.0 and s.laid == pytest.approx(d(-10.0))
    c2 = SecantKink(k_max=4.0, min_turn=d(0.1))
    c2.step(0, 0.0, d(1.0))
    c2.step(0, d(1.0), d(-30.0))                     # k_max, laid -7.5
    c2.step(0, d(-6.5), d(0.2))                      # k = (30.2 / 7.5) = 4.03 -> 4, laid 0.05 deg
    small = c2.step(0, d(-6.45), d(5.0))             # a turn of 0.05 deg < min_turn: k kept
    assert small.k == 4.0 and small.laid == pytest.approx(d(1.25))
    other = c2.step(1, 0.0, d(2.0))                  # another tip starts at the criterion's kink
    assert other.k == 1.0 and other.laid == pytest.approx(d(2.0))


@given(k=st.floats(1.0, 10.0), star=st.floats(-0.05, 0.05), phi0=st.floats(-0.05, 0.05))
def test_secant_reaches_the_direction_of_local_symmetry(k, star, phi0):
    c = SecantKink()
    phis = _walk(c, k, star, phi0, steps=4)
    first = phi0 + (-k * (phi0 - star))                         # the criterion's kink at the first onset
    assert phis[0] == pytest.approx(first, abs=1e-12)
    if abs(first - phi0) >= c.min_turn:                         # a turn the secant can read
        assert phis[1] == pytest.approx(star, abs=1e-9)
    # never more than the criterion asks for: |phi - phi_*| never grows beyond the explicit step's
    for a, b in zip(phis, phis[1:]):
        assert abs(b - star) <= max(abs(1 - k), 1.0) * abs(a - star) + 1e-12


def test_unknown_control_lists_the_known():
    with pytest.raises(ParameterError, match="criterion, secant"):
        make_kink_control("implicit")
    with pytest.raises(ParameterError):
        SecantKink(k_max=0.5)
