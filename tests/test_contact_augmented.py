"""Augmented Lagrangian (Uzawa) contact: the penetration goes below its tolerance at a low penalty.

References: the contact patch test (a uniform pressure ``p0`` across non-matching meshes is transmitted
exactly, a closed form), the pure-penalty penetration ``p0 / eps_N`` of that uniform state (closed form),
the energy balance ``W_ext = U_S + U_f`` (a conservation law) and the Coulomb limit ``T = mu N`` of the
sliding block.
"""
from __future__ import annotations

import numpy as np
import pytest
import skfem

from crackkit.contact import Body, ContactModel, Fix, Load, PairSpec, solve
from crackkit.contact.search import shape
from crackkit.errors import ParameterError
from crackkit.materials import LinearElastic
from crackkit.problems.sliding_block import SlidingBlock

P0 = 10.0


def _block(y0, y1, nx, ny):
    m = skfem.MeshTri.init_tensor(np.linspace(0.0, 1.0, nx + 1), np.linspace(y0, y1, ny + 1))
    tol = 1e-9
    return m.with_boundaries({"bottom": lambda x: np.abs(x[1] - y0) < tol, "top": lambda x: np.abs(x[1] - y1) < tol,
                              "left": lambda x: np.abs(x[0]) < tol})


def _patch(penetration_tol, element="P2", steps=1):
    mat = LinearElastic(1000.0, 0.3)
    lower = Body("lower", _block(-0.5, 0.0, 7, 4), mat, [Fix("bottom", uy=0.0), Fix("left", ux=0.0)], element=element)
    upper = Body("upper", _block(0.0, 0.5, 11, 5), mat, [Fix("left", ux=0.0), Load("top", (0.0, -P0))],
                 element=element)
    pair = PairSpec("lower", ["top"], "upper", ["bottom"], penalty_factor=1.0, penetration_tol=penetration_tol)
    m = ContactModel([lower, upper], [pair])
    res = solve(m, steps=steps)
    assert res.converged
    pr = m.pairs[0]
    pts = pr.last
    N, dN, _ = shape(pr.slave.nn, pts.xi)
    j0 = np.linalg.norm(np.einsum("na,naj->nj", dN, pr.slave.X[pts.facet]), axis=1)
    return m, res, pr, pts.p * (pts.wj / pts.w) / j0


@pytest.mark.parametrize("element", ["P1", "P2"])
def test_uzawa_drives_the_penetration_below_its_tolerance_and_keeps_the_patch_test(element):
    _, _, pen_pr, p_pen = _patch(None, element)
    pen = -pen_pr.last.gap.min()
    # pure penalty at eps_N = E'/h: the uniform state penetrates by p0 / eps_N (closed form; ~1 % of h here;
    # the Cauchy pressure differs from the nominal p0 by the lateral strain of the blocks, ~0.3 %)
    assert pen == pytest.approx(P0 / pen_pr.eps, rel=1e-2)
    m, res, pr, p_nom = _patch(1e-4, element)
    ratio = pr.penetration_ratio()
    assert ratio <= 1e-4 < pen / pr.slave.h
    assert sum(r.diagnostics["augmentations"] for r in res.steps) >= 1
    assert np.abs(p_nom / P0 - 1.0).max() < 1e-3            # the patch test still holds (measured < 1e-6)
    # at convergence the multipliers carry the pressure: the penalty part eps |g| is below tol eps h
    lam = pr.point_multipliers(pr.last)
    assert np.abs(pr.last.p - lam).max() <= 1e-4 * pr.eps * pr.slave.L0.max() * (1 + 1e-9)
    assert res.steps[-1].energy_error < 1e-4                 # W_ext = U_S (measured ~1e-7)


def test_multipliers_are_carried_over_steps_and_restored_on_cut_back():
    m, res, pr, _ = _patch(1e-4, "P1", steps=4)
    its = [r.iterations for r in res.steps]
    # the secant prediction of the multipliers: later steps need no more iterations than the first
    assert max(its[1:]) <= its[0]
    snap = m.snapshot()
    kept = pr.multipliers.copy()
    pr.multipliers[:] = 0.0
    m.restore(snap)
    assert np.array_equal(pr.multipliers, kept)


def test_penetration_tol_is_validated():
    with pytest.raises(ParameterError, match="penetration_tol"):
        _patch(-1.0)


def test_sliding_block_with_augmented_lagrangian_keeps_coulomb_and_the_energy_balance():
    """A finite-strain block pressed on a rigid plane and dragged: T = mu N once sliding, W = U_S + U_f."""
    pb = SlidingBlock(penalty_factor=1.0, large_deformation=True, law="neo-hookean")
    setup = pb.contact_setup()
    setup.pairs[0].penetration_tol = 1e-3
    m = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    res = solve(m, t_end=setup.t_end, steps=setup.steps, seat_substeps=setup.seat_substeps)
    assert res.converged
    pr = m.pairs[0]
    assert pr.penetration_ratio() <= 1e-3
    f = res.steps[-1].pairs["contact"]
    # every point slips at the end: T = mu N to round-off, N the applied load (measured 0 and 8e-14)
    assert abs(f["tangential"]) == pytest.approx(pb.mu * f["normal"], rel=1e-9)
    assert f["normal"] == pytest.approx(pb.normal_load, rel=1e-10)
    for rec in res.steps:
        assert rec.energy_error < 1e-3, (rec.t, rec.energy_error)   # measured at most 2.1e-4


def test_multipliers_move_with_the_slave_when_it_is_remeshed():
    """Contact growth remeshes the slave body: its multipliers must come along (a fresh pair has none).

    The uniformly pressed patch: the multipliers carry the pressure ``P0`` (closed form); after the lower
    block is remeshed finer, the transferred multipliers still carry it and the equilibrium of the new
    model needs no Uzawa update.
    """
    from crackkit.analyses.contact_growth_transfer import transfer_state
    from crackkit.contact.solver import newton

    m, res, pr, _ = _patch(1e-4, "P1", steps=2)
    mat = LinearElastic(1000.0, 0.3)
    lower = Body("lower", _block(-0.5, 0.0, 10, 5), mat, [Fix("bottom", uy=0.0), Fix("left", ux=0.0)], element="P1")
    upper = Body("upper", _block(0.0, 0.5, 11, 5), mat, [Fix("left", ux=0.0), Load("top", (0.0, -P0))],
                 element="P1")
    new = ContactModel([lower, upper], [PairSpec("lower", ["top"], "upper", ["bottom"], penalty_factor=1.0,
                                                 penetration_tol=1e-4)])
    x_new, how = transfer_state(m, new, res.x)
    assert how == {pr.name: "moved"}
    npr = new.pairs[0]
    assert npr.multipliers is not None
    ok, x, its, _, why = newton(new, x_new, 1.0)
    assert ok, why
    assert new.augmentations == 0                              # the carried multipliers hold the constraint
    lam = npr.point_multipliers(npr.last)
    N, dN, _ = shape(npr.slave.nn, npr.last.xi)
    j0 = np.linalg.norm(np.einsum("na,naj->nj", dN, npr.slave.X[npr.last.facet]), axis=1)
    assert np.abs(lam * (npr.last.wj / npr.last.w) / j0 / P0 - 1.0).max() < 1e-2   # they carry P0
