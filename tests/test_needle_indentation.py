"""The needle plug-in's contact setup: the indentation stage (before the crack grows) of a small block.

References: the energy balance W_ext = U_S + U_f + U_coh + U_G (a conservation law), the mirror symmetry of
the symmetric tip (c = 0: no lateral force on the needle), and the statics of an asymmetric bevel: the gel
pushes on the leading segment's bevel face along its inward normal, so the lateral force on the needle
points away from that face (+x when the left segment leads), and the mirror image reverses it.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "plugins" / "needle" / "src"))

from crackkit_needle.geometry import GelBlock, NeedleGeometry  # noqa: E402
from crackkit_needle.setup import NeedleSetup  # noqa: E402


def _indent(c: float, leading: str = "left"):
    from crackkit.contact.solver import ContactModel, solve

    s = NeedleSetup(needle=NeedleGeometry(c=c, length=30.0 + c, leading=leading), block=GelBlock(18.0, 16.0),
                    depth=0.3, steps=6, h_gel=4.0, h_crack=0.8, h_needle=1.5, h_needle_tip=0.4, entry="conforming",
                    smoothing="none")  # the figures below were measured on the faceted tip
    setup = s.contact_setup()
    model = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    res = solve(model, t_end=1.0, steps=setup.steps, dt_min=1.0 / setup.steps / 512)
    return s, res


@pytest.fixture(scope="module")
def runs():
    return {"sym": _indent(0.0), "left": _indent(8.0, "left"), "right": _indent(8.0, "right")}


def test_indentation_reaches_the_depth_with_the_energy_balance(runs):
    for key, (s, res) in runs.items():
        assert res.converged and res.steps[-1].t == pytest.approx(1.0), key
        err = np.array([r.energy_error for r in res.steps])
        t = np.array([r.t for r in res.steps])
        # once the notch flanks have engaged (measured 0.14-0.21 %); the first steps (contact pressure rising
        # from zero inside a step, W_ext still tiny) were measured at up to 1.6 % and falling
        assert np.all(err[t >= 0.25] < 5e-3), (key, err.max())
        assert np.all(err < 0.04), (key, err.max())   # measured 1.6 % (c = 8 mm left, first step)
        last = res.steps[-1]
        assert last.W_ext > 0 and last.U_f > 0                  # friction dissipates while the tip slides in
        F = np.array([-r.pairs["gel-needle"]["fy"] for r in res.steps])
        assert np.all(np.diff(F) > 0)                            # the push grows with the depth


def test_symmetric_tip_has_no_lateral_force(runs):
    _, res = runs["sym"]
    f = res.steps[-1].pairs["gel-needle"]
    assert abs(f["fx"]) < 1e-4 * abs(f["fy"])                   # mesh asymmetry only (measured 2.6e-5)


def test_bevelled_tip_is_pushed_away_from_its_bevel_and_the_mirror_reverses_it(runs):
    fl = runs["left"][1].steps[-1].pairs["gel-needle"]
    fr = runs["right"][1].steps[-1].pairs["gel-needle"]
    assert fl["fx"] > 2e-3 * abs(fl["fy"])                      # the left segment leads: pushed to +x
    assert fr["fx"] < -2e-3 * abs(fr["fy"])
    # mirror image, re-meshed: the lateral force is ~1 % of the push, so the remeshing noise shows
    assert fr["fx"] == pytest.approx(-fl["fx"], rel=0.3)   # measured -18.6 % (fx 0.93 / 0.76 % of the push)
    assert fr["fy"] == pytest.approx(fl["fy"], rel=5e-3)   # measured 0.17 %
