"""Per-step contact diagnostics (issue 12 item 5) and the event control of the contact Newton."""
from __future__ import annotations

import csv

import numpy as np
import pytest
import skfem

from crackkit.analyses.contact import run_contact
from crackkit.contact import Body, ContactModel, Fix, PairSpec, RigidSurface, solve
from crackkit.contact.diagnostics import DIAGNOSTIC_COLUMNS, min_det_f
from crackkit.materials import LinearElastic
from crackkit.problems.sliding_block import SlidingBlock


@pytest.fixture(scope="module")
def sliding(tmp_path_factory):
    out = tmp_path_factory.mktemp("sliding")
    pb = SlidingBlock(nx=6, ny=3, element="P1", steps=10)
    return pb, run_contact(pb, out=out), out


def test_history_has_the_diagnostic_columns(sliding):
    _, res, out = sliding
    with open(out / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(res.steps)
    for k in ("iterations", *DIAGNOSTIC_COLUMNS, "contact:inside_points", "contact:penetration_over_h"):
        assert k in rows[0], k
    assert [int(r["iterations"]) for r in rows] == [s.iterations for s in res.steps]


def test_flips_vanish_once_the_contact_set_settles(sliding):
    _, res, _ = sliding
    d = [s.diagnostics for s in res.steps]
    # steady sliding (the last steps of the drag phase): every point stays closed and slipping
    for rec in d[-2:]:
        assert rec["active_flips"] == 0 and rec["slip_flips"] == 0, rec
    assert all(r["active_flips"] >= 0 and r["slip_flips"] >= 0 for r in d)


def test_penetration_ratio_is_the_penalty_gap(sliding):
    pb, res, _ = sliding
    pr = res.model.pairs[0]
    for s in res.steps:
        f = s.pairs["contact"]
        # the mean pressure is N / W, its penalty gap p / eps_N over the element size W / nx; the
        # deepest point is deeper (the pressure peaks at the block's edges, more so while it is dragged)
        expected = f["normal"] / pb.W / pr.eps / pr.slave.h
        ratio = s.diagnostics["penetration_over_h"]
        assert expected * (1 - 1e-9) <= ratio <= 4.0 * expected      # corner of a coarse P1 block
        assert ratio == pytest.approx(f["max_penetration"] / pr.slave.h, rel=1e-9)   # uniform facets
        assert s.diagnostics["penetration_over_h"] < 0.01
        assert s.diagnostics["inside_points"] >= 0


def test_det_f_is_one_for_a_rigid_motion():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 4), np.linspace(0, 0.5, 3))
    mesh = mesh.with_boundaries({"bottom": lambda x: np.isclose(x[1], 0), "top": lambda x: np.isclose(x[1], 0.5)})
    body = Body("b", mesh, LinearElastic(100.0, 0.3), [Fix("bottom", ux=0.0, uy=0.0)], element="P2")
    plate = RigidSurface("plate", [(1.5, 0.6), (-0.5, 0.6)], side="left")
    m = ContactModel([body], [PairSpec("b", ["top"], "plate")], [plate])
    X = m.mb.bodies[0].model.basis.doflocs
    x = np.zeros(m.mb.ndofs)
    th = 0.3
    R = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    u = R @ X - X + np.array([[0.2], [-0.1]])
    x[0:m.mb.bodies[0].model.n_u:2], x[1:m.mb.bodies[0].model.n_u:2] = u[0], u[1]
    j, name = min_det_f(m, x)
    assert j == pytest.approx(1.0, abs=1e-12) and name == "b"
    # a uniform compression to half the height: det F = 1/2
    x[:] = 0.0
    x[1:m.mb.bodies[0].model.n_u:2] = -0.5 * X[1]
    assert min_det_f(m, x)[0] == pytest.approx(0.5, abs=1e-12)


def test_failed_step_names_the_diagnostic():
    """A plate driven far into a block in one step with two iterations: the message says the penetration."""
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 5), np.linspace(0, 0.5, 3))
    mesh = mesh.with_boundaries({"bottom": lambda x: np.isclose(x[1], 0), "top": lambda x: np.isclose(x[1], 0.5)})
    body = Body("b", mesh, LinearElastic(100.0, 0.3), [Fix("bottom", ux=0.0, uy=0.0)])
    plate = RigidSurface("plate", [(1.5, 0.5 + 1e-4), (-0.5, 0.5 + 1e-4)], side="left",
                         motion=lambda t: (0.0, -0.1 * t))
    m = ContactModel([body], [PairSpec("b", ["top"], "plate")], [plate])
    res = solve(m, steps=1, max_iter=1, dt_min=0.5, event_fraction=None, predictor=False)
    assert not res.converged
    assert "penetration" in res.stop_reason and "slave element size" in res.stop_reason


def test_freeze_holds_the_contact_state_within_the_band(sliding):
    _, res, _ = sliding
    m = res.model
    pr = m.pairs[0]
    x = res.x.copy()
    m.residual(x, res.steps[-1].t, tangent=True)
    act0, slip0 = pr.key_state()
    assert act0.any() and slip0.any()
    m.freeze_events(True)
    try:
        # lift the block by a quarter of the band: the gaps open a little, the held state keeps them closed
        nu = m.mb.bodies[0].model.n_u
        least = float(pr.last.gap[pr.last.closed].max())   # the least penetrated closed point
        x[1:nu:2] += -least + 0.25 * pr.gap_band * pr.slave.h
        a0 = m.tracker.active_flips
        m.residual(x, res.steps[-1].t, tangent=True)
        act1, _ = pr.key_state()
        assert np.array_equal(act0, act1)
        assert m.tracker.active_flips == a0            # (the pressure fell: stick/slip may switch)
    finally:
        m.freeze_events(False)
    m.residual(x, res.steps[-1].t, tangent=True)
    act2, _ = pr.key_state()
    assert (act0 & ~act2).any() and not (act2 & ~act0).any()   # released: some lifted points open
    assert m.events() > 0


def test_event_control_reaches_the_same_state(sliding):
    """The Newton with the contact set held after 2 iterations ends where the free one does."""
    pb, res, _ = sliding
    st = pb.contact_setup()
    m = ContactModel(st.bodies, st.pairs, st.rigid)
    held = solve(m, t_end=st.t_end, steps=st.steps, freeze_after=2)
    assert held.converged
    a, b = held.steps[-1].pairs["contact"], res.steps[-1].pairs["contact"]
    assert a["tangential"] == pytest.approx(b["tangential"], rel=1e-6)
    assert a["normal"] == pytest.approx(b["normal"], rel=1e-6)
