"""Validity of the SIF domain: flagged when it does not fit the body (issue 10, item 8)."""
from __future__ import annotations

import json
import math
import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from crackkit.app.cli import main
from crackkit.errors import SifDomainWarning
from crackkit.geometry import CrackPath, Domain, Hole
from crackkit.fracture.lefm import solve_problem
from crackkit.mesh import TipInfo
from crackkit.problems import SENT
from crackkit.problems.center_crack import CenterCrack
from crackkit.problems.three_hole_beam import ThreeHoleBeam
from crackkit.fracture.sif import MIN_CLEARANCE_ELEMENTS, MIN_DOMAIN_ELEMENTS, clearance, compute_sif, domain_validity


def tada_sent(a, W, sigma=1.0):
    """Tada, Paris & Irwin (2000) SENT formula, written out independently."""
    x = math.pi * a / (2 * W)
    F = math.sqrt(2 * W / (math.pi * a) * math.tan(x)) * (0.752 + 2.02 * a / W + 0.37 * (1 - math.sin(x)) ** 3) \
        / math.cos(x)
    return sigma * math.sqrt(math.pi * a) * F


def solve_recording(problem, **kw):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        sol = solve_problem(problem, **kw)
    return sol, [w for w in rec if issubclass(w.category, SifDomainWarning)]


# --- geometry only: the clearance rule against hand-computed distances ----------------
def _fake_mesh(domain, cracks):
    tips = [TipInfo(ci, e, *c.tip(e), -1) for ci, c in enumerate(cracks) for e in c.tip_ends]
    return SimpleNamespace(domain=domain, cracks=tuple(cracks), tips=tips)


def test_clearance_names_the_nearest_boundary_and_the_ligament():
    dom = Domain.rectangle(0.0, -2.0, 1.0, 2.0)
    cm = _fake_mesh(dom, [CrackPath.straight((0.0, 0.0), (0.97, 0.0))])
    cl = clearance(cm, 0, -1)
    assert cl.distance == pytest.approx(0.03, abs=1e-12)
    assert cl.ligament == pytest.approx(0.03, abs=1e-12)
    assert cl.name == "the boundary 'right'"


def test_clearance_sees_holes_and_other_cracks_between_their_vertices():
    dom = Domain.rectangle(-5.0, -5.0, 5.0, 5.0, holes=(Hole((0.0, 1.5), 0.4, "h1"),))
    main_crack = CrackPath.straight((-1.0, 0.0), (1.0, 0.0), interior=True)
    # a long vertical crack whose vertices are far (> 2) but whose segment passes 0.3 ahead of the right tip
    other = CrackPath.straight((1.3, -2.0), (1.3, 2.0), interior=True)
    cm = _fake_mesh(dom, [main_crack, other])
    right = clearance(cm, 0, -1)
    assert right.distance == pytest.approx(0.3, abs=1e-12) and right.name == "crack 1"
    assert right.ligament == pytest.approx(0.3, abs=1e-12)
    # the left tip: the hole is sqrt(1 + 1.5^2) - 0.4 away, nothing straight ahead but the boundary
    left = clearance(cm, 0, 0)
    assert left.distance == pytest.approx(math.hypot(1.0, 1.5) - 0.4, abs=1e-12) and left.name == "the hole 'h1'"
    assert left.ligament == pytest.approx(4.0, abs=1e-12)


# --- SENT ---------------------------------------------------------------------------------
def test_deep_sent_is_flagged_as_not_valid():
    p = SENT(a=0.999)
    sol, rec = solve_recording(p)
    k = sol.sifs[0]
    assert not k.valid
    assert "ligament" in k.reason and "'right'" in k.reason
    assert len(rec) == 1 and "tip 0:" in str(rec[0].message)
    d = k.as_dict()
    assert d["valid"] is False and d["reason"] == k.reason
    # what the flag protects against: K is far below the handbook value there
    assert k.K_I < 0.7 * tada_sent(0.999, 1.0)


def test_sent_reference_holds_at_a_w_0999():
    """Tada's formula tends to the deep-crack limit 3.975 M / b^1.5, M = sigma W a / 2 (Tada 2.11)."""
    a, W = 0.999, 1.0
    b = W - a
    assert SENT(a=a).reference_K()[0] == pytest.approx(3.975 * W * a / 2 / b**1.5, rel=5e-3)
    assert SENT(a=a).reference_validity() == ""
    assert "H/W" in SENT(a=0.5, H=1.5).reference_validity()


def test_normal_sent_is_valid_without_warning():
    sol, rec = solve_recording(SENT(W=1.0, H=4.0, a=0.5, h=0.1, h_tip=0.004))
    k = sol.sifs[0]
    assert k.valid and k.reason == "" and rec == []
    assert k.K_I == pytest.approx(tada_sent(0.5, 1.0), rel=0.01)


def test_given_radius_beyond_the_ligament_is_flagged():
    sol, _ = solve_recording(SENT(W=1.0, H=4.0, a=0.9, h=0.1, h_tip=0.004))
    tip = sol.cmesh.tips[0]
    ok = compute_sif(sol.basis, sol.u, sol.material, sol.cmesh, tip, "interaction", 0.05)
    bad = compute_sif(sol.basis, sol.u, sol.material, sol.cmesh, tip, "interaction", 0.15)
    assert ok.valid
    assert not bad.valid and "ligament" in bad.reason and "0.1" in bad.reason


def test_too_few_elements_in_a_given_radius_is_flagged():
    sol, _ = solve_recording(SENT(W=1.0, H=4.0, a=0.5, h=0.1, h_tip=0.004))
    tip = sol.cmesh.tips[0]
    valid, reason = domain_validity(sol.cmesh, tip, 0.004)
    assert not valid and "tip elements" in reason and f"< {MIN_DOMAIN_ELEMENTS:g}" in reason


# --- a tip near a hole, near another crack --------------------------------------------------
@pytest.mark.parametrize("h_tip, valid", [(0.02, False), (0.005, True)])
def test_notch_near_a_hole(h_tip, valid):
    # the notch tip at (6, 2.4) is 0.1 below hole1 (centre (6, 2.75), radius 0.25)
    sol, rec = solve_recording(ThreeHoleBeam(notch_x=6.0, notch_depth=2.4, h=0.8, h_tip=h_tip))
    k = sol.sifs[0]
    assert k.valid is valid
    assert len(rec) == (0 if valid else 1)
    if not valid:
        assert "hole 'hole1'" in k.reason and "0.1" in k.reason


def test_tip_near_another_crack():
    p = CenterCrack(W=1.0, H=1.0, a=0.1, h=0.1, h_tip=0.005)
    cracks = [CrackPath.straight((-0.1, 0.0), (0.1, 0.0), interior=True),
              CrackPath.straight((0.13, -0.05), (0.13, 0.05), interior=True)]
    sol, rec = solve_recording(p, cracks=cracks)
    by_end = {(t.crack, t.end): k for t, k in zip(sol.cmesh.tips, sol.sifs)}
    near = by_end[(0, -1)]  # 0.03 = 6 elements from crack 1 (< 8)
    assert 0.03 / 0.005 < MIN_CLEARANCE_ELEMENTS
    assert not near.valid and "crack 1" in near.reason
    assert by_end[(0, 0)].valid  # the far tip, 0.23 from crack 1
    assert any("crack 1" in str(w.message) for w in rec)


# --- command line -----------------------------------------------------------------------------
def test_cli_sif_warns_in_one_line_and_exits_0(capsys):
    assert main(["sif", "sent", "--set", "a=0.999", "--set", "h=0.1", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["valid"] is False and out["tips"][0]["valid"] is False
    assert "ligament" in out["tips"][0]["reason"]
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("crackkit: warning: tip 0: ") and lines[0].endswith("K not reliable")
    assert out["reference"]["valid"] is True


def test_cli_sif_valid_case_is_quiet(capsys):
    assert main(["sif", "sent", "--set", "a=0.4", "--set", "h=0.1", "--set", "h_tip=0.004", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["valid"] is True and out["reason"] == "" and cap.err == ""


def test_cli_flags_a_reference_outside_its_range(capsys):
    assert main(["sif", "sent", "--set", "a=0.4", "--set", "H=1.5", "--set", "h=0.1", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["reference"]["valid"] is False and "H/W" in out["reference"]["reason"]
    assert cap.err.count("crackkit: warning: reference:") == 1


# --- kink with a closed crack ---------------------------------------------------------------------
@pytest.mark.parametrize("criterion", ["mts", "msed", "merr"])
def test_kink_closed_crack_note(capsys, criterion):
    assert main(["kink", "--criterion", criterion, "--k1", "-1", "--k2", "0.5", "--json"]) == 0
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["closed"] is True
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and "closed" in lines[0] and "K_I as 0" in lines[0]
    # the note is true: the angle is that of K_I = 0 (pure mode II; MTS: -acos(1/3) = -70.53 deg)
    assert main(["kink", "--criterion", criterion, "--k1", "0", "--k2", "0.5", "--json"]) == 0
    zero = json.loads(capsys.readouterr().out)
    assert out["theta_deg"] == pytest.approx(zero["theta_deg"], abs=1e-9)
    if criterion == "mts":
        assert out["theta_deg"] == pytest.approx(-math.degrees(math.acos(1 / 3)), abs=1e-6)


def test_kink_open_crack_has_no_note(capsys):
    assert main(["kink", "--criterion", "mts", "--k1", "1", "--k2", "0.5", "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["closed"] is False and cap.err == ""


@pytest.mark.parametrize("a, valid", [(0.3, True), (0.999, False)])
def test_history_csv_has_sif_validity_columns(tmp_path, a, valid):
    import csv

    from crackkit.app.api import run

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SifDomainWarning)
        res = run("sent", parameters={"a": a, "h": 0.1, "h_tip": 0.004}, criterion="mts", da=0.02, steps=0,
                  out=tmp_path / "run", fields=False, plots=False)
    assert res.history[0]["sif_valid"] is valid
    with open(tmp_path / "run" / "history.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows[0]["sif_valid"] == str(valid)
    assert (rows[0]["sif_reason"] == "") is valid
    if not valid:
        assert "ligament" in rows[0]["sif_reason"]


def test_center_crack_reference_is_flagged_where_the_infinite_plate_formula_is_off():
    """Inclined: infinite-plate K; flagged when the straight crack's finite-width factor exceeds 0.5 %."""
    from crackkit.problems.center_crack import CenterCrack

    narrow = CenterCrack(beta_deg=30.0)                      # 2a/W = 0.2: sqrt(sec(pi a/W)) = 1.025
    assert "infinite-plate" in narrow.reference_validity() and "2.5%" in narrow.reference_validity()
    assert CenterCrack(beta_deg=30.0, W=8.0, H=8.0).reference_validity() == ""   # 2a/W = 0.025: 0.04 %
    assert CenterCrack(beta_deg=0.0).reference_validity() == ""                  # finite-width formula, H/W = 3
    assert "H/W >= 3" in CenterCrack(beta_deg=0.0, H=2.0).reference_validity()
