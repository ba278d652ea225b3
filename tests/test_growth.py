"""Crack growth: first kinks against closed forms, straight growth, mirror symmetry, convergence in da."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from crackkit.app.api import run


def mts_closed(k1, k2):
    """Erdogan & Sih (1963), with K_II > 0 giving a negative angle."""
    if k2 == 0:
        return 0.0
    return 2 * math.atan((k1 - math.sqrt(k1**2 + 8 * k2**2)) / (4 * k2))


def msed_closed(k1, k2, kappa):
    """Sih (1974): local minimum of S(theta) nearest 0 on the side opposite to K_II (dense search)."""
    th = np.linspace(-math.pi + 1e-3, math.pi - 1e-3, 200001)
    c, s = np.cos(th), np.sin(th)
    a11 = (1 + c) * (kappa - c)
    a12 = s * (2 * c - (kappa - 1))
    a22 = (kappa + 1) * (1 - c) + (1 + c) * (3 * c - 1)
    S = a11 * k1**2 + 2 * a12 * k1 * k2 + a22 * k2**2
    interior = np.nonzero((S[1:-1] < S[:-2]) & (S[1:-1] < S[2:]))[0] + 1
    side = -np.sign(k2) if k2 else 1.0
    cand = [i for i in interior if np.sign(th[i]) == side or k2 == 0]
    return float(th[min(cand, key=lambda i: abs(th[i]))])


def merr_closed(k1, k2):
    """Hussain, Pu & Underwood (1974) G(theta), maximised by a dense search."""
    th = np.linspace(-math.pi * 0.999, math.pi * 0.999, 200001)
    c, s = np.cos(th), np.sin(th)
    g = (4 / (3 + c**2) ** 2) * ((1 - th / np.pi) / (1 + th / np.pi)) ** (th / np.pi) * (
        (1 + 3 * c**2) * k1**2 - 8 * s * c * k1 * k2 + (9 - 5 * c**2) * k2**2)
    return float(th[np.argmax(g)])


@pytest.mark.parametrize("beta", [20.0, 45.0, 70.0])
def test_first_kink_of_inclined_crack_matches_closed_forms(beta, tmp_path):
    res = run("center-crack", parameters=dict(W=20, H=20, a=1, beta_deg=beta, h=1.5, h_tip=0.02),
              criterion="mts", criteria=["mts", "msed", "merr"], da=0.05, steps=1, out=tmp_path, fields=False,
              plots=False)
    rows = [r for r in res.history if r["step"] == 0]
    kappa = 3 - 4 * 0.3
    b = math.radians(beta)
    for r in rows:
        k1, k2 = r["K_I"], r["K_II"]
        assert math.degrees(mts_closed(k1, k2)) == pytest.approx(r["theta_mts_deg"], abs=0.5)
        assert math.degrees(msed_closed(k1, k2, kappa)) == pytest.approx(r["theta_msed_deg"], abs=0.5)
        assert math.degrees(merr_closed(k1, k2)) == pytest.approx(r["theta_merr_deg"], abs=0.5)
        # and against the closed forms at the handbook K of an infinite plate
        k0 = math.sqrt(math.pi)
        assert math.degrees(mts_closed(k0 * math.cos(b) ** 2, k0 * math.sin(b) * math.cos(b))) == \
            pytest.approx(r["theta_mts_deg"], abs=0.5)
    # the new segment at the +x tip really goes along beta + theta
    pts = res.paths[0].points
    seg = pts[-1] - pts[-2]
    tip_row = max(rows, key=lambda r: r["tip_x"])
    assert math.degrees(math.atan2(seg[1], seg[0])) == pytest.approx(beta + tip_row["theta_mts_deg"], abs=1e-6)
    assert np.linalg.norm(seg) == pytest.approx(0.05)


def test_sent_grows_straight(tmp_path):
    res = run("sent", parameters=dict(a=0.3, h=0.1, h_tip=0.005), criterion="msed", da=0.05, steps=4,
              out=tmp_path, fields=True, plots=True)
    pts = res.paths[0].points
    assert pts[-1, 0] == pytest.approx(0.5)
    assert np.abs(pts[:, 1]).max() < 1e-3 * 1.0  # < 0.1% of W
    # the files a user opens
    with open(tmp_path / "history.csv") as f:
        rows = list(csv.DictReader(f))
    for col in ("step", "crack_length", "tip_x", "tip_y", "K_I", "K_II", "J", "load_factor", "criterion",
                "theta_deg", "theta_msed_deg"):
        assert col in rows[0]
    assert len(rows) == 5
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["steps"] == 4 and s["states"] == 5 and "maximum number of steps" in s["stop_reason"]
    assert (tmp_path / "fields.vtu.series").exists() and (tmp_path / "path.png").exists()
    import meshio

    m = meshio.read(tmp_path / "fields" / "step_0004.vtu")
    assert "displacement" in m.point_data
    # load factor for G = Gc = 1: lambda = sqrt(E' Gc) / K_I
    r0 = rows[0]
    assert float(r0["load_factor"]) == pytest.approx(math.sqrt(1 / (1 - 0.09)) / float(r0["K_I"]), rel=1e-9)


def test_tip_reaching_boundary_stops_and_says_so(tmp_path):
    res = run("sent", parameters=dict(a=0.5, h=0.1, h_tip=0.01), da=0.1, steps=20, fields=False)
    assert "boundary 'right'" in res.stop_reason
    assert res.paths[0].points[-1, 0] < 1.0


def test_mirror_image_mirrors_the_path():
    kw = dict(criterion="mts", da=0.05, steps=3, fields=False)
    p = dict(W=4, H=4, a=0.2, beta_deg=40, h=0.3, h_tip=0.01)
    a = run("center-crack", parameters=p, **kw).paths[0].points
    b = run("center-crack", parameters={**p, "mirror": True}, **kw).paths[0].points
    b_m = b * np.array([-1.0, 1.0])
    # same vertex set (mirroring reverses the order of the interior crack's points)
    d = np.linalg.norm(a[:, None, :] - b_m[None], axis=2).min(axis=1)
    assert d.max() < 1e-4 * 4  # meshes differ, so agreement is to discretisation noise


def _distance_between_paths(p, q):
    """Largest distance from the vertices of p to the polyline q."""
    a, b = q[:-1], q[1:]
    d = b - a
    out = 0.0
    for x in p:
        t = np.clip(np.einsum("ij,ij->i", x - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        out = max(out, np.linalg.norm(x - (a + t[:, None] * d), axis=1).min())
    return out


def test_path_converges_as_da_halves():
    p = dict(W=4, H=4, a=0.2, beta_deg=45, h=0.3, h_tip=0.01)
    kw = dict(criterion="mts", corrector=True, fields=False, max_length=0.8)
    coarse = run("center-crack", parameters=p, da=0.08, steps=50, **kw).paths[0].points
    fine = run("center-crack", parameters=p, da=0.04, steps=50, **kw).paths[0].points
    size = math.hypot(4, 4)
    # compare over the common extent
    n = min(np.abs(coarse[:, 0]).max(), np.abs(fine[:, 0]).max())
    dev = _distance_between_paths(coarse[np.abs(coarse[:, 0]) <= n], fine)
    assert dev < 6e-4 * size                     # measured 1.9e-4 (1.1e-3 over a 5.7 diagonal)


def test_force_displacement_record_is_consistent_with_J():
    """Compliance method: G = F^2/2 dC/da from the run's record equals the interaction-integral J."""
    res = run("sent", parameters=dict(a=0.3, h=0.05, h_tip=0.002), da=0.02, steps=1, fields=False)
    r0, r1 = res.history[0], res.history[1]
    F = 1.0 * 1.0  # nominal end force sigma W
    C0 = r0["displacement"] / r0["force"]
    C1 = r1["displacement"] / r1["force"]
    G = 0.5 * F**2 * (C1 - C0) / 0.02
    J_mid = 0.5 * (r0["J"] + r1["J"])
    assert G == pytest.approx(J_mid, rel=0.02)
    # and the critical force is sqrt(Gc/J) times the nominal one
    assert r0["force"] == pytest.approx(math.sqrt(1.0 / r0["J"]) * F, rel=1e-3)  # MTS uses K_I^2/E' ~ J
