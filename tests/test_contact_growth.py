"""Cohesive growth by insertion in a body in frictional contact (``crackkit.analyses.contact_growth``).

References, each independent of the code under test:

* energy conservation: ``W_ext`` (work of the wedge, trapezoidal in time) against
  ``U_S + U_coh + U_G + U_f`` plus the energy change booked at each transfer;
* mirror symmetry: with the symmetric wedge the criterion must pick the
  symmetry line (kink 0, K_II = 0) at every insertion;
* the sign of mode II under a tilted wedge (statics of the part above the tip,
  see :mod:`crackkit.problems.wedge_growth`): tilt towards ``+x`` -> ``K_II < 0``
  -> kink ``theta > 0``, and the mirror image of the load mirrors the kink;
* Griffith: in steady growth ``dU_G = G_c dL_broken``.

K at the cohesive tip from the Williams fit (``sif_method="fit"``, the default:
criteria with ``source="k"``). Meshes: P1, ~1.9-2.6k dofs; a growth run with the fit
takes ~5 s (3 insertions; the zigzag path of the field criteria took ~30 s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from crackkit.analyses.base import get_analysis
from crackkit.analyses.contact_growth import body_tip_state as tip_state, grow_contact
from crackkit.fracture.criteria import kink, make_criteria
from crackkit.errors import ParameterError
from crackkit.problems.wedge_growth import WedgeGrowth
from crackkit.registry import UnknownNameError

H_C = 0.025  # default h_cohesive of the wedge problems


@pytest.fixture(scope="module")
def symmetric_run(tmp_path_factory):
    """Symmetric wedge, MTS (and MSED) on K from the Williams fit, three insertions."""
    out = tmp_path_factory.mktemp("wedge_growth")
    pb = WedgeGrowth()
    res = grow_contact(pb, insertions=3, criterion="mts", criteria=("msed",), r_c=2 * H_C, out=out)
    return pb, res, out


def test_energy_balance_every_step_through_insertions(symmetric_run):
    pb, res, out = symmetric_run
    assert res.insertions >= 1
    W = res.column("W_ext")
    for r in res.history[1:]:
        gap = r["W_ext"] + r["remesh_energy"] - r["U_S"] - r["U_coh"] - r["U_G"] - r["U_f"] - r["U_jump"]
        assert abs(gap) <= 0.01 * r["W_ext"]          # measured at most 7e-4 (steps after the first insertion)
    assert np.all(np.diff(W) >= -1e-12 * W.max())     # the wedge only pushes
    assert res.history[-1]["U_f"] > 0 and res.history[-1]["U_G"] > 0
    for name in ("history.csv", "summary.json", "path.csv", "path.png", "force_penetration.png"):
        assert (out / name).exists()


def test_first_kink_on_the_symmetry_line(symmetric_run):
    pb, res, out = symmetric_run
    k0 = res.kinks[0]
    assert abs(k0["theta_deg"]) < 0.5                 # measured +0.13 deg (MTS on the fit's K)
    assert abs(k0["x"]) < 1e-9
    assert (k0["fit_r_in"], k0["fit_r_out"]) == pytest.approx((0.1, 0.36))   # r_out capped at 0.9 x mouth distance
    assert k0["fit_r_out"] < k0["fit_d_contact"]      # the ring stays clear of the loaded faces


def test_path_stays_on_the_symmetry_line(symmetric_run):
    pb, res, out = symmetric_run
    assert res.insertions >= 3
    # measured (3 insertions): +0.13, -0.37, +0.41 deg; |K_II / K_I| <= 3.6e-3; |x| <= 1.1e-4 = 0.004 h_c
    assert max(abs(k["theta_deg"]) for k in res.kinks) < 2.0
    assert max(abs(k["fit_K_II"] / k["fit_K_I"]) for k in res.kinks) < 0.01
    assert max(abs(p[0]) for c in res.paths for p in c.points) < 0.02 * H_C


def _onset(tilt: float):
    """The first insertion (at the first onset of the leading cohesive point): its kink record, and the
    MTS kink on the FE stress (r_c = 2 h_c) at the same state."""
    pb = WedgeGrowth(tilt_deg=tilt)
    res = grow_contact(pb, insertions=0, plots=False)
    assert res.stop_reason.startswith("maximum number of insertions")
    body = res.model.mb.bodies[0]
    tip = tip_state(body, res.x, pb.growing_cracks()[0].path, -1)
    c = make_criteria(["mts"], {}, r_c=2 * H_C, source="fields")["mts"]
    res1 = grow_contact(pb, insertions=1, criterion="mts", plots=False)
    return pb, res, res1.kinks[0], math.degrees(kink(c, tip))


def test_tilted_wedge_kinks_to_the_side_it_moves_to():
    pb, res, k, th_f = _onset(5.0)
    f = res.extra
    assert f["H_right"] > f["H_left"]                 # the asymmetry of the load
    th = k["theta_deg"]
    assert k["fit_K_II"] < 0.0 and th > 0.0           # K_II < 0 -> towards +x; measured +2.93 deg (fields +2.27)
    assert th_f > 0.0
    pbm, resm, km, thm_f = _onset(-5.0)
    assert resm.extra["H_left"] > resm.extra["H_right"]
    thm = km["theta_deg"]
    assert km["fit_K_II"] > 0.0 and thm < 0.0         # measured -2.68 deg (fields -2.51)
    assert thm_f < 0.0
    # mirror image (the mesh is not mirrored): measured |th + thm| = 0.25 deg (+2.93 against -2.68)
    assert thm == pytest.approx(-th, abs=0.75)


def test_registered_and_parameters():
    assert get_analysis("contact-growth") is not None
    with pytest.raises(ParameterError, match="tilt_deg"):
        WedgeGrowth(tilt_deg=15.0)
    with pytest.raises(UnknownNameError, match="nonsense"):
        grow_contact(WedgeGrowth(), criterion="nonsense")
    with pytest.raises(ParameterError, match="sif_method"):
        grow_contact(WedgeGrowth(), sif_method="nonsense")
