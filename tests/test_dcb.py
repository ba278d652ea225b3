"""Double cantilever beam with a cohesive mid-plane against beam theory, and its run outputs.

One run of ``crackkit run dcb --json`` with the defaults (through the command
line, in-process) serves every check: the files it writes are read back.
"""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math

import numpy as np
import pytest

from crackkit.errors import GeometryError, ParameterError, UnknownNameError
from crackkit.geometry import CrackPath
from crackkit.mesh import build_mesh
from crackkit.problems.dcb import DCB


def _register():
    from crackkit.plugin.manager import components

    comps = components()
    if "dcb" not in comps.problems:
        comps.problems.add(DCB)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The default DCB run through the CLI; returns (problem, summary, history columns, out folder)."""
    from crackkit.app.cli import main

    _register()
    out = tmp_path_factory.mktemp("dcb")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["run", "dcb", "--json", "--quiet", "--out", str(out)])
    assert code == 0
    summary = json.loads(buf.getvalue())
    with open(out / "history.csv") as f:
        rows = list(csv.DictReader(f))
    cols = {k: np.array([_num(r[k]) for r in rows]) for k in rows[0]}
    return DCB(), summary, cols, out


def _num(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def test_run_finishes_and_writes_its_files(run):
    p, summary, cols, out = run
    assert summary["problem"] == "dcb" and summary["analysis"] == "cohesive"
    assert summary["stop_reason"] == "final load reached"
    for key in ("parameters", "steps", "wall_time", "dofs", "crackkit_version", "peak_force", "law"):
        assert key in summary
    assert summary["parameters"]["a0"] == p.a0 and summary["law"] == "bilinear"
    assert summary["criterion"] is None and summary["kinks"] == []   # the mid-plane is fixed: nothing to pick
    assert summary["dofs"] > 1000 and summary["steps"] == len(cols["step"]) - 1
    for name in ("history.csv", "path.csv", "summary.json", "force_displacement.png", "fields.vtu.series"):
        assert (out / name).is_file(), name
    for key in ("step", "force", "displacement", "U_G", "U_S", "W_ext", "crack_length", "cz_length",
                "tip_x", "tip_y", "theta_deg", "U_coh", "U_visc"):
        assert key in cols, key
    assert np.all(np.diff(cols["displacement"]) >= 0.0)
    assert cols["displacement"][-1] == pytest.approx(p.opening)
    # fields: a VTU per recorded step with the damage of the interface as line-cell data
    import meshio

    series = json.loads((out / "fields.vtu.series").read_text())
    last = meshio.read(out / series["files"][-1]["name"])
    assert "displacement" in last.point_data
    lines = [i for i, c in enumerate(last.cells) if c.type == "line"]
    assert lines and last.cell_data["damage"][lines[0]].max() == pytest.approx(1.0)


def test_initial_stiffness_matches_corrected_beam_theory(run):
    p, _, cols, _ = run
    k = cols["force"][1:4] / cols["displacement"][1:4]
    ref = 1.0 / p.compliance()
    np.testing.assert_allclose(k, ref, rtol=0.01)   # measured -0.12, -0.24, -0.43 % (the zone starts to soften)
    print(f"initial stiffness {k[0]:.6g} vs corrected beam theory {ref:.6g} ({k[0] / ref - 1:+.2%})")


def test_peak_load_matches_lefm_with_the_corrected_crack_length(run):
    p, summary, cols, _ = run
    peak = cols["force"].max()
    ref = p.peak_force()
    # measured -4.1 %: a model difference (the cohesive zone against LEFM with a0 + chi h), not discretisation;
    # the band only asks that the peak be below the LEFM one by a few per cent
    assert -0.06 < peak / ref - 1.0 < -0.02
    assert summary["peak_force"] == pytest.approx(peak)
    print(f"peak {peak:.6g} vs LEFM with a0 + chi h: {ref:.6g} ({peak / ref - 1:+.2%})")


def test_propagation_follows_the_beam_theory_curve(run):
    p, _, cols, _ = run
    F, d = cols["force"], cols["displacement"]
    k = int(np.argmax(F))
    post = d > 1.15 * d[k]
    assert post.sum() >= 5
    err = F[post] / p.propagation_force(d[post]) - 1.0
    assert np.max(np.abs(err)) < 2e-3                    # measured 6.2e-4
    # the crack grew by several millimetres and the force fell
    assert cols["crack_length"][-1] > p.a0 + 3.0 and F[-1] < 0.9 * F[k]
    print(f"post-peak: {post.sum()} points, max |P / P_beam - 1| = {np.max(np.abs(err)):.3%}")


def test_energy_balance_at_every_converged_step(run):
    _, _, cols, _ = run
    W = cols["W_ext"][1:]
    stored = cols["U_S"][1:] + cols["U_G"][1:] + cols["U_coh"][1:] + cols["U_visc"][1:]
    strict = np.abs(W - stored) / W                  # without any jump term
    assert np.all(strict < 1e-3)                     # measured 3.9e-4
    assert np.all(np.abs(cols["energy_error"][1:]) < 1e-3)
    assert cols["U_G"][-1] > 0.25 * W[-1]
    # Clapeyron: the stored energy is half the work of the end forces on the final displacements
    # (the interface counts as secant springs), exact at equilibrium, independent of the step rule
    half = 0.5 * cols["force"][1:] * cols["displacement"][1:]
    np.testing.assert_allclose(cols["U_S"][1:] + cols["U_coh"][1:], half, rtol=1e-7)   # measured 5e-9
    print(f"energy balance: max |W_ext - (U_S + U_G + U_coh + U_visc)| / W_ext = {strict.max():.2e}")


def test_dissipation_of_the_broken_part_is_gc_times_its_area(run):
    p, _, cols, _ = run
    L = cols["broken_length"]
    sel = L > 1.0
    assert sel.sum() >= 3
    ratio = cols["broken_dissipation"][sel] / (p.Gc * p.b * L[sel])
    np.testing.assert_allclose(ratio, 1.0, atol=0.02)       # measured -1.15 .. -0.36 %
    # and the crack length is the pre-crack plus the broken length
    np.testing.assert_allclose(cols["crack_length"], p.a0 + L, rtol=0, atol=1e-9)
    print(f"broken dissipation / (G_c b L_broken): {ratio.min():.4f} .. {ratio.max():.4f}")


def test_forces_scale_with_the_width():
    """A short elastic run with b = 2: the force (and stiffness) per the whole width doubles."""
    from crackkit.analyses.cohesive_growth import run_cohesive

    a = run_cohesive(DCB(opening=0.5, steps=2), out=None)
    b = run_cohesive(DCB(opening=0.5, steps=2, b=2.0), out=None)
    assert b.history[-1]["force"] == pytest.approx(2 * a.history[-1]["force"], rel=1e-9)
    assert b.history[-1]["W_ext"] == pytest.approx(2 * a.history[-1]["W_ext"], rel=1e-9)
    assert DCB(b=2.0).peak_force() == pytest.approx(2 * DCB().peak_force())


def test_through_crack_mesh_and_parameters():
    p = DCB()
    cm = build_mesh(p.domain(), p.cracks(), **p.mesh_controls())
    assert cm.tips == []                                         # a through crack has no tip
    m = cm.mesh
    # the far end of the mid-plane is opened too: two nodes at (L, 0)
    at_end = np.flatnonzero(np.hypot(m.p[0] - p.L, m.p[1]) < 1e-9)
    assert at_end.size == 2
    assert m.boundaries["crack0_plus"].size == m.boundaries["crack0_minus"].size
    with pytest.raises(GeometryError):
        build_mesh(p.domain(), p.cracks(), h=1.0, h_tip=0.5)   # without allow_split it must refuse
    with pytest.raises(ParameterError):
        DCB(a0=39.0)
    with pytest.raises(UnknownNameError):
        DCB(law="no-such-law")
    assert 0.6 < p.chi() < 0.75 and p.compliance(p.a0) > p.compliance(p.a0 - 1.0)
    # the interior of the domain still refuses a crack leaving it
    with pytest.raises(GeometryError):
        build_mesh(p.domain(), [CrackPath(np.array([[0.0, 0.0], [p.L + 1.0, 0.0]]))], h=1.0, h_tip=0.5,
                   allow_split=True)


def test_units_are_the_users_si_and_mm_give_the_same_run():
    """The same specimen in N-mm-MPa and in SI (m, Pa, J/m^2): equal forces, energies scaled by 1e-3."""
    from crackkit.analyses.cohesive_growth import run_cohesive

    mm = DCB(opening=2.6, steps=4)
    si = DCB(L=0.04, h=0.001, b=0.001, a0=0.025, E=1e11, Gc=300.0, sigma_max=4e7, opening=2.6e-3, steps=4)
    a, b = run_cohesive(mm, out=None), run_cohesive(si, out=None)
    assert a.history[-1]["U_G"] > 0.0                           # the zone has started to soften
    for ra, rb in zip(a.history, b.history):
        assert rb["force"] == pytest.approx(ra["force"], rel=1e-6, abs=1e-12)
        assert rb["W_ext"] == pytest.approx(1e-3 * ra["W_ext"], rel=1e-6, abs=1e-15)
        assert rb["U_G"] == pytest.approx(1e-3 * ra["U_G"], rel=1e-5, abs=1e-15)
        assert rb["crack_length"] == pytest.approx(1e-3 * ra["crack_length"], rel=1e-9)


def test_api_run_hands_cohesive_problems_to_their_analysis(tmp_path):
    """``crackkit.api.run`` dispatches on the problem's analysis; the elastic part is beam theory."""
    from crackkit.app.api import run
    from crackkit.analyses.cohesive_growth import CohesiveResult

    res = run("dcb", parameters={"opening": 0.5}, steps=2, out=tmp_path)
    assert isinstance(res, CohesiveResult) and res.stop_reason == "final load reached"
    F, d = res.column("force"), res.column("displacement")
    assert F[-1] / d[-1] == pytest.approx(1.0 / DCB().compliance(), rel=0.02)   # measured -0.87 %
    assert (tmp_path / "history.csv").exists() and (tmp_path / "summary.json").exists()
    with pytest.raises(TypeError, match="no_such_option"):
        run("sent", no_such_option=1)


def test_unknown_law_lists_the_known_ones():
    with pytest.raises(UnknownNameError, match="bilinear") as err:
        DCB(law="no-such-law")
    assert "no-such-law" in str(err.value)


def test_kinematics_the_cohesive_analysis_cannot_honour_are_refused():
    from crackkit.analyses.cohesive_growth import run_cohesive

    with pytest.raises(ParameterError, match="large_deformation"):
        run_cohesive(DCB(large_deformation=True), out=None)
    with pytest.raises(ParameterError, match="formulation"):
        run_cohesive(DCB(formulation="mixed"), out=None)
