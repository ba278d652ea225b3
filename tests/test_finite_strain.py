"""Total-Lagrangian finite-strain solves against closed forms, the linear limit and energy balance."""
from __future__ import annotations

import math

import numpy as np
import pytest
import skfem
from skfem import ElementTriP2, ElementVector, FacetBasis

from crackkit.continuum import ContinuumModel, cantilever, rectangle_mesh, solve
from crackkit.errors import ParameterError, SolverError
from crackkit.materials import LinearElastic, NeoHookean, NeoHookeanIncompressible

E, NU = 100.0, 0.3
MU, LAM = E / (2 * (1 + NU)), E * NU / ((1 + NU) * (1 - 2 * NU))


def square(n=3):
    return skfem.MeshTri.init_tensor(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1))


def nh_P(a, b, mu, lam):
    """Bonet-Wood P for F = diag(a, b), differentiated by hand."""
    L = math.log(a * b)
    return mu * (a - 1 / a) + lam * L / a, mu * (b - 1 / b) + lam * L / b


@pytest.mark.parametrize("formulation", ["displacement", "mixed"])
def test_homogeneous_biaxial_stretch_under_dead_traction(formulation):
    """Rollers on x=0, y=0; tractions P.N on x=1, y=1 give back F = diag(a, b) exactly."""
    a, b = 1.3, 0.85
    P11, P22 = nh_P(a, b, MU, LAM)
    m = ContinuumModel(square(), NeoHookean(E=E, nu=NU), large_deformation=True,
                       formulation=formulation)
    m.fix(m.dofs_where(lambda x: x[0] < 1e-12, [0]))
    m.fix(m.dofs_where(lambda x: x[1] < 1e-12, [1]))
    m.add_traction(lambda x: np.abs(x[0] - 1) < 1e-12, [P11, 0.0])
    m.add_traction(lambda x: np.abs(x[1] - 1) < 1e-12, [0.0, P22])
    r = solve(m, steps=4)
    X = m.doflocs
    assert np.allclose(r.u[0::2], (a - 1) * X[0], atol=1e-9)
    assert np.allclose(r.u[1::2], (b - 1) * X[1], atol=1e-9)
    assert r.formulation == formulation and r.large_deformation
    if formulation == "mixed":  # the pressure is the Bonet-Wood volumetric stress K ln J
        K = LAM + 2 * MU / 3
        assert np.allclose(r.p, K * math.log(a * b), rtol=1e-8)


def test_prescribed_rotation_is_stress_free():
    t = 0.9  # a large rigid rotation: linear kinematics would strain the body
    R = np.array([[math.cos(t), -math.sin(t)], [math.sin(t), math.cos(t)]])
    for large in (True, False):
        m = ContinuumModel(square(), NeoHookeanIncompressible(E=E, nu=0.49), large_deformation=large)
        edge = m.dofs_where(lambda x: (x[0] < 1e-12) | (x[0] > 1 - 1e-12) | (x[1] < 1e-12) | (x[1] > 1 - 1e-12))
        X = m.doflocs[:, edge // 2]
        UX = (R - np.eye(2)) @ X
        m.fix(edge, UX[edge % 2, np.arange(edge.size)])
        r = solve(m, steps=2)
        if large:
            assert abs(r.strain_energy) < 1e-9 * MU
        else:
            assert r.strain_energy > 1e-2 * MU  # small strain sees (R - I) as strain


def test_tiny_load_matches_linear_solution():
    L, h, P = 10.0, 1.0, 1e-4
    mat = NeoHookeanIncompressible(E=E, nu=0.475)
    big = cantilever(L, h, E, 0.475, P, large_deformation=True, material=mat, steps=1)
    lin = cantilever(L, h, E, 0.475, P, material=LinearElastic(E=E, nu=0.475))
    assert big["formulation"] == lin["formulation"] == "mixed"
    # geometric nonlinearity is O(deflection / L) ~ 1e-5 relative here
    assert big["tip_deflection"] == pytest.approx(lin["tip_deflection"], rel=1e-4)
    # the switch: the same finite material without large deformation is its linearisation
    small = cantilever(L, h, E, 0.475, P, large_deformation=False, material=mat)
    assert small["tip_deflection"] == pytest.approx(lin["tip_deflection"], rel=1e-12)


def elastica_tip(alpha: float) -> tuple[float, float]:
    """Tip displacement ``(u_x, u_y) / L`` of the inextensible Euler-Bernoulli cantilever under a dead
    transverse end load, ``alpha = P L^2 / (E' I)`` (Bisshopp & Drucker, Q. Appl. Math. 3 (1945) 272):
    ``theta'' = -alpha cos(theta)`` on ``s in [0, 1]``, ``theta(0) = 0``, ``theta'(1) = 0``, by shooting."""
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    def end(k0):
        def rhs(s, y):
            return [y[1], -alpha * math.cos(y[0]), math.cos(y[0]), math.sin(y[0])]
        return solve_ivp(rhs, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-12).y[:, -1]

    _, _, x, y = end(brentq(lambda k0: end(k0)[1], 0.0, alpha))
    return x - 1.0, y


def test_large_deflection_is_stiffer_and_shortens_the_beam():
    L, h, P = 10.0, 1.0, 0.15  # linear tip deflection ~ 0.55 L
    lin = cantilever(L, h, E, NU, P, material=NeoHookean(E=E, nu=NU))
    big = cantilever(L, h, E, NU, P, material=NeoHookean(E=E, nu=NU), large_deformation=True)
    assert lin["tip_deflection"] > 0.35 * L
    assert 0.5 * lin["tip_deflection"] < big["tip_deflection"] < 0.95 * lin["tip_deflection"]
    ux, uy = big["tip_displacement"]
    assert ux < -0.05 * L  # the tip moves inwards
    # against the elastica (alpha = 1.638: u = (-0.1226, 0.4361) L), plane strain E' = E / (1 - nu^2);
    # measured u_y +0.73 % (mostly the shear compliance the elastica lacks: +0.40 % in the linear case),
    # u_x +0.14 %
    ex, ey = elastica_tip(P * L**2 / (E / (1 - NU**2) * h**3 / 12))
    assert uy == pytest.approx(ey * L, rel=0.02)
    assert ux == pytest.approx(ex * L, rel=5e-3)


def _stored_energy_bonet_wood(mesh, u, mu, lam):
    """Independent of crackkit's kernels: skfem's vector P2 basis and W written out."""
    vb = skfem.Basis(mesh, ElementVector(ElementTriP2()), intorder=6)
    H = vb.interpolate(u).grad
    F = H + np.eye(2)[:, :, None, None]
    J = F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
    I1 = np.einsum("ij...,ij...->...", F, F) + 1.0
    W = mu / 2 * (I1 - 3) - mu * np.log(J) + lam / 2 * np.log(J) ** 2
    return float(np.sum(W * vb.dx))


def test_energy_balance_under_dead_load():
    """External work (trapezoidal over 40 load steps) equals the stored energy within 0.5 %."""
    L, h, P = 10.0, 1.0, 0.3  # tip deflection ~ 0.55 L
    mesh = rectangle_mesh(L, h, 20, 2)
    m = ContinuumModel(mesh, NeoHookean(E=E, nu=NU), large_deformation=True)
    m.fix(m.dofs_where(lambda x: x[0] < 1e-9))

    def t(x):
        return np.stack([0 * x[1], 1.5 * P / h * (1 - 4 * x[1] ** 2 / h**2)])

    m.add_traction(lambda x: np.abs(x[0] - L) < 1e-9, t)
    r = solve(m, steps=40, record=True, grow=False)
    assert len(r.history) == 41 and r.load_factors[-1] == 1.0
    # work of the dead traction, from skfem's facet interpolation of u on x = L
    fb = FacetBasis(mesh, ElementVector(ElementTriP2()),
                    facets=mesh.facets_satisfying(lambda x: np.abs(x[0] - L) < 1e-9), intorder=6)
    tq = t(fb.global_coordinates().value)

    def load_dot(u):
        return float(np.sum(np.einsum("i...,i...->...", tq, fb.interpolate(u).value) * fb.dx))

    W_ext = sum(0.5 * (r.load_factors[k] + r.load_factors[k - 1])
                * (load_dot(r.history[k][: m.n_u]) - load_dot(r.history[k - 1][: m.n_u]))
                for k in range(1, len(r.history)))
    W_int = _stored_energy_bonet_wood(mesh, r.u, MU, LAM)
    assert r.displacement_at([[L], [0.0]])[1, 0] > 0.5 * L
    assert W_ext == pytest.approx(W_int, rel=5e-3)
    # the solver's own bookkeeping agrees with the independent evaluation
    assert r.strain_energy == pytest.approx(W_int, rel=1e-6)
    assert r.external_work() == pytest.approx(W_ext, rel=1e-9)


def test_cut_back_recovers_from_a_too_large_step():
    L, h, P = 10.0, 1.0, 2.0
    kw = dict(material=NeoHookeanIncompressible(E=E, nu=NU), large_deformation=True, nx=20, ny=2)
    one = cantilever(L, h, E, NU, P, steps=1, **kw)
    many = cantilever(L, h, E, NU, P, steps=16, **kw)
    assert one["result"].cutbacks >= 1
    assert one["load_factors"][-1] == 1.0
    assert one["tip_deflection"] == pytest.approx(many["tip_deflection"], rel=1e-7)


def test_failure_is_reported():
    m = ContinuumModel(square(2), NeoHookean(E=E, nu=NU), large_deformation=True)
    m.fix(m.dofs_where(lambda x: x[0] < 1e-12))
    m.add_traction(lambda x: np.abs(x[0] - 1) < 1e-12, [-50 * E, 0.0])  # crushes the square
    with pytest.raises(SolverError, match="min_increment"):
        solve(m, steps=1, min_increment=0.05, max_iter=8)


def test_parameter_checks_and_substitutions():
    mesh = square(2)
    with pytest.raises(ParameterError) as ei:
        ContinuumModel(mesh, LinearElastic(E=E, nu=NU, plane="stress"), large_deformation=True)
    assert ei.value.key == "large_deformation"
    with pytest.raises(ParameterError) as ei:
        ContinuumModel(mesh, NeoHookean(E=E, nu=NU), element="P1", formulation="mixed")
    assert ei.value.key == "element"
    with pytest.raises(ParameterError):
        ContinuumModel(mesh, NeoHookean(E=E, nu=NU), formulation="locking-free")
    m = ContinuumModel(mesh, LinearElastic(E=E, nu=NU), large_deformation=True)
    assert m.material.name == "saint-venant-kirchhoff" and m.notes
    m = ContinuumModel(mesh, NeoHookean(E=E, nu=NU))
    assert m.material.name == "linear-elastic" and not m.finite
