"""Coulomb friction: return mapping, consistent tangents, the sliding block, energy balance."""
from __future__ import annotations

import numpy as np
import pytest
import skfem

from crackkit.contact import Body, ContactModel, Fix, Load, PairSpec, RigidSurface, return_map, solve
from crackkit.analyses.contact import run_contact
from crackkit.contact.segment import assemble_pairs
from crackkit.materials import LinearElastic
from crackkit.problems.sliding_block import SlidingBlock


def test_return_map_stick_and_slip():
    tau, slip, dg = return_map(np.array([0.5, -0.5, 2.0, -3.0]), np.array([10.0, 10.0, 5.0, 5.0]), 0.3)
    assert np.allclose(tau, [0.5, -0.5, 1.5, -1.5])
    assert slip.tolist() == [False, False, True, True]
    assert np.allclose(dg, [0, 0, 0.5, 1.5])


def test_return_map_complex_step_derivative():
    h = 1e-30
    tau, _, _ = return_map(np.array([2.0 + 1j * h]), np.array([5.0 + 3j * h]), 0.3)
    assert np.imag(tau)[0] / h == pytest.approx(0.9)      # slip: d tau / d p = mu, d tau / d trial = 0
    tau, _, _ = return_map(np.array([1.0 + 1j * h]), np.array([5.0]), 0.3)
    assert np.imag(tau)[0] / h == pytest.approx(1.0)      # stick


def _two_blocks(mu, element="P2", segmented=None):
    def block(y0, y1, nx, ny):
        m = skfem.MeshTri.init_tensor(np.linspace(0, 1, nx + 1), np.linspace(y0, y1, ny + 1))
        return m.with_boundaries({"bottom": lambda x: np.isclose(x[1], y0), "top": lambda x: np.isclose(x[1], y1)})

    mat = LinearElastic(1000.0, 0.3)
    low = Body("low", block(-0.5, 0, 5, 3), mat, [Fix("bottom", ux=0.0, uy=0.0)], element=element)
    up = Body("up", block(0, 0.4, 7, 3), mat, [Fix("top", ux=0.0, uy=0.0)], element=element)
    return ContactModel([low, up], [PairSpec("up", ["bottom"], "low", ["top"], mu=mu, segmented=segmented)])


@pytest.mark.parametrize("mu,element,segmented,tol", [(0.0, "P2", False, 1e-6), (0.3, "P2", False, 1e-6),
                                                      (0.3, "P1", False, 1e-6), (0.0, "P2", True, 1e-2)])
def test_contact_tangent_matches_finite_differences(mu, element, segmented, tol):
    """Complex-step tangents are exact; with mortar segmentation the (neglected) motion of
    the break points leaves a relative error of ~1e-3 (measured 1.6e-3 here)."""
    m = _two_blocks(mu, element, segmented)
    rng = np.random.default_rng(3)
    x = np.zeros(m.mb.ndofs)
    u = m.mb.displacement(np.ones(m.mb.ndofs)) > 0
    x[u] = 1e-3 * rng.standard_normal(u.sum())
    # press the upper block down by 5e-3 and shift it so that every point slips (mu > 0)
    up = slice(m.mb.offsets[1], m.mb.offsets[1] + m.mb.bodies[1].model.n_u)
    x[up][1::2] -= 5e-3
    if mu > 0:  # anchors where the points are now: then shift, so the trial traction is far beyond mu p
        m.pairs[0].commit(m.mb.displacement(x))
        x[up][0::2] += 2e-2
    r, K, _, _ = assemble_pairs(m.pairs, x, m.mb.ndofs, [])
    if mu > 0:
        assert m.pairs[0].last.slip[m.pairs[0].last.p > 0].all()
    d = np.zeros_like(x)
    d[u] = rng.standard_normal(u.sum()) * 1e-8
    rp = assemble_pairs(m.pairs, x + d, m.mb.ndofs, [], tangent=False)[0]
    rm = assemble_pairs(m.pairs, x - d, m.mb.ndofs, [], tangent=False)[0]
    fd = 0.5 * (rp - rm)
    assert np.linalg.norm(K @ d - fd) < tol * np.linalg.norm(fd)
    if mu == 0:
        assert abs(K - K.T).max() < 1e-9 * abs(K).max()


@pytest.fixture(scope="module")
def sliding():
    pb = SlidingBlock()
    res = run_contact(pb)
    return pb, res, res.summary()


def test_sliding_block_tangential_force_is_mu_n_once_sliding(sliding):
    pb, res, s = sliding
    assert s["normal_force"] == pytest.approx(pb.normal_load, rel=1e-6)
    assert s["tangential_force"] == pytest.approx(pb.mu * s["normal_force"], rel=0.01)
    # the reaction of the dragged top is the friction force
    assert abs(s["reactions"]["block:Rx"]) == pytest.approx(s["tangential_force"], rel=1e-6)
    sliding_steps = [r for t, r in zip(s["t"], s["T_over_muN"]) if t >= 1.5]
    assert np.allclose(sliding_steps, 1.0, atol=0.01)


def test_sliding_block_sticks_below_mu_n(sliding):
    pb, res, s = sliding
    ratios = np.array(s["T_over_muN"])
    t = np.array(s["t"])
    assert np.all(ratios[t <= 1.0] < 0.01)           # normal loading: no drag
    first = next(k for k, tt in enumerate(t) if tt > 1.0)
    assert ratios[first] < 0.99                        # first drag step: (partial) stick, T < mu N
    assert np.all(ratios <= 1.0 + 1e-6)                # never above the Coulomb limit
    # while sticking, the bottom has not slid: the dissipation is tiny
    assert res.steps[first - 1].U_f < 1e-3 * s["U_f"]


def test_sliding_block_dissipation_is_mu_n_times_slip(sliding):
    pb, res, s = sliding
    assert s["U_f"] == pytest.approx(pb.mu * s["normal_force"] * s["sliding_distance"], rel=0.01)
    assert s["sliding_distance"] > 0.8 * pb.slip


def test_energy_balance_every_step(sliding):
    pb, res, s = sliding
    for rec in res.steps:
        assert abs(rec.W_ext - rec.U_S - rec.U_f) <= 0.01 * max(abs(rec.W_ext), 1e-12)
    assert s["max_energy_error"] < 0.01


def test_rigid_surface_with_prescribed_motion_does_work():
    """A rigid plate pushed into a block: W_ext counts the rigid surface's work."""
    m0 = skfem.MeshTri.init_tensor(np.linspace(0, 1, 6), np.linspace(0, 0.5, 4))
    mesh = m0.with_boundaries({"bottom": lambda x: np.isclose(x[1], 0), "top": lambda x: np.isclose(x[1], 0.5)})
    body = Body("b", mesh, LinearElastic(100.0, 0.3), [Fix("bottom", ux=0.0, uy=0.0)])
    plate = RigidSurface("plate", [(1.5, 0.5 + 1e-4), (-0.5, 0.5 + 1e-4)], side="left",
                         motion=lambda t: (0.0, -0.01 * t))
    m = ContactModel([body], [PairSpec("b", ["top"], "plate", mu=0.2)], [plate])
    res = solve(m, steps=5)
    assert res.converged
    last = res.steps[-1]
    assert last.pairs["b-plate"]["normal"] > 0
    assert abs(last.W_ext - last.U_S - last.U_f) < 0.01 * last.W_ext
    # equilibrium: reaction at the fixed bottom balances the plate force
    assert last.reactions["b:Ry"] == pytest.approx(last.pairs["b-plate"]["normal"], rel=1e-5)


def test_sliding_block_finite_strain_nearly_incompressible():
    """Total Lagrangian, mixed u-p neo-Hookean at nu = 0.475 (gelatine), 3 % normal strain."""
    pb = SlidingBlock(large_deformation=True, law="neo-hookean-incompressible", nu=0.475, normal_load=30.0,
                      slip=0.1)
    res = run_contact(pb)
    s = res.summary()
    assert res.converged
    assert res.model.mb.bodies[0].model.formulation == "mixed"
    assert s["friction_ratio"] == pytest.approx(1.0, abs=0.01)
    assert s["max_energy_error"] < 0.01                   # measured 0.18 %
    assert s["U_f"] == pytest.approx(s["U_f_reference"], rel=0.03)   # measured -1.4 % (Poisson slip not in s)


def test_failed_steps_are_cut_back_and_restored():
    """Newton limited to 4 iterations: big steps fail, are undone (friction history too) and halved."""
    pb = SlidingBlock(nx=6, ny=3)
    st = pb.contact_setup()
    m = ContactModel(st.bodies, st.pairs, st.rigid)
    res = solve(m, t_end=st.t_end, steps=2, max_iter=4, event_fraction=None)
    assert res.converged and res.cutbacks > 0
    s = res.steps[-1]
    assert abs(s.pairs["contact"]["tangential"]) == pytest.approx(pb.mu * s.pairs["contact"]["normal"], rel=0.01)
    assert abs(s.W_ext - s.U_S - s.U_f) < 0.01 * s.W_ext


def test_two_deformable_bodies_slide_with_coulomb_friction():
    """Block on block (non-matching meshes), pressed then dragged: T = mu N, energy balanced."""
    def block(y0, y1, x0, x1, nx, ny):
        m = skfem.MeshTri.init_tensor(np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1))
        return m.with_boundaries({"bottom": lambda x: np.isclose(x[1], y0), "top": lambda x: np.isclose(x[1], y1)})

    mat = LinearElastic(1000.0, 0.3)
    low = Body("low", block(-0.5, 0.0, -0.5, 1.5, 12, 3), mat, [Fix("bottom", ux=0.0, uy=0.0)])
    up = Body("up", block(0.0, 0.4, 0.0, 1.0, 7, 3), mat,
              [Load("top", (0.0, -10.0)), Fix("top", ux=lambda t: 0.05 * min(max(t - 1, 0), 1))])
    m = ContactModel([low, up], [PairSpec("up", ["bottom"], "low", ["top"], mu=0.3, name="c")])
    res = solve(m, t_end=2.0, steps=10)
    assert res.converged
    s = res.steps[-1]
    assert s.pairs["c"]["normal"] == pytest.approx(10.0, rel=1e-3)
    assert abs(s.pairs["c"]["tangential"]) == pytest.approx(0.3 * s.pairs["c"]["normal"], rel=0.01)
    assert abs(s.reactions["up:Rx"]) == pytest.approx(3.0, rel=0.01)
    for rec in res.steps:
        assert abs(rec.W_ext - rec.U_S - rec.U_f) <= 0.01 * rec.W_ext
