"""The benchmark problems: three-hole beam (Bittencourt et al. 1996) and SCB (Ayatollahi et al. 2006)."""
from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from crackkit.errors import ParameterError
from crackkit.fem.elasticity import stiffness
from crackkit.fracture.lefm import solve_problem
from crackkit.mesh import build_mesh
from crackkit.problems.scb import SemiCircularBend
from crackkit.problems.three_hole_beam import CONFIGURATIONS, HOLE_RADIUS, HOLES, ThreeHoleBeam

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"


def mts_angle(K_I: float, K_II: float) -> float:
    """Erdogan-Sih kink angle (rad, counter-clockwise from the crack direction)."""
    if K_II == 0.0:
        return 0.0
    return 2.0 * math.atan((K_I - math.sqrt(K_I**2 + 8.0 * K_II**2)) / (4.0 * K_II))


def reactions(sol, problem) -> dict:
    """Reaction forces (fx, fy) at the named support points."""
    K = stiffness(sol.basis, sol.material)
    r = K @ sol.u - sol.f
    nd = sol.basis.nodal_dofs
    return {name: (float(r[nd[0, n]]), float(r[nd[1, n]])) for name, n in sol.cmesh.points.items()
            if name.startswith("support")}


# --- meshes ----------------------------------------------------------------------------


@pytest.mark.parametrize("problem", [ThreeHoleBeam(), SemiCircularBend(beta_deg=30.0)], ids=["beam", "scb"])
def test_mesh_builds_with_named_points_holes_and_crack_faces(problem):
    cm = build_mesh(problem.domain(), problem.cracks(), **problem.mesh_controls())
    m = cm.mesh
    # every node belongs to an element (no orphan nodes that would make the stiffness singular)
    assert len(np.unique(m.t)) == m.p.shape[1]
    for name, xy in problem.domain().points.items():
        assert np.allclose(m.p[:, cm.points[name]], xy, atol=1e-9 * problem.size), name
    assert len(m.boundaries["crack0_plus"]) > 0 and len(m.boundaries["crack0_minus"]) > 0
    for h in problem.domain().holes:
        assert len(m.boundaries[h.name]) >= 16, h.name  # holes resolved by the local refinement
    assert len(cm.tips) == 1


# --- three-hole beam -----------------------------------------------------------------------


@pytest.fixture(scope="module")
def beam_B():
    p = ThreeHoleBeam()
    return p, solve_problem(p)


@pytest.fixture(scope="module")
def beam_A():
    p = ThreeHoleBeam(notch_x=5.0, notch_depth=1.5)
    return p, solve_problem(p)


def test_three_hole_beam_geometry_is_bittencourts():
    p = ThreeHoleBeam()
    d = p.domain()
    assert d.bbox == pytest.approx((0.0, 0.0, 20.0, 8.0))
    assert d.points == {"support_left": (1.0, 0.0), "support_right": (19.0, 0.0), "load": (10.0, 8.0)}
    assert [h.center for h in d.holes] == [(6.0, 2.75), (6.0, 4.75), (6.0, 6.75)]
    assert all(h.radius == 0.25 for h in d.holes)
    assert np.allclose(p.cracks()[0].points, [[4.0, 0.0], [4.0, 1.0]])


def test_three_hole_beam_is_held_statically_determinate(beam_B):
    p, sol = beam_B
    assert np.all(np.isfinite(sol.u))
    r = reactions(sol, p)
    # pin and roller under a mid-span load: P/2 up at each support, no horizontal reaction
    assert r["support_left"][1] == pytest.approx(p.P / 2, rel=1e-8)
    assert r["support_right"][1] == pytest.approx(p.P / 2, rel=1e-8)
    assert abs(r["support_left"][0]) < 1e-8 * p.P


@pytest.mark.parametrize("which", ["beam_B", "beam_A"])
def test_three_hole_beam_kinks_towards_the_holes(which, request):
    """K_II > 0 (crackkit's convention): the crack turns clockwise, towards +x, the holes and the load."""
    p, sol = request.getfixturevalue(which)
    k = sol.sifs[0]
    assert k.K_I > 0
    assert k.K_II > 0.05 * k.K_I
    theta = math.degrees(mts_angle(k.K_I, k.K_II))
    assert -25.0 < theta < -5.0  # measured: -12.6 (B) and -16.8 (A) deg
    # the kinked direction points into the region between the notch and the holes
    phi = math.radians(90.0) + math.radians(theta)
    assert math.cos(phi) > 0


def test_three_hole_beam_sifs_are_mesh_converged(beam_B):
    """A convergence check, not a verification: the K of the default mesh against those of a tip mesh four
    times finer (no published K for this beam is at hand; the values recorded from crackkit are gone)."""
    p, sol = beam_B
    k = sol.sifs[0]
    kf = solve_problem(ThreeHoleBeam(h_tip=p.h_tip / 4)).sifs[0]
    assert k.K_I == pytest.approx(kf.K_I, rel=1e-3)      # measured -3.5e-4
    assert k.K_II == pytest.approx(kf.K_II, rel=1e-3)    # measured -2.7e-4


def test_three_hole_beam_mirror_flips_K_II(beam_B):
    p, sol = beam_B
    pm = ThreeHoleBeam(mirror=True)
    assert np.allclose([h.center for h in pm.domain().holes], [(14.0, 2.75), (14.0, 4.75), (14.0, 6.75)])
    km = solve_problem(pm).sifs[0]
    k = sol.sifs[0]
    assert km.K_I == pytest.approx(k.K_I, rel=5e-3)
    assert km.K_II == pytest.approx(-k.K_II, rel=3e-2)


def test_three_hole_beam_nearest_hole():
    p = ThreeHoleBeam()
    name, gap = p.nearest_hole((6.0, 4.4))
    assert name == "hole2" and gap == pytest.approx(0.35 - HOLE_RADIUS, abs=1e-12)


# --- semi-circular bend ------------------------------------------------------------------------


def scb_Y(**kw) -> tuple[float, float]:
    p = SemiCircularBend(**kw)
    k = solve_problem(p).sifs[0]
    return p.geometry_factors(k.K_I, k.K_II)


@pytest.mark.parametrize("S_R, a_R", [(0.5, 0.3), (0.8, 0.3), (0.5, 0.5)])
def test_scb_mode_I_against_isrm_fit(S_R, a_R):
    """beta = 0 against the ISRM suggested-method fit (Kuruppu et al. 2014), itself a fit to FE results."""
    R = 50.0
    p = SemiCircularBend(R=R, S=S_R * R, a=a_R * R)
    k = solve_problem(p).sifs[0]
    Y_I, Y_II = p.geometry_factors(k.K_I, k.K_II)
    assert Y_I == pytest.approx(p.reference_Y_I_mode_I(), rel=0.04)  # measured: +3.2 %, +0.6 %, -1.9 %
    assert abs(Y_II) < 1e-3 * Y_I


def test_scb_mode_I_falls_with_the_angle_and_with_a_shorter_span():
    """The published trends (Fayed, Eng. Solid Mech. 6 (2018) 175-186, abstract: "at the same crack length,
    mode I SIF decreases with increasing crack angle or decreasing the span length"; Ayatollahi & Aliha 2007).

    The former checks here are gone: the sign change of K_I between 47 and 53 deg was the angle the default
    span S/R = 0.43 was chosen to give, and Y_I = 0.996, Y_II = 0.844 at 30 deg were recorded from crackkit.
    """
    Y30, _ = scb_Y(beta_deg=30.0)                   # measured 0.996
    Y50, _ = scb_Y(beta_deg=50.0)                   # measured -0.010
    Y50_long, _ = scb_Y(beta_deg=50.0, S=25.0)      # S/R = 0.5: measured 0.582
    assert Y30 > Y50 and Y50_long > Y50


def test_scb_is_held_and_mirror_flips_K_II():
    p = SemiCircularBend(beta_deg=30.0)
    sol = solve_problem(p)
    r = reactions(sol, p)
    # supports symmetric about the load line: P/2 each, no horizontal reaction
    assert r["support_left"][1] == pytest.approx(p.P / 2, rel=1e-8)
    assert r["support_right"][1] == pytest.approx(p.P / 2, rel=1e-8)
    k = sol.sifs[0]
    km = solve_problem(SemiCircularBend(beta_deg=30.0, mirror=True)).sifs[0]
    assert km.K_I == pytest.approx(k.K_I, rel=5e-3)
    assert km.K_II == pytest.approx(-k.K_II, rel=5e-3)
    assert SemiCircularBend(mirror=True, beta_deg=30.0).cracks()[0].points[-1][0] < 0


# --- bad parameters ----------------------------------------------------------------------------------


@pytest.mark.parametrize("cls, kw, key", [
    (ThreeHoleBeam, {"notch_x": -1.0}, "notch_x"),
    (ThreeHoleBeam, {"notch_x": 25.0}, "notch_x"),
    (ThreeHoleBeam, {"notch_x": 1.02}, "notch_x"),  # on the left support
    (ThreeHoleBeam, {"notch_x": "four"}, "notch_x"),
    (ThreeHoleBeam, {"notch_depth": 7.5}, "notch_depth"),
    (ThreeHoleBeam, {"notch_depth": 0.0}, "notch_depth"),
    (ThreeHoleBeam, {"notch_x": 6.0, "notch_depth": 2.6}, "notch_depth"),  # into hole1
    (ThreeHoleBeam, {"P": 0.0}, "P"),
    (ThreeHoleBeam, {"h_tip": 1.0}, "h_tip"),
    (ThreeHoleBeam, {"plane": "membrane"}, "plane"),
    (ThreeHoleBeam, {"nu": 0.5}, "nu"),
    (ThreeHoleBeam, {"notch": 4.0}, "notch"),
    (SemiCircularBend, {"R": -1.0}, "R"),
    (SemiCircularBend, {"a": 45.0}, "a"),
    (SemiCircularBend, {"S": 49.0}, "S"),
    (SemiCircularBend, {"S": 2.0}, "S"),
    (SemiCircularBend, {"beta_deg": 95.0}, "beta_deg"),
    (SemiCircularBend, {"beta_deg": 89.0}, "beta_deg"),
    (SemiCircularBend, {"beta_deg": "steep"}, "beta_deg"),
    (SemiCircularBend, {"E": 0.0}, "E"),
    (SemiCircularBend, {"beta": 30.0}, "beta"),
])
def test_bad_parameters_name_the_key(cls, kw, key):
    with pytest.raises(ParameterError) as err:
        cls(**kw)
    assert err.value.key == key
    assert key in str(err.value)


def test_parameters_from_strings():
    p = ThreeHoleBeam(notch_x="5", notch_depth="1.5", mirror="true")
    assert p.notch_x == 5.0 and p.notch_depth == 1.5 and p.mirror is True
    assert SemiCircularBend(beta_deg="50").beta_deg == 50.0


def test_describe_lists_source_and_parameters():
    for cls in (ThreeHoleBeam, SemiCircularBend):
        d = cls().describe()
        assert d["source"] and d["description"]
        assert {"E", "nu", "plane", "h", "h_tip", "P", "mirror"} <= set(d["parameters"])
    assert {"notch_x", "notch_depth"} <= set(ThreeHoleBeam.parameters)
    assert {"R", "a", "S", "beta_deg"} <= set(SemiCircularBend.parameters)


# --- benchmark data and script ----------------------------------------------------------------------


def load_bench():
    spec = importlib.util.spec_from_file_location("bench_paths", BENCH / "bench_paths.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up there
    spec.loader.exec_module(mod)
    return mod


def test_benchmark_data_files_have_sources_and_lie_in_the_specimens():
    bench = load_bench()
    files = sorted((BENCH / "data").glob("*.csv"))
    assert files
    for f in files:
        d = bench.read_path_data(f)
        assert d.meta.get("source") and d.meta.get("how") and d.meta.get("uncertainty"), f.name
        assert d.kind in ("digitised", "outcome", "schematic"), f.name
        assert len(d.xy) >= 2
    # every case's data refers to a real file and its start is the initial crack tip
    for case in bench.CASES:
        problem = bench.make_problem(case)
        tip = problem.cracks()[0].points[-1]
        for name in case.data:
            d = bench.read_path_data(BENCH / "data" / name)
            assert np.allclose(d.xy[0], tip, atol=2e-3 * problem.size), (case.name, name)
            assert d.ends_in in {h.name for h in problem.domain().holes} | {"load"}
    d = bench.read_path_data(BENCH / "data" / "three_hole_beam_B_outcome.csv")
    assert d.ends_in == "hole2"
    cx, cy = HOLES[1]
    assert math.hypot(d.xy[-1][0] - cx, d.xy[-1][1] - cy) == pytest.approx(HOLE_RADIUS, abs=1e-3)


def test_benchmark_script_helpers():
    bench = load_bench()
    assert bench.stop_boundary("the tip reached the boundary 'hole2'") == "hole2"
    assert bench.stop_boundary("maximum number of steps reached (10)") is None
    scb = SemiCircularBend()
    assert bench.ends_in(scb, "the tip reached the boundary 'arc'", (1.0, 49.0)) == "load"
    assert bench.ends_in(scb, "the tip reached the boundary 'arc'", (40.0, 30.0)) == "arc"
    cases = {c.name: c for c in bench.CASES}
    assert set(cases) >= {"three-hole-beam-A", "three-hole-beam-B", "scb-beta50"}
    for label, (x, d) in CONFIGURATIONS.items():
        assert cases[f"three-hole-beam-{label}"].parameters == {"notch_x": x, "notch_depth": d}
