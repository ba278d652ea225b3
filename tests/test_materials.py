"""Material models against closed forms derived by hand, finite differences and the linear law.

Every reference value here is written out from the strain-energy function
by hand (partial derivatives of ``W`` for diagonal ``F``, the classical
simple-shear results), never taken from the code under test.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crackkit.errors import ParameterError
from crackkit.materials import (
    BUILTIN_MATERIALS,
    LinearElastic,
    NeoHookean,
    NeoHookeanIncompressible,
    SaintVenantKirchhoff,
)
from crackkit.registry import Registry

E0, NU0 = 3.0, 0.475  # gelatine-like
MU0 = E0 / (2 * (1 + NU0))
K0 = E0 / (3 * (1 - 2 * NU0))
LAM0 = K0 - 2 * MU0 / 3

FINITE = [SaintVenantKirchhoff, NeoHookean, NeoHookeanIncompressible]


def close(a, b, rtol=1e-8, floor=1e-300):
    """``|a - b| <= rtol * max(|b|, floor)`` elementwise-max."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.abs(b).max(), floor)
    assert np.abs(a - b).max() <= rtol * scale, (a, b)


# -- hand-derived P = dW/dF for F = diag(a, b) (plane strain, F33 = 1) --------------------
def svk_diag(a, b, lam=LAM0, mu=MU0):
    E1, E2 = (a * a - 1) / 2, (b * b - 1) / 2
    S1, S2 = lam * (E1 + E2) + 2 * mu * E1, lam * (E1 + E2) + 2 * mu * E2
    W = lam / 2 * (E1 + E2) ** 2 + mu * (E1**2 + E2**2)
    return np.array([[a * S1, 0], [0, b * S2]]), W


def nh_diag(a, b, lam=LAM0, mu=MU0):
    # W = mu/2 (a^2 + b^2 + 1 - 3) - mu ln(ab) + lam/2 ln(ab)^2
    L = math.log(a * b)
    P1 = mu * a - mu / a + lam * L / a
    P2 = mu * b - mu / b + lam * L / b
    W = mu / 2 * (a * a + b * b - 2) - mu * L + lam / 2 * L * L
    return np.array([[P1, 0], [0, P2]]), W


def nhi_diag(a, b, K=K0, mu=MU0):
    # W = mu/2 ((ab)^(-2/3) (a^2 + b^2 + 1) - 3) + K/2 (ab - 1)^2
    I1 = a * a + b * b + 1
    J = a * b
    P1 = mu / 2 * (-2 / 3 * a ** (-5 / 3) * b ** (-2 / 3) * I1 + J ** (-2 / 3) * 2 * a) + K * (J - 1) * b
    P2 = mu / 2 * (-2 / 3 * b ** (-5 / 3) * a ** (-2 / 3) * I1 + J ** (-2 / 3) * 2 * b) + K * (J - 1) * a
    W = mu / 2 * (J ** (-2 / 3) * I1 - 3) + K / 2 * (J - 1) ** 2
    return np.array([[P1, 0], [0, P2]]), W


DIAG = {SaintVenantKirchhoff: svk_diag, NeoHookean: nh_diag, NeoHookeanIncompressible: nhi_diag}


@pytest.mark.parametrize("cls", FINITE, ids=lambda c: c.name)
@pytest.mark.parametrize("a,b", [(1.3, 1.0), (0.7, 1.0), (2.0, 1.0),  # uniaxial strain
                                 (1.25, 1.25), (0.8, 0.8),              # equibiaxial
                                 (1.5, 0.6)])                           # general stretch
def test_homogeneous_stretch_closed_form(cls, a, b):
    m = cls(E=E0, nu=NU0)
    F = np.diag([a, b])
    P_ref, W_ref = DIAG[cls](a, b)
    close(m.pk1(F), P_ref)
    close(m.energy_density(F), W_ref)
    # vectorised over (nel, nqp) as in scikit-fem
    Fv = np.broadcast_to(F[:, :, None, None], (2, 2, 3, 4)).copy()
    close(m.pk1(Fv)[:, :, 2, 3], P_ref)
    assert m.tangent(Fv).shape == (2, 2, 2, 2, 3, 4)


@pytest.mark.parametrize("gamma", [0.1, 0.5, 1.0])
def test_simple_shear_closed_forms(gamma):
    F = np.array([[1.0, gamma], [0.0, 1.0]])
    g = gamma
    # Saint Venant-Kirchhoff: E = [[0, g/2], [g/2, g^2/2]], S = lam trE I + 2 mu E, P = F S
    S = np.array([[LAM0 * g * g / 2, MU0 * g], [MU0 * g, LAM0 * g * g / 2 + MU0 * g * g]])
    close(SaintVenantKirchhoff(E=E0, nu=NU0).pk1(F), F @ S)
    # Bonet-Wood neo-Hookean, J = 1: P = mu (F - F^-T) = mu [[0, g], [g, 0]]
    close(NeoHookean(E=E0, nu=NU0).pk1(F), MU0 * np.array([[0, g], [g, 0]]))
    # isochoric neo-Hookean, J = 1: sigma = mu dev(b), b = [[1+g^2, g], [g, 1]] (b33 = 1)
    sig = NeoHookeanIncompressible(E=E0, nu=NU0).cauchy(F)
    close(sig, MU0 * np.array([[2 * g * g / 3, g], [g, -g * g / 3]]))


@pytest.mark.parametrize("cls", FINITE, ids=lambda c: c.name)
def test_cauchy_is_symmetric_and_objective(cls):
    m = cls(mu=MU0, K=K0)
    U = np.array([[1.2, 0.1], [0.1, 0.9]])
    t = 0.7
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    s_U = m.cauchy(U)
    s_RU = m.cauchy(R @ U)
    close(s_U, s_U.T, 1e-12)
    close(s_RU, R @ s_U @ R.T, 1e-10)
    close(m.energy_density(R @ U), m.energy_density(U), 1e-12)


def _fd_tangent(m, F, h=1e-6):
    A = np.zeros((2, 2, 2, 2))
    for k in range(2):
        for l in range(2):
            d = np.zeros((2, 2))
            d[k, l] = h
            A[:, :, k, l] = (m.pk1(F + d) - m.pk1(F - d)) / (2 * h)
    return A


def _fd_stress(m, F, h=1e-6):
    P = np.zeros((2, 2))
    for k in range(2):
        for l in range(2):
            d = np.zeros((2, 2))
            d[k, l] = h
            P[k, l] = (m.energy_density(F + d) - m.energy_density(F - d)) / (2 * h)
    return P


near_identity = st.lists(st.floats(-0.3, 0.3), min_size=4, max_size=4)
stretch = st.tuples(st.floats(0.5, 2.0), st.floats(0.5, 2.0), st.floats(-0.5, 0.5), st.floats(-1, 1))


@settings(max_examples=40, deadline=None)
@given(h=near_identity, which=st.sampled_from(FINITE))
def test_tangent_is_derivative_of_stress_near_identity(h, which):
    F = np.eye(2) + np.array(h).reshape(2, 2)
    if np.linalg.det(F) < 0.3:
        return
    m = which(E=E0, nu=NU0)
    A = m.tangent(F)
    close(A, _fd_tangent(m, F), 2e-6)
    close(m.pk1(F), _fd_stress(m, F), 2e-6, floor=m.mu)


@settings(max_examples=40, deadline=None)
@given(s=stretch, which=st.sampled_from(FINITE))
def test_tangent_is_derivative_of_stress_moderate_stretch(s, which):
    l1, l2, shear, angle = s
    R = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    F = R @ np.array([[l1, shear], [0.0, l2]])
    m = which(mu=MU0, K=K0)
    close(m.tangent(F), _fd_tangent(m, F), 5e-6)
    close(m.pk1(F), _fd_stress(m, F), 5e-6, floor=m.mu)


@pytest.mark.parametrize("cls", FINITE, ids=lambda c: c.name)
def test_small_strain_limit_is_linear_elastic(cls):
    m = cls(E=E0, nu=NU0)
    lin = LinearElastic(E=E0, nu=NU0, plane="strain")
    # the tangent at F = I is the linear elasticity tensor lam I(x)I + 2 mu I_sym
    I = np.eye(2)
    C = (LAM0 * np.einsum("ij,kl->ijkl", I, I)
         + MU0 * (np.einsum("ik,jl->ijkl", I, I) + np.einsum("il,jk->ijkl", I, I)))
    close(m.tangent(I), C, 1e-12)
    eps = 1e-7 * np.array([[1.0, 0.4], [0.4, -0.3]])
    sig = LAM0 * np.trace(eps) * I + 2 * MU0 * eps  # written out, not lin.stress
    close(m.pk1(I + eps), sig, 1e-6)
    # W is a difference of O(1) terms: test it at a strain where round-off is far below O(eps)
    e5 = 100 * eps
    s5 = LAM0 * np.trace(e5) * I + 2 * MU0 * e5
    close(m.energy_density(I + e5), 0.5 * np.sum(s5 * e5), 1e-3)
    lm = m.linearized()
    assert isinstance(lm, LinearElastic) and lm.plane == "strain"
    assert lm.E == pytest.approx(E0) and lm.nu == pytest.approx(NU0)
    close(lin.stress(eps), sig, 1e-12)


def test_moduli_pairs_and_validation():
    a = NeoHookean(E=E0, nu=NU0)
    b = NeoHookean(mu=MU0, K=K0)
    assert b.E == pytest.approx(E0, rel=1e-12) and b.nu == pytest.approx(NU0, rel=1e-12)
    assert a.mu == pytest.approx(MU0) and a.K == pytest.approx(K0)
    cases = [
        (dict(E=1.0, nu=0.5), "nu"),
        (dict(E=-1.0, nu=0.3), "E"),
        (dict(E=1.0), "nu"),
        (dict(nu=0.3), "E"),
        (dict(mu=1.0), "K"),
        (dict(mu=0.0, K=1.0), "mu"),
        (dict(mu=1.0, K=-2.0), "K"),
        (dict(E=1.0, nu=0.3, mu=1.0), "mu"),
        (dict(), "E"),
    ]
    for cls in FINITE:
        for kw, key in cases:
            with pytest.raises(ParameterError) as ei:
                cls(**kw)
            assert ei.value.key == key, (cls, kw)
    assert "either" in str(pytest.raises(ParameterError, NeoHookean, E=1.0, nu=0.3, K=2.0).value)


def test_interface_declarations_and_registry():
    reg = Registry("materials")
    for cls in BUILTIN_MATERIALS:
        reg.add(cls)
    assert {"linear-elastic", "saint-venant-kirchhoff", "neo-hookean",
            "neo-hookean-incompressible"} <= set(reg.names())
    for cls in BUILTIN_MATERIALS:
        assert cls.kinematics in ("small", "finite") and cls.history == ()
    m = reg.create("neo-hookean-incompressible", mu=1.0, K=1000.0)
    assert m.kinematics == "finite" and m.bulk == 1000.0
    with pytest.raises(ParameterError):
        reg.create("neo-hookean", E=1.0, nu=0.3, lame=2.0)


def test_linear_elastic_additions():
    le = LinearElastic(E=E0, nu=NU0, plane="strain")
    assert le.volumetric_modulus == pytest.approx(K0)
    ps = LinearElastic(E=E0, nu=NU0, plane="stress")
    assert ps.volumetric_modulus == pytest.approx(ps.lam + ps.mu)
    le2 = LinearElastic.from_moduli(mu=MU0, K=K0)
    assert le2.E == pytest.approx(E0) and le2.nu == pytest.approx(NU0)


# -- the example third-party plug-in ---------------------------------------------------------
# the fixture ``mooney_rivlin`` (tests/conftest.py) puts tests/plugins/mooney_rivlin on sys.path


def test_plugin_material_is_registered_and_correct(mooney_rivlin):
    reg = mooney_rivlin.materials
    assert "mooney-rivlin" in reg.names()
    assert "crackkit_mooney_rivlin" in reg.source("mooney-rivlin")
    mu, K, beta = 2.0, 500.0, 0.3
    m = reg.create("mooney-rivlin", mu=mu, K=K, c01_fraction=beta)
    c10, c01 = mu / 2 * (1 - beta), mu / 2 * beta
    # F = diag(a, b): W = c10 ((ab)^(-2/3)(a^2+b^2+1) - 3) + c01 ((ab)^(-4/3)(a^2 b^2 + a^2 + b^2) - 3)
    #                   + K/2 (ab - 1)^2, differentiated by hand
    for a, b in [(1.3, 1.0), (1.2, 1.2), (0.8, 1.1)]:
        J, I1, I2 = a * b, a * a + b * b + 1, a * a * b * b + a * a + b * b

        def dW(x, y):
            return (c10 * (-2 / 3 * x ** (-5 / 3) * y ** (-2 / 3) * I1 + (x * y) ** (-2 / 3) * 2 * x)
                    + c01 * (-4 / 3 * x ** (-7 / 3) * y ** (-4 / 3) * I2
                             + (x * y) ** (-4 / 3) * (2 * x * y * y + 2 * x))
                    + K * (J - 1) * y)

        close(m.pk1(np.diag([a, b])), np.diag([dW(a, b), dW(b, a)]))
    # simple shear (J = 1): sigma_12 = 2 (C10 + C01) g, sigma_11 - sigma_22 = 2 (C10 + C01) g^2
    g = 0.4
    s = m.cauchy(np.array([[1.0, g], [0.0, 1.0]]))
    close(s[0, 1], 2 * (c10 + c01) * g)
    close(s[0, 0] - s[1, 1], 2 * (c10 + c01) * g * g)
    # tangent and small-strain limit through the same checks as the built-ins
    F = np.array([[1.1, 0.2], [-0.1, 0.95]])
    close(m.tangent(F), _fd_tangent(m, F), 2e-6)
    assert m.linearized().nu == pytest.approx((3 * K - 2 * mu) / (2 * (3 * K + mu)))
