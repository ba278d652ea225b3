"""Wedge splitting: cohesive interfaces inside a body in frictional contact, one Newton system.

References, each independent of the code under test:

* energy: ``W_ext`` (work of the wedge, trapezoidal in time) against the sum of
  the strain and penalty energy, the recoverable and dissipated cohesive
  energy and the frictional dissipation;
* mirror symmetry of the exactly symmetric mesh and loading;
* Griffith: in steady propagation the dissipation grows by ``G_c`` per unit of new
  broken length.

A consistency check, not a verification: the statics of a rigid wedge,
``H = P / (2 tan(alpha + phi))``, ``tan(phi) = T / N`` (``= mu`` in full slip;
``mu = 0``: ``H = P / (2 tan(alpha))``), see
:class:`crackkit.problems.wedge_splitting.WedgeSplitting`. ``P``, ``H``, ``N`` and
``T`` are all sums of the same contact tractions, so the relation holds by
construction (to round-off) whatever the solution; it checks the bookkeeping of
the force sums. The energy balance and the ``G_c`` slope above are the
independent checks of the same runs.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from crackkit.contact import Body, ContactModel, Fix, solve
from crackkit.contact.cohesive import CohesiveSpec
from crackkit.errors import ParameterError
from crackkit.problems.wedge_splitting import WedgeSplitting


def run(**kw):
    pb = WedgeSplitting(**kw)
    st = pb.contact_setup()
    m = ContactModel(st.bodies, st.pairs, st.rigid)
    body = m.mb.bodies[0]
    rows = []

    def on_step(res, rec):
        rows.append({"rec": rec, "forces": pb.wedge_forces(m.pairs[0]), "Lb": pb.broken_length(body)})

    res = solve(m, t_end=st.t_end, steps=st.steps, on_step=on_step)
    return pb, m, res, rows


@pytest.fixture(scope="module")
def friction_run():
    """mu = 0.3, the wedge driven to propagation over most of the ligament (P1, ~2.4k dofs)."""
    return run(mu=0.3)


def test_energy_balance_every_step(friction_run):
    pb, m, res, rows = friction_run
    assert res.converged
    last = res.steps[-1]
    assert last.U_G > 0.5 * pb.Gc * pb.ligament       # the crack ran through most of the ligament
    assert last.U_f > 0.3 * last.W_ext and last.U_coh > 0 and last.U_S > 0
    for rec in res.steps:
        gap = abs(rec.W_ext - rec.U_S - rec.U_coh - rec.U_G - rec.U_f)
        assert gap <= 0.01 * rec.W_ext                 # measured at most 4.3e-3 (first step), 1e-4 at the end
        total = rec.U_S + rec.U_coh + rec.U_G + rec.U_f
        assert rec.energy_error == pytest.approx(gap / max(rec.W_ext, total), rel=1e-9)
    assert "U_G" in last.row() and res.summary()["U_G"] == last.U_G


def test_wedge_statics_with_friction_consistency(friction_run):
    """Consistency of the force sums (holds by construction, see the module docstring)."""
    pb, m, res, rows = friction_run
    a = pb.alpha
    full_slip = 0
    for r in rows:
        f = r["forces"]
        ref = f["P"] / (2 * math.tan(a + math.atan(f["T_over_N"])))
        assert f["H_left"] == pytest.approx(ref, rel=1e-9)   # measured 1e-13 (round-off)
        assert f["H_right"] == pytest.approx(ref, rel=1e-9)
        if f["slipping"] == f["active"]:
            full_slip += 1
            assert f["T_over_N"] == pytest.approx(pb.mu, rel=1e-6)
            assert f["H_left"] == pytest.approx(f["H_ref_mu"], rel=1e-5)
    assert full_slip >= len(rows) - 2                   # only the first steps (no anchors yet, onset) stick


def test_frictionless_wedge_statics_consistency():
    """Consistency of the force sums (by construction); the energy balance is the independent check."""
    pb, m, res, rows = run(mu=0.0, travel=0.04, steps=3)
    assert res.converged and len(rows) >= 3
    for r in rows:
        f = r["forces"]
        assert f["T"] == 0.0
        assert f["H_left"] == pytest.approx(f["P"] / (2 * math.tan(pb.alpha)), rel=1e-9)
        assert f["H_right"] == pytest.approx(f["H_left"], rel=1e-9)
    assert rows[-1]["rec"].U_G > 0                     # loaded into the softening of the cohesive zone
    # the independent check of this run: energy balance, measured 0.69, 1.06, 2.2 % (three coarse steps)
    assert max(r["rec"].energy_error for r in rows) < 0.05


def test_symmetry_no_mode_two(friction_run):
    pb, m, res, rows = friction_run
    body = m.mb.bodies[0]
    u = res.x[: body.model.n_u]
    i, j = pb.mirror_dofs(body)
    assert i.size > 0.4 * body.model.basis.N
    scale = np.abs(u).max()
    assert np.abs(u[2 * i] + u[2 * j]).max() <= 1e-8 * scale          # u_x mirrored
    assert np.abs(u[2 * i + 1] - u[2 * j + 1]).max() <= 1e-8 * scale  # u_y equal
    prof = body.interfaces[0].profile(u)
    assert np.abs(prof["delta_t"]).max() <= 1e-8 * np.abs(prof["delta_n"]).max()   # no sliding of the faces
    assert np.all(np.abs(prof["xy"][0]) < 1e-12)                         # damage only on the symmetry line
    f = rows[-1]["forces"]
    assert f["H_left"] == pytest.approx(f["H_right"], rel=1e-8)


def test_dissipation_grows_with_gc_times_broken_length(friction_run):
    pb, m, res, rows = friction_run
    # developed zone: first point broken well behind us; stop two zone lengths before the ligament end
    prop = [(r["Lb"], r["rec"].U_G) for r in rows if 0.15 <= r["Lb"] <= pb.ligament - 0.4]
    assert len(prop) >= 4
    L, U = np.array(prop).T
    assert L[-1] - L[0] > 0.6
    slope = np.polyfit(L, U, 1)[0]
    assert slope == pytest.approx(pb.Gc, rel=0.02)                       # measured -0.8 %
    assert (U[-1] - U[0]) / (L[-1] - L[0]) == pytest.approx(pb.Gc, rel=0.02)


def test_history_committed_only_on_converged_steps(friction_run):
    pb, m, res, rows = friction_run
    ci = m.mb.bodies[0].interfaces[0]
    snap = m.snapshot()
    before = ci.dissipated_energy()
    x = res.x.copy()
    # an iterate far beyond the converged state changes only the trial history
    m.residual(2.0 * x, 1.0, tangent=False)
    assert ci.dissipated_energy() == before
    m.restore(snap)
    assert ci.dissipated_energy() == before


def test_bad_input_is_refused():
    with pytest.raises(ParameterError, match="free"):
        CohesiveSpec("bilinear", free=((0.0, 0.0),))
    with pytest.raises(ParameterError, match="frame"):
        CohesiveSpec("bilinear", frame="lagrangian")
    with pytest.raises(ParameterError, match="tip_clearance"):
        WedgeSplitting(travel=0.2)
    pb = WedgeSplitting()
    mesh = pb.mesh()
    from crackkit.materials import LinearElastic

    with pytest.raises(ParameterError, match="path"):       # a plain mesh has no crack path of its own
        Body("b", mesh, LinearElastic(1.0, 0.3), [Fix("bottom", uy=0.0)],
             cohesive=CohesiveSpec("bilinear", free=((0.0, 2.7), (0.0, 2.4))))
    with pytest.raises(ParameterError, match="boundary"):
        Body("b", mesh, LinearElastic(1.0, 0.3), [Fix("bottom", uy=0.0)],
             cohesive=CohesiveSpec("bilinear", plus="nowhere"))


def test_finite_strain_option():
    """Total Lagrangian neo-Hookean bulk, cohesive openings in the current frame: the same checks."""
    pb, m, res, rows = run(mu=0.3, large_deformation=True)
    assert res.converged
    assert m.mb.bodies[0].interfaces[0].interface.frame == "current"
    assert max(s.energy_error for s in res.steps) < 0.01                        # measured 4.5e-3
    for r in rows:   # statics: a consistency check of the force sums (by construction)
        f = r["forces"]
        assert f["H_left"] == pytest.approx(f["P"] / (2 * math.tan(pb.alpha + math.atan(f["T_over_N"]))), rel=1e-9)
    L, U = np.array([(r["Lb"], r["rec"].U_G) for r in rows if 0.15 <= r["Lb"] <= pb.ligament - 0.4]).T
    assert np.polyfit(L, U, 1)[0] == pytest.approx(pb.Gc, rel=0.02)            # measured -0.8 %


def test_contact_run_files(tmp_path):
    """``run_contact`` writes the cohesive energies and the problem's statics check."""
    import csv
    import json

    from crackkit.analyses.contact import run_contact

    res = run_contact(WedgeSplitting(mu=0.3, travel=0.04, steps=2), out=tmp_path, fields=False)
    with open(tmp_path / "history.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(res.steps) and {"U_coh", "U_G", "U_f", "energy_error"} <= set(rows[0])
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert abs(summary["statics_error"]) < 1e-6 and summary["U_G"] > 0
