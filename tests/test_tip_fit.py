"""Williams-series fit of the tip fields (crackkit.tipfit): handbook K and T, mirror symmetry, cohesive kinks."""
from __future__ import annotations

import math

import numpy as np
import pytest
import skfem
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crackkit.fracture import williams
from crackkit.analyses.cohesive_growth import CohesiveOptions, run_cohesive
from crackkit.fracture.criteria.merr import MaximumEnergyReleaseRate
from crackkit.fracture.criteria.msed import MinimumStrainEnergyDensity
from crackkit.fracture.criteria.mts import MaximumTangentialStress
from crackkit.fracture.tipstate import tip_states
from crackkit.fem.basis import displacement_basis
from crackkit.fracture.lefm import solve_problem
from crackkit.problems import SENT
from crackkit.problems.center_crack import CenterCrack
from crackkit.problems.cohesive_inclined import CohesiveInclined
from crackkit.fracture.sif import default_radius
from crackkit.fracture.tipfit import fit_williams, series_displacement
from test_cohesive_growth import CLOSED_FORM_DEG, closed_form_kinks  # the criteria's closed forms

CRITERIA = {"mts": MaximumTangentialStress, "msed": MinimumStrainEnergyDensity, "merr": MaximumEnergyReleaseRate}
MU, NU = 1.0 / 2.6, 0.3
KAPPA = 3.0 - 4.0 * NU


def tada_sent(a, W, sigma=1.0):
    """Tada, Paris & Irwin (2000) SENT formula, written out independently."""
    x = math.pi * a / (2 * W)
    F = math.sqrt(2 * W / (math.pi * a) * math.tan(x)) * (0.752 + 2.02 * a / W + 0.37 * (1 - math.sin(x)) ** 3) \
        / math.cos(x)
    return sigma * math.sqrt(math.pi * a) * F


def fit_at(sol, i=0, **kw):
    tip = sol.cmesh.tips[i]
    R = default_radius(sol.cmesh, tip)
    return fit_williams(sol.basis, sol.u, sol.material, tip.position, tip.direction,
                        sol.cmesh.cracks[tip.crack].points, r_in=0.25 * R, r_out=R, end=tip.end, **kw)


# -- the series itself ------------------------------------------------------------------------
def _fd_stress(n, mode, x, y, h=1e-6):
    lam = 2 * MU * NU / (1 - 2 * NU)

    def u(X, Y):
        s = series_displacement(n, np.hypot(X, Y), np.arctan2(Y, X), MU, KAPPA)
        return s[2 * mode], s[2 * mode + 1]

    exx = (u(x + h, y)[0] - u(x - h, y)[0]) / (2 * h)
    eyy = (u(x, y + h)[1] - u(x, y - h)[1]) / (2 * h)
    exy = 0.5 * ((u(x, y + h)[0] - u(x, y - h)[0]) + (u(x + h, y)[1] - u(x - h, y)[1])) / (2 * h)
    return 2 * MU * exx + lam * (exx + eyy), 2 * MU * eyy + lam * (exx + eyy), 2 * MU * exy


@pytest.mark.parametrize("n", range(-3, 8))
@pytest.mark.parametrize("mode", [0, 1])
def test_series_terms_are_traction_free_and_in_equilibrium(n, mode):
    # faces at theta = +-(pi - 1e-5): the normal and shear tractions vanish to O(1e-5) of the stress
    ref = np.abs(_fd_stress(n, mode, 0.7 * math.cos(2.0), 0.7 * math.sin(2.0))).max()
    for th in (math.pi - 1e-5, -math.pi + 1e-5):
        _, syy, sxy = _fd_stress(n, mode, 0.7 * math.cos(th), 0.7 * math.sin(th), h=1e-7)
        assert abs(syy) <= 1e-3 * ref + 1e-7 and abs(sxy) <= 1e-3 * ref + 1e-7
    X, Y, h = 0.5, 0.3, 1e-4
    div_x = ((_fd_stress(n, mode, X + h, Y)[0] - _fd_stress(n, mode, X - h, Y)[0])
             + (_fd_stress(n, mode, X, Y + h)[2] - _fd_stress(n, mode, X, Y - h)[2])) / (2 * h)
    div_y = ((_fd_stress(n, mode, X + h, Y)[2] - _fd_stress(n, mode, X - h, Y)[2])
             + (_fd_stress(n, mode, X, Y + h)[1] - _fd_stress(n, mode, X, Y - h)[1])) / (2 * h)
    assert abs(div_x) < 1e-3 and abs(div_y) < 1e-3


def test_first_terms_are_k_and_t():
    r, t = np.array([0.3, 1.1, 2.0]), np.array([0.4, -2.5, 3.0])
    s = series_displacement(1, r, t, MU, KAPPA)
    root = math.sqrt(2 * math.pi)
    np.testing.assert_allclose(np.array(williams.displacement(root, 0.0, r, t, MU, KAPPA)), [s[0], s[1]], rtol=1e-13)
    np.testing.assert_allclose(np.array(williams.displacement(0.0, root, r, t, MU, KAPPA)), [s[2], s[3]], rtol=1e-13)
    # a_2 = 1 is a uniform sigma_xx = 4 = T
    sxx, syy, sxy = _fd_stress(2, 0, 0.4, -0.2)
    assert sxx == pytest.approx(4.0, rel=1e-6) and abs(syy) < 1e-6 and abs(sxy) < 1e-6


# -- LEFM problems against handbook values --------------------------------------------------------
@pytest.mark.parametrize("aw", [0.2, 0.3, 0.5])
def test_sent_fit_against_tada(aw):
    sol = solve_problem(SENT(W=1.0, H=4.0, a=aw, h=0.05, h_tip=0.002), sif_method="fit")
    ref = tada_sent(aw, 1.0)
    k = sol.sifs[0]
    assert k.method == "fit"
    assert k.K_I == pytest.approx(ref, rel=0.01)
    assert abs(k.K_II) < 1e-3 * ref
    print(f"SENT a/W={aw}: K_I fit {k.K_I:.5f}, Tada {ref:.5f} ({k.K_I / ref - 1:+.2%})")


def test_sent_t_stress_of_a_short_edge_crack():
    """An edge crack in a half-plane has T = -0.526 sigma, biaxiality B = T sqrt(pi a) / K_I = -0.469
    (Larsson & Carlsson 1973; Leevers & Radon 1982, a/W -> 0)."""
    a = 0.05
    sol = solve_problem(SENT(W=1.0, H=4.0, a=a, h=0.05, h_tip=a / 100))
    f = fit_at(sol)
    B = f.T * math.sqrt(math.pi * a) / f.K_I
    assert f.T < 0.0
    assert B == pytest.approx(-0.469, rel=0.02)
    assert f.T == pytest.approx(-0.526, rel=0.03)
    print(f"SENT a/W=0.05: T = {f.T:.4f}, B = {B:.4f}")


def test_inclined_center_crack_fit_k_and_t():
    a, beta = 1.0, 30.0
    sol = solve_problem(CenterCrack(W=50 * a, H=50 * a, a=a, beta_deg=beta, h=3.0, h_tip=0.02), sif_method="fit")
    b = math.radians(beta)
    k0 = math.sqrt(math.pi * a)
    for i, k in enumerate(sol.sifs):  # both tips
        assert k.K_I == pytest.approx(k0 * math.cos(b) ** 2, rel=0.01)
        assert k.K_II == pytest.approx(k0 * math.sin(b) * math.cos(b), rel=0.01)
        # remote uniaxial sigma at beta from the crack normal: T = sigma (sin^2 b - cos^2 b)
        T = fit_at(sol, i).T
        assert T == pytest.approx(-math.cos(2 * b), rel=0.02)
        print(f"tip {i}: K_I {k.K_I:.5f} ({k.K_I / (k0 * math.cos(b) ** 2) - 1:+.2%}), "
              f"K_II {k.K_II:.5f} ({k.K_II / (k0 * math.sin(b) * math.cos(b)) - 1:+.2%}), T {T:.4f}")


# -- mirror symmetry ------------------------------------------------------------------------
def _mirrored(sol):
    """The exact mirror image x -> -x of a solution: mesh, basis and displacement."""
    mesh = sol.basis.mesh
    p = mesh.p * np.array([[-1.0], [1.0]])
    m = skfem.MeshTri1(p, mesh.t[[0, 2, 1]])
    basis = displacement_basis(m, 2)
    u = np.zeros(basis.N)
    u[basis.nodal_dofs[0]] = -sol.u[sol.basis.nodal_dofs[0]]
    u[basis.nodal_dofs[1]] = sol.u[sol.basis.nodal_dofs[1]]
    n = p.shape[1]
    key_old = np.sort(mesh.facets, axis=0)
    key_old = key_old[0] * n + key_old[1]
    key_new = np.sort(m.facets, axis=0)
    key_new = key_new[0] * n + key_new[1]
    order = np.argsort(key_old)
    j = order[np.searchsorted(key_old, key_new, sorter=order)]
    assert np.array_equal(key_old[j], key_new)
    u[basis.facet_dofs[0]] = -sol.u[sol.basis.facet_dofs[0][j]]
    u[basis.facet_dofs[1]] = sol.u[sol.basis.facet_dofs[1][j]]
    return basis, u


@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(beta=st.floats(10.0, 70.0))
def test_exact_mirror_flips_k2_to_round_off(beta):
    sol = solve_problem(CenterCrack(W=20, H=20, a=1, beta_deg=beta, h=2.0, h_tip=0.04))
    basis, u = _mirrored(sol)
    for i, tip in enumerate(sol.cmesh.tips):
        f = fit_at(sol, i)
        pts = sol.cmesh.cracks[tip.crack].points * np.array([-1.0, 1.0])
        R = default_radius(sol.cmesh, tip)
        g = fit_williams(basis, u, sol.material, tip.position * np.array([-1.0, 1.0]), math.pi - tip.direction,
                         pts, r_in=0.25 * R, r_out=R, end=tip.end)
        scale = math.hypot(f.K_I, f.K_II)
        assert abs(g.K_II + f.K_II) < 1e-9 * scale
        assert abs(g.K_I - f.K_I) < 1e-9 * scale
        assert abs(g.T - f.T) < 1e-9 * scale
        assert abs(f.K_II) > 0.1 * scale


def test_mirror_problem_flips_k2():
    p = CenterCrack(W=20, H=20, a=1, beta_deg=35, h=1.5, h_tip=0.02)
    m = CenterCrack(W=20, H=20, a=1, beta_deg=35, h=1.5, h_tip=0.02, mirror=True)
    s1, s2 = solve_problem(p, sif_method="fit"), solve_problem(m, sif_method="fit")
    k1 = sorted((k.K_I, k.K_II) for k in s1.sifs)
    k2 = sorted((k.K_I, -k.K_II) for k in s2.sifs)
    np.testing.assert_allclose(k1, k2, rtol=2e-3, atol=2e-3 * abs(k1[0][0]))


# -- cohesive tips against LEFM ---------------------------------------------------------------
def _lefm_angles(problem):
    sol = solve_problem(problem)
    return {info.end: {n: math.degrees(C().kink_angle(tip)) for n, C in CRITERIA.items()}
            for info, tip in zip(sol.cmesh.tips, tip_states(sol, with_fields=False))}


def test_default_sif_method_is_unchanged():
    assert CohesiveOptions().sif_method == "interaction"


@pytest.mark.parametrize("beta, insertions", [(30.0, 2), (45.0, 1)])
def test_cohesive_fit_gives_lefm_kinks(beta, insertions):
    ref = _lefm_angles(CohesiveInclined(beta_deg=beta))
    res = run_cohesive(CohesiveInclined(beta_deg=beta, insertions=insertions), out=None, criterion="msed",
                       criteria=("mts", "merr"), sif_method="fit")
    first = {}
    for k in res.kinks:
        first.setdefault(k["end"], k)
    assert set(first) == {0, -1}
    p = CohesiveInclined(beta_deg=beta)
    for end, k in first.items():
        closed = closed_form_kinks(k["K_I"], k["K_II"], p.nu, p.plane)   # independent of crackkit
        for name in CRITERIA:
            got = k[f"theta_{name}_deg"]
            assert abs(got - closed[name]) < CLOSED_FORM_DEG, (name, got, closed[name])   # measured <= 7.6e-7
            # measured <= 0.020 deg (both tips, beta = 30 and 45); MTS and MSED are 2.6 deg apart at beta = 30
            assert abs(got - ref[end][name]) < 0.05, (name, got, ref[end][name])


def test_cli_sif_method_fit_matches_tada():
    """``crackkit sif sent --method fit``: K_I of the Williams fit against Tada's handbook value."""
    import contextlib
    import io
    import json
    import math

    from crackkit.app.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["sif", "sent", "--set", "a=0.3", "--method", "fit", "--json"]) == 0
    tip = json.loads(buf.getvalue())["tips"][0]
    r, t = 0.3, math.pi * 0.3 / 2
    F = math.sqrt(math.tan(t) / t) * (0.752 + 2.02 * r + 0.37 * (1 - math.sin(t)) ** 3) / math.cos(t)
    assert tip["method"] == "fit"
    assert tip["K_I"] == pytest.approx(math.sqrt(math.pi * 0.3) * F, rel=0.01)
