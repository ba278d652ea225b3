"""The run files of a contact-growth run (``crackkit.analyses.contact_growth_output``) on the wedge.

References, each independent of the code under test:

* the boundary conditions: in every VTU file the block's bottom (``y = 0``, rollers) has ``u_y = 0``
  and its centre point ``(0, 0)`` has ``u_x = 0``, while the body moves elsewhere;
* the size of each state: a P1 body of one displacement field has 2 dofs per vertex (the ``dofs``
  column of the history row the file belongs to);
* a problem column with a closed form: the wedge's prescribed lateral travel ``travel sin(tilt) t``;
* the kink records: the tip columns of an insertion row are the fit's ``K_I``, ``K_II``, ``T`` of the
  insertion just made.

Runs: the tilted wedge to its first insertion (~9 s), the symmetric wedge to the first onset without
fields (~6 s), a run stopped by an error after two steps (~2 s).
"""
from __future__ import annotations

import csv
import json
import math

import meshio
import numpy as np
import pytest

from crackkit.analyses.contact_growth import grow_contact
from crackkit.problems.wedge_growth import WedgeGrowth


class WedgeWithDeflection(WedgeGrowth):
    """The wedge with a ``deflection`` column: the lateral travel of the wedge (prescribed, closed form)."""

    def contact_columns(self, model, x, t: float) -> dict:
        return {"deflection": float(model.rigid_offsets(t)[0][0])}


@pytest.fixture(scope="module")
def tilted_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("wedge_outputs")
    pb = WedgeWithDeflection(tilt_deg=5.0)
    res = grow_contact(pb, insertions=1, criterion="mts", out=out)
    return pb, res, out


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _series(out) -> list[str]:
    return [e["name"] for e in json.loads((out / "fields.vtu.series").read_text())["files"]]


def test_tip_columns_are_nan_before_the_first_insertion_and_the_fit_after(tilted_run):
    pb, res, out = tilted_run
    assert res.insertions == 1
    first = next(k for k, r in enumerate(res.history) if r["event"] == "insertion")
    for r in res.history[:first]:
        assert all(math.isnan(r[key]) for key in ("K_I", "K_II", "T"))
    kink = res.kinks[0]
    assert (res.history[first]["K_I"], res.history[first]["K_II"], res.history[first]["T"]) == \
        (kink["fit_K_I"], kink["fit_K_II"], kink["fit_T"])
    for r in res.history[first:]:
        assert math.isfinite(r["K_I"]) and r["K_I"] > 0 and math.isfinite(r["K_II"]) and math.isfinite(r["T"])
    # whether the fit could be vouched for is in every row after it, and said in the notes when it could not
    assert all(r["K_trusted"] == -1 for r in res.history[:first])
    assert all(r["K_trusted"] == int(kink["fit_trusted"]) for r in res.history[first:])
    assert kink["fit_trusted"] or any("cannot be vouched for" in n for n in res.notes)
    rows = _csv(out / "history.csv")
    assert {"K_I", "K_II", "T", "deflection"} <= set(rows[0])
    assert math.isnan(float(rows[0]["K_I"])) and float(rows[-1]["K_I"]) == pytest.approx(res.history[-1]["K_I"])


def test_problem_columns_are_in_every_row(tilted_run):
    pb, res, out = tilted_run
    a = math.radians(pb.tilt_deg)
    for r in res.history:
        assert r["deflection"] == pytest.approx(pb.travel * math.sin(a) * min(r["t"], 1.0), abs=1e-15)
    assert res.history[-1]["deflection"] > 0


def test_wall_time_runs_forward_within_the_run(tilted_run):
    pb, res, out = tilted_run
    times = [r["wall_time"] for r in res.history]
    assert times[0] >= 0.0 and all(b >= a for a, b in zip(times, times[1:]))
    assert times[-1] <= res.wall_time


def test_vtu_series_one_file_per_row_with_the_boundary_conditions(tilted_run):
    pb, res, out = tilted_run
    names = _series(out)
    assert names == [f"fields/step_{k:04d}.vtu" for k in range(len(res.history))]
    for k in sorted({0, len(names) // 2, *(i for i, r in enumerate(res.history) if r["event"] == "insertion"),
                     len(names) - 1}):
        m = meshio.read(out / names[k])
        assert 2 * len(m.points) == res.history[k]["dofs"]            # P1, one body: two dofs per vertex
        tri = m.cells_dict["triangle"]
        assert tri.max() < len(m.points) and np.all(m.cell_data_dict["body"]["triangle"] == 0)
        u = m.point_data["displacement"]
        assert u.shape == (len(m.points), 3) and np.all(u[:, 2] == 0)
        bottom = np.isclose(m.points[:, 1], 0.0)
        centre = bottom & np.isclose(m.points[:, 0], 0.0)
        assert bottom.sum() > 2 and centre.sum() == 1
        assert np.all(u[bottom, 1] == 0.0) and u[centre, 0] == pytest.approx(0.0, abs=0.0)
        assert np.isfinite(m.point_data["von_mises"]).all() and (m.point_data["von_mises"] >= 0).all()
        d = m.cell_data_dict["damage"]["line"]
        assert len(d) > 0 and np.all((d >= 0) & (d <= 1))
        if k > 0:
            assert np.abs(u[:, :2]).max() > 0                        # the body moved: the zeros above are the BCs
            assert m.point_data["contact_pressure"].max() > 0
            assert (out / f"fields/contact_{k:04d}.vtu").exists()
    last = meshio.read(out / names[-1])
    body = res.model.mb.bodies[0]
    assert len(last.points) == body.skmesh.p.shape[1] and len(last.cells_dict["triangle"]) == body.skmesh.t.shape[1]


def test_energy_and_deflection_plots(tilted_run):
    pb, res, out = tilted_run
    for name in ("energy.png", "deflection_penetration.png", "force_penetration.png", "path.png"):
        assert (out / name).stat().st_size > 0, name
    assert "plot_error" not in json.loads((out / "summary.json").read_text())


def test_fields_off_writes_no_vtu_and_the_stop_says_where(tmp_path):
    res = grow_contact(WedgeGrowth(), insertions=0, criterion="mts", out=tmp_path, fields=False)
    assert not (tmp_path / "fields").exists() and not (tmp_path / "fields.vtu.series").exists()
    assert (tmp_path / "energy.png").stat().st_size > 0
    assert not (tmp_path / "deflection_penetration.png").exists()      # no deflection column
    r = res.history[-1]
    s = json.loads((tmp_path / "summary.json").read_text())["stop_reason"]
    assert s == res.stop_reason and s.startswith("maximum number of insertions reached (0); at row ")
    assert f"step {r['step']}" in s and f"penetration = {r['displacement']:.6g}" in s


def test_a_failing_run_writes_its_last_converged_state(tmp_path):
    calls = {"n": 0}

    def fail_after_two_steps(step, total, message=""):
        calls["n"] += 1
        if calls["n"] >= 2:
            raise RuntimeError("injected")

    with pytest.raises(RuntimeError, match="injected"):
        grow_contact(WedgeGrowth(), insertions=1, criterion="mts", out=tmp_path, plots=False, fields_every=1000,
                     progress=fail_after_two_steps)
    summary = json.loads((tmp_path / "summary.json").read_text())
    last = _csv(tmp_path / "history.csv")[-1]
    assert last["step"] == "2" and float(last["t"]) > 0.1
    assert summary["stop_reason"] == (f"failed at row 3 (last converged: step 2, step, t = {float(last['t']):.6g}, "
                                      f"penetration = {float(last['displacement']):.6g}): RuntimeError: injected")
    # the start (always written) and the last converged state (written on the stop), not the steps between
    assert _series(tmp_path) == ["fields/step_0000.vtu", "fields/step_0002.vtu"]
    assert "last converged state: fields/step_0002.vtu (history step 2)" in summary["notes"]
    m = meshio.read(tmp_path / "fields/step_0002.vtu")
    assert np.abs(m.point_data["displacement"]).max() > 0


@pytest.mark.parametrize("reading", ["energy", "williams"])
def test_a_failed_fit_stops_only_the_run_it_drives(reading):
    """An annulus too small to hold a node: the fit fails at the first insertion.

    Read by ``"williams"`` the run cannot go on (its direction is the fit's): it stops saying so. Read by
    ``"energy"`` the fit is only for the record: the failure is recorded with the kink, K is NaN and the
    insertion is made along the sampled fields' direction.
    """
    res = grow_contact(WedgeGrowth(tilt_deg=5.0), insertions=1, criterion="mts", r_c=0.05, radii=(1e-9, 2e-9),
                       tip_reading=reading, fields=False, plots=False)
    if reading == "williams":
        assert res.insertions == 0 and "Williams fit failed" in res.stop_reason
        return
    assert res.insertions == 1
    kink = res.kinks[0]
    assert "fit_failed" in kink and kink["fit_trusted"] is False
    assert math.isfinite(kink["theta_deg"]) and "theta_williams_deg" not in kink
    row = next(r for r in res.history if r["event"] == "insertion")
    assert math.isnan(row["K_I"]) and row["K_trusted"] == 0
