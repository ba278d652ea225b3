"""Tests of the built-in kink criteria (MTS, MSED, MERR) against independent references.

The references here are written independently of :mod:`crackkit.criteria`:
closed forms as printed in the sources, and brute-force dense-grid searches
(with a parabolic vertex refinement) of the published formulas or of
Williams' fields from :mod:`crackkit.williams`.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crackkit.fracture import williams
from crackkit.fracture.criteria.base import Criterion, critical_load_factor, is_critical
from crackkit.fracture.criteria.merr import MaximumEnergyReleaseRate, hpu_G, hpu_kinked_K, merr_angle
from crackkit.fracture.criteria.msed import (MinimumStrainEnergyDensity, msed_angle,
                                    msed_density_coefficients, msed_density_factor)
from crackkit.fracture.criteria.mts import (MaximumTangentialStress, hoop_stress_factor, mts_angle,
                                   mts_equivalent_K)
from crackkit.errors import ParameterError
from crackkit.materials.linear_elastic import LinearElastic
from crackkit.registry import Registry
from crackkit.fracture.tip import TipState

CRITERIA = [MaximumTangentialStress, MinimumStrainEnergyDensity, MaximumEnergyReleaseRate]
ANGLE_TOL_DEG = 0.05            # required by the spec
TIGHT_TOL_DEG = 1e-4            # what the implementation actually achieves (with margin)
PSI_DEG = np.arange(-90.0, 90.0 + 0.5, 1.0)   # mode mixity atan2(K_II, K_I)
NUS = [0.0, 0.2, 0.3, 0.45, 0.49]
PLANES = ["strain", "stress"]


def k_of_psi(psi_deg):
    p = np.radians(psi_deg)
    return np.cos(p), np.sin(p)


# -- independent references ------------------------------------------------------------
REF_GRID = np.linspace(-np.pi, np.pi, 8001)   # 0.045 deg


def _vertex(t, f, i):
    """Parabolic vertex through (t[i-1..i+1], f[i-1..i+1])."""
    h = t[1] - t[0]
    den = f[i - 1] - 2.0 * f[i] + f[i + 1]
    return t[i] + (0.5 * h * (f[i - 1] - f[i + 1]) / den if den != 0.0 else 0.0)


def physical_extremum_ref(fun, K_II, kind):
    """Local extremum nearest 0 on the side opposite to K_II (0 if K_II == 0).

    ``fun(n, t)`` gives row ``n``'s function at angles ``t``. Brute force: the grid
    extremum on REF_GRID, then a second dense grid over its two neighbouring cells,
    then a parabolic vertex.
    """
    t = REF_GRID
    rows = fun(slice(None), t[None, :])
    out = np.zeros(len(K_II))
    for n, k2 in enumerate(K_II):
        if k2 == 0.0:
            continue
        w = rows[n] if kind == "max" else -rows[n]
        i = np.arange(1, t.size - 1)
        i = i[(w[i] > w[i - 1]) & (w[i] >= w[i + 1])]
        i = i[t[i] <= 0.0] if k2 > 0 else i[t[i] >= 0.0]
        j = i[np.argmin(np.abs(t[i]))]
        tf = np.linspace(t[j - 1], t[j + 1], 2001)
        wf = fun(n, tf) if kind == "max" else -fun(n, tf)
        m = int(np.clip(np.argmax(wf), 1, tf.size - 2))
        out[n] = _vertex(tf, wf, m)
    return out


def ref_mts_textbook(K_I, K_II):
    """Erdogan & Sih: theta = 2 atan[(K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)]."""
    K_I, K_II = np.broadcast_arrays(np.asarray(K_I, float), np.asarray(K_II, float))
    out = np.zeros(K_I.shape)
    nz = K_II != 0
    out[nz] = 2 * np.arctan((K_I[nz] - np.sqrt(K_I[nz]**2 + 8 * K_II[nz]**2)) / (4 * K_II[nz]))
    return out


def williams_hoop(K_I, K_II, r, theta):
    """Hoop stress from Williams' Cartesian stresses (crackkit.williams), rotated here."""
    sxx, syy, sxy = williams.stress(K_I, K_II, r, theta)
    c, s = np.cos(theta), np.sin(theta)
    return sxx * s * s + syy * c * c - 2.0 * sxy * s * c


def ref_mts_grid(K_I, K_II):
    K_I, K_II = K_I[:, None], K_II[:, None]
    return physical_extremum_ref(lambda n, t: williams_hoop(K_I[n], K_II[n], 1.0, t),
                                 K_II[:, 0], "max")


def ref_sih_S(theta, K_I, K_II, kappa):
    """16 pi mu S(theta) from Sih (1974), typed in from the paper."""
    c, s = np.cos(theta), np.sin(theta)
    a11 = (1 + c) * (kappa - c)
    a12 = s * (2 * c - (kappa - 1))
    a22 = (kappa + 1) * (1 - c) + (1 + c) * (3 * c - 1)
    return a11 * K_I**2 + 2 * a12 * K_I * K_II + a22 * K_II**2


def ref_msed_grid(K_I, K_II, kappa):
    K_I, K_II = K_I[:, None], K_II[:, None]
    return physical_extremum_ref(lambda n, t: ref_sih_S(t, K_I[n], K_II[n], kappa),
                                 K_II[:, 0], "min")


def ref_hpu(theta, K_I, K_II):
    """E' G(theta) of Hussain, Pu & Underwood (1974), with their angle flipped
    (theta_HPU = -theta) to crackkit's counter-clockwise convention."""
    t = -theta
    c, s = np.cos(t), np.sin(t)
    with np.errstate(divide="ignore", invalid="ignore"):
        kf = ((1 - t / np.pi) / (1 + t / np.pi)) ** (t / np.pi)
    kf = np.where(np.abs(t) >= np.pi, 0.0, kf)
    return 4 / (3 + c**2)**2 * kf * ((1 + 3 * c**2) * K_I**2 + 8 * s * c * K_I * K_II
                                     + (9 - 5 * c**2) * K_II**2)


def ref_merr_grid(K_I, K_II):
    K_I, K_II = K_I[:, None], K_II[:, None]
    return physical_extremum_ref(lambda n, t: ref_hpu(t, K_I[n], K_II[n]), K_II[:, 0], "max")


def tip_of(K_I, K_II, nu=0.3, plane="strain", E=1.0, **kw):
    return TipState.from_k(K_I, K_II, E=E, nu=nu, plane=plane, **kw)


# -- the formulas against the fields ---------------------------------------------------
@pytest.mark.parametrize("nu", NUS)
@pytest.mark.parametrize("plane", PLANES)
def test_sih_coefficients_reproduce_williams_sed(nu, plane):
    """r w(r, theta) of Williams' field (tip.sed) equals Sih's a_ij quadratic form."""
    tip = tip_of(0.8, -0.45, nu=nu, plane=plane, E=210.0)
    m = tip.material
    theta = np.linspace(-np.pi, np.pi, 721)
    for r in (1e-3, 0.37):
        S = msed_density_factor(theta, tip.K_I, tip.K_II, m.kappa, m.mu)
        assert np.allclose(S, r * tip.sed(r, theta), rtol=1e-12, atol=0)
        assert np.allclose(S, ref_sih_S(theta, tip.K_I, tip.K_II, m.kappa) / (16 * np.pi * m.mu),
                           rtol=1e-13, atol=0)
    a11, a12, a22 = msed_density_coefficients(0.0, m.kappa, m.mu)
    assert a11 == pytest.approx((m.kappa - 1) / (8 * np.pi * m.mu)) and a12 == 0.0


def test_hoop_factor_matches_polar_stress():
    theta = np.linspace(-np.pi, np.pi, 721)
    for K_I, K_II in [(1.0, 0.0), (0.0, 1.0), (0.7, -0.4), (-0.3, 0.9)]:
        tip = tip_of(K_I, K_II)
        r = 0.02
        ref = tip.polar_stress(r, theta)[1] * np.sqrt(2 * np.pi * r)
        assert np.allclose(hoop_stress_factor(theta, K_I, K_II), ref, atol=1e-13)
        assert np.allclose(williams_hoop(K_I, K_II, r, theta) * np.sqrt(2 * np.pi * r), ref,
                           atol=1e-13)


def test_hpu_sign_and_first_order_against_williams():
    """G(0) = (K_I^2 + K_II^2)/E'; dG/dtheta(0) equals that of the first-order kinked
    SIFs sqrt(2 pi r)(s_tt, s_rt) of Williams' field, i.e. -2 K_I K_II / E'."""
    Ep = 2.5
    for K_I, K_II in [(1.0, 0.3), (0.4, -1.1), (1.0, 0.0), (0.0, 1.0)]:
        assert hpu_G(0.0, K_I, K_II, Ep) == pytest.approx((K_I**2 + K_II**2) / Ep, rel=1e-14)
        tip = tip_of(K_I, K_II)
        r, h = 0.1, 1e-5

        def g_williams(t):
            _, stt, srt = tip.polar_stress(r, np.array([t]))
            return float((stt[0]**2 + srt[0]**2) * 2 * np.pi * r / Ep)

        d_w = (g_williams(h) - g_williams(-h)) / (2 * h)
        d_hpu = (hpu_G(h, K_I, K_II, Ep) - hpu_G(-h, K_I, K_II, Ep)) / (2 * h)
        assert d_hpu == pytest.approx(-2 * K_I * K_II / Ep, abs=1e-8)
        assert d_w == pytest.approx(d_hpu, abs=1e-8)
    theta = np.linspace(-3.0, 3.0, 61)
    k1, k2 = hpu_kinked_K(theta, 0.6, -0.8)
    assert np.allclose((k1**2 + k2**2) / Ep, hpu_G(theta, 0.6, -0.8, Ep), rtol=1e-13)
    assert np.allclose(hpu_G(theta, 0.6, -0.8, 1.0), ref_hpu(theta, 0.6, -0.8), rtol=1e-13)


# -- angles over the whole range of mixity -----------------------------------------------
def _errors_deg(a, b):
    return np.degrees(np.max(np.abs(np.asarray(a) - np.asarray(b))))


def test_mts_angles_against_closed_form_and_grid():
    K_I, K_II = k_of_psi(PSI_DEG)
    closed = ref_mts_textbook(K_I, K_II)
    grid = ref_mts_grid(K_I, K_II)
    assert _errors_deg(closed, grid) < TIGHT_TOL_DEG
    crit_k = MaximumTangentialStress()
    crit_f = MaximumTangentialStress(source="fields", r_c=0.05)
    got_k = [crit_k.kink_angle(tip_of(a, b)) for a, b in zip(K_I, K_II)]
    got_f = [crit_f.kink_angle(tip_of(a, b)) for a, b in zip(K_I, K_II)]
    assert np.allclose(mts_angle(K_I, K_II), closed, atol=1e-14)
    for got in (got_k, got_f):
        assert _errors_deg(got, closed) < TIGHT_TOL_DEG <= ANGLE_TOL_DEG


@pytest.mark.parametrize("plane", PLANES)
def test_msed_angles_against_grid_minimisation(plane):
    K_I, K_II = k_of_psi(PSI_DEG)
    crit = MinimumStrainEnergyDensity()
    for nu in NUS:
        kappa = LinearElastic(1.0, nu, plane).kappa
        ref = ref_msed_grid(K_I, K_II, kappa)
        got = [crit.kink_angle(tip_of(a, b, nu=nu, plane=plane)) for a, b in zip(K_I, K_II)]
        assert _errors_deg(got, ref) < TIGHT_TOL_DEG, (nu, plane)
        assert np.allclose(got, [msed_angle(a, b, kappa) for a, b in zip(K_I, K_II)], atol=0)


def test_merr_angles_against_grid_maximisation():
    K_I, K_II = k_of_psi(PSI_DEG)
    ref = ref_merr_grid(K_I, K_II)
    crit = MaximumEnergyReleaseRate()
    got = [crit.kink_angle(tip_of(a, b)) for a, b in zip(K_I, K_II)]
    assert _errors_deg(got, ref) < TIGHT_TOL_DEG
    assert np.allclose(got, [merr_angle(a, b) for a, b in zip(K_I, K_II)], atol=0)


# -- published values ------------------------------------------------------------------
def test_pure_mode_II_published_values():
    tip = tip_of(0.0, 1.0, nu=0.3, plane="strain")
    # Erdogan & Sih (1963): -acos(1/3) = -70.53 deg; K_IIc / K_Ic = sqrt(3)/2.
    assert math.degrees(MaximumTangentialStress().kink_angle(tip)) == pytest.approx(-70.5288, abs=1e-4)
    assert mts_equivalent_K(0.0, 1.0) == pytest.approx(2 / math.sqrt(3), rel=1e-14)
    # Sih (1974): pure mode II minimum at cos(theta) = (kappa - 1)/6: -82.34 deg for
    # plane strain nu = 0.3 (kappa = 1.8); -79.66 deg in plane stress; -83.62 deg for
    # nu = 1/3 plane strain, where K_IIc / K_Ic = 0.905 (Sih's value).
    msed = MinimumStrainEnergyDensity()
    assert math.degrees(msed.kink_angle(tip)) == pytest.approx(-82.3377, abs=1e-4)
    assert math.degrees(msed.kink_angle(tip_of(0.0, 1.0, nu=0.3, plane="stress"))) == \
        pytest.approx(-math.degrees(math.acos((2.7 / 1.3 - 1) / 6)), abs=1e-9)
    t13 = tip_of(0.0, 1.0, nu=1 / 3)
    assert math.degrees(msed.kink_angle(t13)) == pytest.approx(-83.620, abs=1e-3)
    assert math.sqrt(t13.material.E_prime * msed.equivalent_G(t13)) == pytest.approx(1 / 0.9045, rel=1e-3)
    # Hussain, Pu & Underwood (1974): -75.2 deg.
    assert math.degrees(MaximumEnergyReleaseRate().kink_angle(tip)) == pytest.approx(-75.2316, abs=1e-4)
    # Sign convention: K_II > 0 kinks to theta < 0, K_II < 0 to theta > 0.
    for C in CRITERIA:
        assert C().kink_angle(tip_of(1.0, 0.5)) < 0 < C().kink_angle(tip_of(1.0, -0.5))


# -- field mode reproduces K mode with Williams' sampler -----------------------------------
@pytest.mark.parametrize("C", CRITERIA)
@pytest.mark.parametrize("nu,plane", [(0.3, "strain"), (0.2, "stress"), (0.49, "strain")])
def test_field_mode_reproduces_k_mode(C, nu, plane):
    ck = C()
    for r_c in (1e-3, 1.0):
        cf = C(source="fields", r_c=r_c)
        for psi in (-90.0, -60.0, -17.0, -0.5, 0.0, 3.0, 45.0, 80.0, 90.0):
            tip = tip_of(*k_of_psi(psi), nu=nu, plane=plane, E=70.0)
            assert cf.kink_angle(tip) == pytest.approx(ck.kink_angle(tip), abs=1e-8)
            assert cf.equivalent_G(tip) == pytest.approx(ck.equivalent_G(tip), rel=1e-10)


def test_field_mode_msed_nu_zero():
    """nu = 0 (kappa = 3): the minimum near 0 is shallow (S is flat to 4th order)."""
    ck, cf = MinimumStrainEnergyDensity(), MinimumStrainEnergyDensity(source="fields", r_c=0.1)
    for psi in (0.01, 1.0, 30.0, 89.0):
        tip = tip_of(*k_of_psi(psi), nu=0.0)
        assert cf.kink_angle(tip) == pytest.approx(ck.kink_angle(tip), abs=1e-3)
    k = math.tan(math.radians(1e-3))   # angle -(3 - sqrt 5) K_II / K_I at small mixity
    assert ck.kink_angle(tip_of(1.0, k, nu=0.0)) == pytest.approx(-(3 - math.sqrt(5)) * k, rel=1e-6)


class _TStressSampler:
    """Williams' fields plus a T-stress (a non-Williams sampler)."""

    def __init__(self, K_I, K_II, T):
        self.K_I, self.K_II, self.T = K_I, K_II, T

    def stress(self, r, theta):
        sxx, syy, sxy = williams.stress(self.K_I, self.K_II, r, theta)
        return sxx + self.T, syy, sxy


def test_field_mode_with_custom_sampler():
    """Generalised MTS / SED with a T-stress, against a grid search of the same field."""
    r_c, T = 0.01, -2.0
    for K_I, K_II in [(1.0, 0.4), (1.0, -0.4), (0.2, 1.0)]:
        tip = TipState(K_I, K_II, LinearElastic(1.0, 0.3), fields=_TStressSampler(K_I, K_II, T))
        ref = physical_extremum_ref(lambda n, t: tip.polar_stress(r_c, t)[1], [K_II], "max")[0]
        got = MaximumTangentialStress(source="fields", r_c=r_c).kink_angle(tip)
        assert got == pytest.approx(ref, abs=1e-6)
        assert abs(got - mts_angle(K_I, K_II)) > 1e-3   # the T-stress matters
        ref = physical_extremum_ref(lambda n, t: tip.sed(r_c, t), [K_II], "min")[0]
        got = MinimumStrainEnergyDensity(source="fields", r_c=r_c).kink_angle(tip)
        assert got == pytest.approx(ref, abs=1e-6)


# -- closed cracks -----------------------------------------------------------------------
@pytest.mark.parametrize("C", CRITERIA)
def test_closed_crack(C):
    for crit in (C(), C(source="fields", r_c=0.01)):
        mode2 = crit.kink_angle(tip_of(0.0, 1.0))
        tol = 1e-12 if crit.source == "k" else 1e-7   # fields: rounding of the large mode-I part
        for K_I in (-0.01, -1.0, -1e3):
            assert crit.kink_angle(tip_of(K_I, 1.0)) == pytest.approx(mode2, abs=tol)
            assert crit.kink_angle(tip_of(K_I, -1.0)) == pytest.approx(-mode2, abs=tol)
            assert crit.equivalent_G(tip_of(K_I, 1.0)) == pytest.approx(
                crit.equivalent_G(tip_of(0.0, 1.0)), rel=1e-9)
        closed = tip_of(-1.0, 0.0)
        assert crit.kink_angle(closed) == 0.0
        assert crit.equivalent_G(closed) == 0.0
        assert crit.load_factor(closed) == math.inf and not crit.is_critical(closed)


# -- properties (hypothesis) --------------------------------------------------------------
# |K| >= 1e-200 or 0: sampled fields below ~1e-280 count as no load (see _search.py)
K = st.floats(-1e3, 1e3, allow_nan=False).filter(lambda x: x == 0.0 or abs(x) >= 1e-200)
SCALE = st.floats(1e-3, 1e3)
MAT = st.tuples(st.sampled_from(NUS), st.sampled_from(PLANES))


def _criteria():
    return st.sampled_from([
        MaximumTangentialStress(), MinimumStrainEnergyDensity(), MaximumEnergyReleaseRate(),
        MaximumTangentialStress(source="fields", r_c=0.1),
        MinimumStrainEnergyDensity(source="fields", r_c=0.1),
    ])


@settings(max_examples=150, deadline=None)
@given(crit=_criteria(), K_I=K, K_II=K, c=SCALE, mat=MAT)
def test_properties(crit, K_I, K_II, c, mat):
    nu, plane = mat
    if nu == 0.0 and crit.name == "msed" and crit.source == "fields":
        nu = 0.2   # the nu = 0 field search is only good to ~1e-3 rad at tiny mixity
    if crit.source == "k":
        tol, resolved = 1e-12, K_II != 0.0
    else:   # sampled fields: rounding of a large mode-I part limits the accuracy
        tol = 1e-8 * (1.0 + abs(K_I) / abs(K_II)) if K_II else 1e-8
        resolved = abs(K_II) > 1e-9 * abs(K_I)
    th = crit.kink_angle(tip_of(K_I, K_II, nu=nu, plane=plane))
    assert -np.pi < th < np.pi and abs(th) < math.radians(90.0)          # never a crack face
    assert crit.kink_angle(tip_of(K_I, -K_II, nu=nu, plane=plane)) == pytest.approx(-th, abs=tol)
    assert crit.kink_angle(tip_of(c * K_I, c * K_II, nu=nu, plane=plane)) == \
        pytest.approx(th, abs=tol)
    assert crit.kink_angle(tip_of(K_I, 0.0, nu=nu, plane=plane)) == 0.0    # pure mode I
    if resolved:
        assert np.sign(th) == -np.sign(K_II)


# -- load factors --------------------------------------------------------------------------
@pytest.mark.parametrize("C", CRITERIA)
@pytest.mark.parametrize("source", ["k", "fields"])
def test_load_factor_pure_mode_I(C, source):
    for nu, plane in [(0.3, "strain"), (0.25, "stress")]:
        tip = tip_of(2.0, 0.0, nu=nu, plane=plane, E=3.0)
        Ep = tip.material.E_prime
        crit = C(Gc=0.7, source=source, r_c=0.01)
        assert crit.load_factor(tip) == pytest.approx(math.sqrt(0.7 * Ep / 4.0), rel=1e-12)
        assert crit.equivalent_G(tip) == pytest.approx(4.0 / Ep, rel=1e-12)
        crit = C(K_Ic=1.5, source=source, r_c=0.01)        # Gc = K_Ic^2 / E'
        assert crit.load_factor(tip) == pytest.approx(1.5 / 2.0, rel=1e-12)
        assert crit.is_critical(tip) and not crit.is_critical(tip_of(1.4, 0.0, nu=nu, plane=plane, E=3.0))
    if C is MinimumStrainEnergyDensity:   # S_min >= S_c  <=>  G_eq >= Gc
        crit = C(K_Ic=1.5)
        assert crit.S_min(tip) / crit.S_c(tip) == pytest.approx(crit.equivalent_G(tip) / crit.toughness_G(tip))


@pytest.mark.parametrize("C", CRITERIA)
def test_load_factor_scales_inversely_with_K(C):
    crit = C(Gc=1.3)
    for K_I, K_II in [(1.0, 0.0), (0.6, 0.8), (0.1, -1.0), (0.0, 1.0)]:
        lf = crit.load_factor(tip_of(K_I, K_II))
        for c in (0.01, 3.0, 250.0):
            assert crit.load_factor(tip_of(c * K_I, c * K_II)) == pytest.approx(lf / c, rel=1e-10)
        # the critical load is the load that makes the tip critical
        assert crit.is_critical(tip_of(1.000001 * lf * K_I, 1.000001 * lf * K_II))
        assert not crit.is_critical(tip_of(0.999999 * lf * K_I, 0.999999 * lf * K_II))


def test_mixed_mode_equivalent_G_values():
    tip = tip_of(0.0, 1.0, nu=0.3)
    Ep = tip.material.E_prime
    assert MaximumTangentialStress().equivalent_G(tip) * Ep == pytest.approx(4 / 3, rel=1e-12)
    kappa = 1.8
    assert MinimumStrainEnergyDensity().equivalent_G(tip) * Ep == pytest.approx(
        (kappa - (kappa - 1)**2 / 12) / (2 * (kappa - 1)), rel=1e-12)
    t = np.linspace(-np.pi, np.pi, 200001)
    assert MaximumEnergyReleaseRate().equivalent_G(tip) * Ep == pytest.approx(
        ref_hpu(t, 0.0, 1.0).max(), rel=1e-9)


class Thirty:
    """A minimal third-party criterion: no base class, no load factor."""

    name = "thirty"

    def kink_angle(self, tip):
        return -math.copysign(math.radians(30.0), tip.K_II) if tip.K_II else 0.0


def test_minimal_third_party_criterion_gets_defaults():
    crit = Thirty()
    tip = tip_of(0.6, 0.8, E=2.0)             # G = 1 / E'
    Ep = tip.material.E_prime
    assert crit.kink_angle(tip) == pytest.approx(-math.pi / 6)
    assert critical_load_factor(crit, tip, Gc=2.0) == pytest.approx(math.sqrt(2.0 * Ep))
    assert is_critical(crit, tip, Gc=0.9 / Ep) and not is_critical(crit, tip, Gc=1.1 / Ep)
    assert critical_load_factor(crit, tip_of(0.0, 0.0)) == math.inf
    # a criterion with its own load factor is asked, not defaulted
    mts = MaximumTangentialStress(Gc=2.0)
    assert critical_load_factor(mts, tip) == mts.load_factor(tip)
    assert is_critical(mts, tip) == mts.is_critical(tip)


# -- parameters and registration ----------------------------------------------------------
@pytest.mark.parametrize("C", CRITERIA)
def test_parameter_validation(C):
    assert issubclass(C, Criterion) and C.__doc__ and "References" in C.__doc__
    for bad in ({"Gc": 0.0}, {"Gc": -1}, {"K_Ic": float("nan")}, {"source": "sif"},
                {"source": "fields", "r_c": 0.0}, {"r_c": -1.0}, {"r_c": "x"}):
        with pytest.raises(ParameterError):
            C(**bad)
    if C is MaximumEnergyReleaseRate:
        C(source="fields")                    # K from the far field; no radius needed
    else:
        with pytest.raises(ParameterError, match="r_c"):
            C(source="fields")


def test_msed_rejects_negative_poisson_ratio():
    with pytest.raises(ParameterError, match="nu"):
        MinimumStrainEnergyDensity().kink_angle(tip_of(1.0, 0.3, nu=-0.2))
    with pytest.raises(ParameterError, match="kappa"):
        msed_angle(1.0, 0.3, 3.5)


def test_registry_names_and_parameters():
    reg = Registry("criteria")
    for C in CRITERIA:
        reg.add(C)
    assert reg.names() == ["merr", "msed", "mts"]
    crit = reg.create("msed", Gc=2.0, source="fields", r_c=0.05)
    assert isinstance(crit, MinimumStrainEnergyDensity) and crit.r_c == 0.05
    with pytest.raises(ParameterError, match="accepts"):
        reg.create("mts", radius=0.1)


def test_a_sampled_extremum_behind_the_tip_is_no_direction_of_growth():
    """The field branch looks for the extremum in the forward half only (a crack does not kink backwards)."""
    from crackkit.fracture.criteria._search import extremum_from_values

    behind = lambda t: -np.cos(np.asarray(t) + np.radians(115.0))   # its only minimum at -115 deg
    assert extremum_from_values(behind, "min") is None
    ahead = lambda t: -np.cos(np.asarray(t) + np.radians(60.0))     # the same shape, its minimum at -60 deg
    assert extremum_from_values(ahead, "min") == pytest.approx(np.radians(-60.0), abs=1e-8)
    # the MSED branch of a nearly incompressible solid in pure mode II: arccos((kappa - 1) / 6) = 89.05 deg
    kappa = 3.0 - 4.0 * 0.475
    theta = -np.arccos((kappa - 1.0) / 6.0)
    near = lambda t: np.cos(np.asarray(t) - theta + np.pi)           # minimum at theta, just inside the bound
    assert extremum_from_values(near, "min") == pytest.approx(theta, abs=1e-8)
