"""The T-stress of the LEFM tip states (crackkit.fracture.tipstate.fit_t_stress): closed forms, and gmts in growth.

References, written out independently of the code:

* a straight crack in an infinite plate under a uniform remote stress: the crack frees its faces of the
  normal stress, so ``T = sigma_parallel - sigma_normal``. Uniaxial ``sigma`` along y, crack at ``beta``
  from x: ``sigma_normal = sigma cos^2 beta``, ``sigma_parallel = sigma sin^2 beta``, so
  ``T = -sigma cos 2 beta`` (with ``K_I = sigma sqrt(pi a) cos^2 beta``; the same as
  ``B = T sqrt(pi a) / K = cos beta (tan^2 beta - 1)`` of the centre-crack example of gcrack, Loiseau);
* an edge crack in a half-plane under tension: ``B = T sqrt(pi a) / K_I = -0.469`` (``T = -0.526 sigma``,
  ``K_I = 1.1215 sigma sqrt(pi a)``; Larsson & Carlsson 1973, Leevers & Radon 1982 at a/W -> 0).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from crackkit.app.api import run
from crackkit.fracture.criteria import reads_t_stress
from crackkit.fracture.criteria.gmts import GeneralizedMaximumTangentialStress, gmts_angle
from crackkit.fracture.criteria.mts import MaximumTangentialStress, mts_angle
from crackkit.fracture.lefm import solve_problem
from crackkit.fracture.tipstate import straight_length, tip_states
from crackkit.problems import SENT
from crackkit.problems.center_crack import CenterCrack


@pytest.mark.parametrize("beta", [0.0, 30.0, 60.0])
def test_inclined_centre_crack_T_against_the_infinite_plate(beta):
    """Measured (W = H = 50 a, h_tip = 0.02 a): T within 0.0072 sigma of -cos 2 beta (beta 0, 30, 60, 75)."""
    sol = solve_problem(CenterCrack(W=50.0, H=50.0, a=1.0, beta_deg=beta, h=3.0, h_tip=0.02))
    ref = -math.cos(2.0 * math.radians(beta))
    tips = tip_states(sol, with_t_stress=True)
    assert len(tips) == 2
    for t in tips:
        assert t.T == pytest.approx(ref, abs=0.02)
    assert all(t.T is None for t in tip_states(sol, with_fields=False))      # on demand only


def test_short_sent_biaxiality_against_the_half_plane():
    """Measured: B = -0.4695 (h_tip = a/50), -0.4692 (a/100) at a/W = 0.025; -0.463 at a/W = 0.1."""
    a = 0.025
    sol = solve_problem(SENT(W=1.0, H=4.0, a=a, h=0.05, h_tip=a / 50))
    (tip,) = tip_states(sol, with_fields=False, with_t_stress=True)
    assert tip.T < 0.0
    assert tip.T * math.sqrt(math.pi * a) / tip.K_I == pytest.approx(-0.469, rel=0.005)


def test_straight_length_stops_at_the_last_kink():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0 + 0.3 * math.cos(0.5), 0.3 * math.sin(0.5)]])
    assert straight_length(pts, -1) == pytest.approx(0.3)
    assert straight_length(pts, 0) == pytest.approx(2.0)
    assert straight_length(pts[:3], -1) == pytest.approx(2.0)


def test_gmts_with_a_positive_T_kinks_further_than_mts_in_growth():
    """beta = 60 deg: T = +sigma/2 > 0, so gmts turns the crack further than mts (Smith et al. 2001).

    The gmts angle of the first step is that of the closed form with the infinite plate's K and T
    (measured: -63.88 against -63.97 deg; mts -59.97 against -60.00).
    """
    r_c, beta = 0.01, math.radians(60.0)
    res = run("center-crack", parameters=dict(W=20.0, H=20.0, a=1.0, beta_deg=60.0, h=2.0, h_tip=0.04),
              criterion="gmts", criteria=("mts", "gmts"), criterion_parameters={"r_c": r_c}, da=0.1, steps=1,
              fields=False)
    k0 = math.sqrt(math.pi)
    K_I, K_II, T = k0 * math.cos(beta) ** 2, k0 * math.sin(beta) * math.cos(beta), -math.cos(2 * beta)
    first = [r for r in res.history if r["step"] == 0]
    assert len(first) == 2
    for r in first:
        assert r["T"] == pytest.approx(T, abs=0.02)
        assert r["theta_mts_deg"] == pytest.approx(math.degrees(mts_angle(K_I, K_II)), abs=0.5)
        assert r["theta_gmts_deg"] == pytest.approx(math.degrees(gmts_angle(K_I, K_II, T, r_c)), abs=0.5)
        assert r["theta_gmts_deg"] < r["theta_mts_deg"] - 3.0   # both negative (K_II > 0): gmts turns further
    # the path follows gmts: the new segment at the +x tip leaves at 60 deg + the gmts angle
    pts = res.paths[0].points
    seg = pts[-1] - pts[-2]
    tip0 = next(r for r in first if r["tip_x"] > 0)
    assert math.degrees(math.atan2(seg[1], seg[0])) == pytest.approx(60.0 + tip0["theta_gmts_deg"], abs=1e-6)
    # after the kink the crack lies nearly across the load: T ~ -sigma, read inside the new segment
    for r in res.history:
        if r["step"] == 1:
            assert -1.05 < r["T"] < -0.9


def test_only_criteria_that_read_T_get_the_fit():
    class Thirty:  # a minimal plug-in that does not say: given T
        name = "thirty"

        def kink_angle(self, tip):
            return 0.0

    assert not reads_t_stress(MaximumTangentialStress())
    assert reads_t_stress(GeneralizedMaximumTangentialStress(r_c=0.01))
    assert not reads_t_stress(GeneralizedMaximumTangentialStress(r_c=0.01, T=0.5))
    assert not reads_t_stress(GeneralizedMaximumTangentialStress(r_c=0.01, source="fields"))
    assert reads_t_stress(Thirty())
    res = run("sent", parameters=dict(a=0.3, h=0.1, h_tip=0.01), criterion="mts", steps=0, fields=False)
    assert res.history[0]["T"] is None


def test_a_fit_inside_the_process_zone_or_at_the_tip_is_not_vouched_for():
    from crackkit.fracture.tipstate import fit_radii, fit_trusted

    # the radii of fit_radii without a cap are trusted: r_in = max(2 l_load, 3 h)
    r_in, _ = fit_radii(0.2, 0.05)
    assert fit_trusted(r_in, 0.2, 0.05) == (True, "")
    # a contact point 0.3 from the tip caps r_out at 0.27 and pulls r_in to 0.135, inside l_load = 0.2
    r_in, r_out = fit_radii(0.2, 0.05, (0.3,), cap=0.9)
    ok, why = fit_trusted(r_in, 0.2, 0.05)
    assert r_out == pytest.approx(0.27) and not ok and "loaded length" in why
    # within two elements of the tip
    ok, why = fit_trusted(0.09, 0.01, 0.05)
    assert not ok and "two elements" in why
