"""Volumetric locking: the mixed P2-P1 formulation against beam theory and Cook's membrane.

Reference values:

* Timoshenko beam, plane strain, per unit thickness:
  ``delta = P L^3 / (3 E' I) + P L / (kappa_s G A)``, ``E' = E / (1 - nu^2)``,
  ``G = E / (2 (1 + nu))``, ``I = h^3 / 12``, ``A = h``, ``kappa_s = 5/6``.
  The 2D solution with a fully clamped end is slightly stiffer (about 1.6 %
  at L/h = 10, nu = 0.4999, from the root constraint), so 2 % is the band.
* Cook's membrane, linear, plane strain, E = 240.565, nu = 0.4999, total
  shear F = 100 on the right edge: top-right corner u_y = 8.00 (B-bar Q4 on
  30 x 30, OpenGeoSys benchmark Mechanics/CooksMembrane after Elguedj et al.,
  CMAME 197 (2008) 2732); finite strain, isochoric neo-Hookean with
  E = 240.565, nu = 0.499: u_y = 6.89 (F-bar Q4 30 x 30, OpenGeoSys
  LargeDeformation/CooksMembrane; de Souza Neto et al., IJSS 33 (1996) 3277).
"""
from __future__ import annotations

import pytest

from crackkit.continuum import cantilever, cook_membrane
from crackkit.materials import LinearElastic, NeoHookeanIncompressible

E, L, H, P = 1000.0, 10.0, 1.0, 0.01


def timoshenko(nu: float) -> float:
    Ep = E / (1 - nu**2)
    G = E / (2 * (1 + nu))
    return P * L**3 / (3 * Ep * H**3 / 12) + P * L / (5 / 6 * G * H)


def test_mixed_cantilever_does_not_lock():
    nu = 0.4999
    ref = timoshenko(nu)
    # 20 x 2 cells, coarse enough for the P2 displacement formulation to lock: measured -2.84 % (u-p, of
    # which ~1.6 % is the clamp) and -5.62 % (displacement only), so the pair fails without u-p
    coarse = cantilever(L, H, E, nu, P, ny=2)
    assert coarse["formulation"] == "mixed"  # auto: nu > 0.45
    assert coarse["tip_deflection"] == pytest.approx(ref, rel=0.04)
    locked = cantilever(L, H, E, nu, P, ny=2, formulation="displacement")
    assert locked["formulation"] == "displacement"
    assert locked["tip_deflection"] < 0.95 * ref
    r = cantilever(L, H, E, nu, P, ny=8)  # 80 x 8 cells: measured -1.70 % (the clamp: about -1.6 %)
    assert r["tip_deflection"] == pytest.approx(ref, rel=0.02)
    fine = cantilever(L, H, E, nu, P, formulation="mixed", ny=16)
    assert r["tip_deflection"] == pytest.approx(fine["tip_deflection"], rel=3e-3)   # measured 9e-4
    assert fine["tip_deflection"] == pytest.approx(ref, rel=0.02)                  # measured -1.61 %
    assert fine["dofs"] > r["dofs"]


def test_linear_triangles_lock():
    nu = 0.4999
    ref = timoshenko(nu)
    p1 = cantilever(L, H, E, nu, P, element="P1", formulation="displacement", ny=8)
    assert p1["formulation"] == "displacement"
    assert p1["tip_deflection"] < 0.1 * ref  # locked: far below
    # the same P1 mesh is fine when the material is compressible
    ok = cantilever(L, H, E, 0.3, P, element="P1", formulation="displacement", ny=8)
    assert ok["tip_deflection"] == pytest.approx(timoshenko(0.3), rel=0.08)


def test_auto_choice_is_reported():
    assert cantilever(L, H, E, 0.3, P)["formulation"] == "displacement"
    assert cantilever(L, H, E, 0.475, P)["formulation"] == "mixed"
    assert cantilever(L, H, E, 0.475, P, formulation="displacement")["formulation"] == "displacement"
    # P1 never goes mixed automatically (P1-P1 is not inf-sup stable)
    assert cantilever(L, H, E, 0.475, P, element="P1")["formulation"] == "displacement"


def test_mixed_agrees_with_displacement_when_compressible():
    a = cantilever(L, H, E, 0.3, P, formulation="mixed")
    b = cantilever(L, H, E, 0.3, P, formulation="displacement")
    assert a["tip_deflection"] == pytest.approx(b["tip_deflection"], rel=2e-3)


def test_finite_strain_mixed_does_not_lock():
    nu, load = 0.4999, 1.0  # tip deflection ~ 0.28 L
    mat = NeoHookeanIncompressible(E=E, nu=nu)
    coarse = cantilever(L, H, E, nu, load, large_deformation=True, material=mat, ny=2)
    fine = cantilever(L, H, E, nu, load, large_deformation=True, material=mat, ny=4)
    p1 = cantilever(L, H, E, nu, load, large_deformation=True, material=mat, element="P1", ny=4)
    assert coarse["formulation"] == fine["formulation"] == "mixed"
    assert coarse["tip_deflection"] == pytest.approx(fine["tip_deflection"], rel=0.02)
    assert p1["tip_deflection"] < 0.2 * fine["tip_deflection"]
    lin = cantilever(L, H, E, nu, load, material=mat, ny=4)
    assert 0.8 * lin["tip_deflection"] < fine["tip_deflection"] < lin["tip_deflection"]


def test_cook_membrane_linear_nearly_incompressible():
    r = cook_membrane(16, LinearElastic(E=240.565, nu=0.4999))
    assert r["formulation"] == "mixed"
    assert r["tip_displacement"] == pytest.approx(8.00, rel=3e-3)   # measured -0.07 % (displacement only: -2.6 %)


def test_cook_membrane_displacement_only_locks_and_u_p_does_not():
    """8 x 8 cells against the reference 8.00: measured -1.4 % (u-p) and -7.8 % (P2 displacement only)."""
    mixed = cook_membrane(8, LinearElastic(E=240.565, nu=0.4999))
    locked = cook_membrane(8, LinearElastic(E=240.565, nu=0.4999), formulation="displacement")
    assert mixed["formulation"] == "mixed" and locked["formulation"] == "displacement"
    assert mixed["tip_displacement"] == pytest.approx(8.00, rel=0.04)
    assert locked["tip_displacement"] < 0.95 * 8.00


def test_cook_membrane_finite_strain():
    r = cook_membrane(8, NeoHookeanIncompressible(E=240.565, nu=0.499), large_deformation=True)
    assert r["formulation"] == "mixed"
    assert r["tip_displacement"] == pytest.approx(6.89, rel=0.02)
