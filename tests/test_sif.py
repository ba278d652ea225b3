"""Stress intensity factors against handbook solutions, symmetries and scaling laws."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crackkit.fracture.lefm import solve_problem
from crackkit.problems import SENT
from crackkit.problems.center_crack import CenterCrack
from crackkit.fracture.sif import compute_sif


def tada_sent(a, W, sigma=1.0):
    """Tada, Paris & Irwin (2000) SENT formula, written out independently."""
    x = math.pi * a / (2 * W)
    F = math.sqrt(2 * W / (math.pi * a) * math.tan(x)) * (0.752 + 2.02 * a / W + 0.37 * (1 - math.sin(x)) ** 3) \
        / math.cos(x)
    return sigma * math.sqrt(math.pi * a) * F


@pytest.mark.parametrize("aw", [0.1, 0.2, 0.3, 0.45, 0.6])
def test_sent_against_tada(aw):
    sol = solve_problem(SENT(W=1.0, H=4.0, a=aw, h=0.05, h_tip=0.002))
    ref = tada_sent(aw, 1.0)
    assert sol.sifs[0].K_I == pytest.approx(ref, rel=0.01)
    assert abs(sol.sifs[0].K_II) < 1e-3 * ref
    # J from the same domain agrees with K^2/E'
    assert sol.sifs[0].J == pytest.approx(sol.sifs[0].K_I ** 2 / sol.material.E_prime, rel=0.01)


@pytest.mark.parametrize("two_a_over_w", [0.1, 0.3, 0.5])
def test_center_crack_against_koiter_tada(two_a_over_w):
    W = 1.0
    a = two_a_over_w * W / 2
    sol = solve_problem(CenterCrack(W=W, H=3 * W, a=a, h=0.06, h_tip=a / 60))
    r = two_a_over_w
    ref = math.sqrt(math.pi * a) * (1 - 0.025 * r**2 + 0.06 * r**4) / math.sqrt(math.cos(math.pi * a / W))
    for k in sol.sifs:  # both tips
        assert k.K_I == pytest.approx(ref, rel=0.01)


@pytest.mark.parametrize("beta", [15.0, 30.0, 45.0, 60.0, 75.0])
def test_inclined_crack_in_large_plate(beta):
    a = 1.0
    sol = solve_problem(CenterCrack(W=50 * a, H=50 * a, a=a, beta_deg=beta, h=3.0, h_tip=0.02))
    b = math.radians(beta)
    k0 = math.sqrt(math.pi * a)
    for k in sol.sifs:  # measured +0.14 .. +0.20 % (K_I), +0.09 .. +0.15 % (K_II) over beta = 15 .. 75
        assert k.K_I == pytest.approx(k0 * math.cos(b) ** 2, rel=5e-3)
        assert k.K_II == pytest.approx(k0 * math.sin(b) * math.cos(b), rel=5e-3)


def test_result_independent_of_domain_radius():
    sol = solve_problem(SENT(a=0.4, h=0.08, h_tip=0.002))
    tip = sol.cmesh.tips[0]
    ks = [compute_sif(sol.basis, sol.u, sol.material, sol.cmesh, tip, "interaction", r).K_I
          for r in (0.02, 0.05, 0.1, 0.2)]
    assert np.ptp(ks) < 2e-3 * np.mean(ks)


def test_displacement_correlation_agrees():
    p = CenterCrack(W=40, H=40, a=1, beta_deg=30, h=2.0, h_tip=0.01)
    sol = solve_problem(p, sif_method="dcm")
    k0 = math.sqrt(math.pi)
    b = math.radians(30)
    for k in sol.sifs:
        assert k.method == "dcm"
        assert k.K_I == pytest.approx(k0 * math.cos(b) ** 2, rel=0.03)
        assert k.K_II == pytest.approx(k0 * math.sin(b) * math.cos(b), rel=0.03)


def test_mirror_flips_k2_sign():
    p = CenterCrack(W=20, H=20, a=1, beta_deg=35, h=1.5, h_tip=0.02)
    m = CenterCrack(W=20, H=20, a=1, beta_deg=35, h=1.5, h_tip=0.02, mirror=True)
    s1, s2 = solve_problem(p), solve_problem(m)
    k1 = sorted((k.K_I, k.K_II) for k in s1.sifs)
    k2 = sorted((k.K_I, -k.K_II) for k in s2.sifs)
    np.testing.assert_allclose(k1, k2, rtol=5e-3, atol=5e-3 * abs(k1[0][0]))


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scale=st.floats(0.01, 100.0), load=st.floats(-50.0, 50.0).filter(lambda x: abs(x) > 0.1))
def test_sif_scales_with_size_and_load(scale, load):
    """K = sigma sqrt(L) f(geometry): scaling the body by s and the load by c scales K by c sqrt(s)."""
    base = SENT(W=1.0, H=4.0, a=0.3, h=0.1, h_tip=0.004)
    k_ref = solve_problem(base).sifs[0].K_I
    scaled = SENT(W=scale, H=4.0 * scale, a=0.3 * scale, h=0.1 * scale, h_tip=0.004 * scale, sigma=load, E=7.0)
    k = solve_problem(scaled).sifs[0].K_I
    assert k == pytest.approx(k_ref * load * math.sqrt(scale), rel=2e-3)
