"""Hertz line contact against Johnson (1985): half-width and peak pressure within 3 %."""
from __future__ import annotations

import json

import numpy as np
import pytest

from crackkit.analyses.contact import run_contact
from crackkit.problems.hertz import Hertz, edge_of_contact, hertz_2d


def test_hertz_formulas():
    a, p0 = hertz_2d(10.0, 1.0, 1000.0)
    assert a == pytest.approx(np.sqrt(40.0 / (np.pi * 1000.0)))
    assert p0 * np.pi * a / 2 == pytest.approx(10.0)        # the elliptic profile carries the load
    x = np.linspace(0, 1.2, 61)
    p = np.sqrt(np.clip(1 - x**2, 0, None))
    assert edge_of_contact(x, p) == pytest.approx(1.0, abs=1e-3)


@pytest.fixture(scope="module")
def rigid(tmp_path_factory):
    out = tmp_path_factory.mktemp("hertz")
    pb = Hertz(h_contact=0.1, steps=4)
    return pb, run_contact(pb, out=out), out


def test_hertz_rigid_plane(rigid):
    pb, res, out = rigid
    s = res.summary()
    assert res.converged
    assert abs(s["half_width_error"]) < 0.03        # measured +1.2 % (h = a/10), -0.4 % (h = a/20)
    assert abs(s["peak_pressure_error"]) < 0.03     # measured -0.4 % (h = a/10), -0.3 % (h = a/20)
    # penetration well below the element size (penalty 100 E'/h)
    assert s["penetration_over_h"] < 2e-3
    assert s["total_force"] == pytest.approx(pb.load, rel=0.01)
    # energy balance W_ext = U_S + U_f at every converged step; load control from first touch,
    # the first step's work integrated over geometric internal nodes (trapezoid alone: 6.0 % there)
    err = [r.energy_error for r in res.steps]
    assert max(err) < 0.01, err                     # measured 0.14, 0.37, 0.28, 0.22 %
    prof = pb.profile(res)
    a, p0 = s["hertz_half_width"], s["hertz_peak_pressure"]
    inner = prof["x"] < 0.8 * a
    ref = p0 * np.sqrt(1 - (prof["x"][inner] / a) ** 2)
    assert np.abs(prof["p"][inner] - ref).max() < 0.05 * p0


def test_hertz_run_files(rigid):
    pb, res, out = rigid
    summ = json.loads((out / "summary.json").read_text())
    for k in ("contact_half_width", "peak_pressure", "hertz_half_width", "hertz_peak_pressure", "U_f", "W_ext"):
        assert k in summ
    head = (out / "history.csv").read_text().splitlines()[0].split(",")
    assert "contact:normal" in head and "contact:tangential" in head and "U_f" in head
    import meshio

    m = meshio.read(out / "fields" / f"step_{len(res.steps):04d}.vtu")
    p = m.point_data["contact_pressure"]
    assert p.max() > 0.5 * summ["hertz_peak_pressure"]
    assert "contact_slip" in m.point_data
    c = meshio.read(out / "fields" / f"contact_{len(res.steps):04d}.vtu")
    assert c.point_data["pressure"].max() == pytest.approx(res.model.pairs[0].last.p.max())


def test_hertz_elastic_half_space():
    pb = Hertz(rigid=False, h_contact=0.15, steps=3, h=0.2)
    res = run_contact(pb)
    s = res.summary()
    assert abs(s["half_width_error"]) < 0.03        # measured -1.15 % (h = a/7), -0.25 % (h = a/10)
    assert abs(s["peak_pressure_error"]) < 0.03     # measured -0.2 %, -0.12 %
    assert s["penetration_over_h"] < 1e-2
    assert max(r.energy_error for r in res.steps) < 0.01   # measured 0.22, 0.44, 0.35 % (7.4 % before)


def test_contact_analysis_is_dispatched():
    from crackkit.analyses.base import get_analysis
    from crackkit.analyses.contact import contact_analysis

    assert Hertz.analysis == "contact"
    assert get_analysis("contact") is contact_analysis
