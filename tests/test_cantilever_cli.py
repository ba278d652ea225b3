"""``crackkit run cantilever``: the static analysis against beam theory and the elastica.

References, written out here independently of the problem class:

* Timoshenko beam, per unit thickness: ``delta = P L^3 / (3 E' I) + P L / (kappa_s G A)``,
  ``E' = E / (1 - nu^2)`` (plane strain), ``G = E / (2 (1 + nu))``, ``I = h^3/12``,
  ``A = h``, ``kappa_s = 5/6``. The 2D body with a fully clamped root is about
  1.6 % stiffer at L/h = 10, nu = 0.4999, hence the 2 % band.
* Large deflection under a dead transverse end load: the inextensible
  elastica ``theta'' = -alpha cos(theta)``, ``theta(0) = 0``, ``theta'(L) = 0``,
  ``alpha = P L^2 / (E' I)`` (Bisshopp & Drucker, Q. Appl. Math. 3 (1945) 272:
  ``delta_v / L = 0.3017``, ``delta_h / L = 0.0564`` at ``alpha = 1``), integrated here.
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import crackkit
import crackkit.plugin.manager as plugins
from crackkit.app.cli import main
from crackkit.problems.cantilever import Cantilever

E, L, H, P = 1000.0, 10.0, 1.0, 0.01


class _Register:
    @staticmethod
    @crackkit.hookimpl
    def crackkit_register_problems(registry):
        registry.add(Cantilever)


@pytest.fixture(autouse=True)
def cantilever_registered(monkeypatch):
    """Register the problem for these tests unless the built-in plug-in already does."""
    if "cantilever" not in plugins.components().problems:
        comps = plugins.collect(plugins.make_plugin_manager(autoload=False, extra=[_Register]))
        monkeypatch.setattr(plugins, "_cache", comps)


def timoshenko(nu: float, load: float = P) -> float:
    Ep = E / (1 - nu**2)
    G = E / (2 * (1 + nu))
    return load * L**3 / (3 * Ep * H**3 / 12) + load * L / (5 / 6 * G * H)


def elastica(alpha: float) -> tuple[float, float]:
    """Tip (vertical deflection, horizontal shortening) / L of the inextensible elastica."""
    def end(k0):
        r = solve_ivp(lambda s, y: [y[1], -alpha * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])],
                      (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-11, atol=1e-12)
        return r.y[:, -1]

    k0 = brentq(lambda k: end(k)[1], 0.0, alpha * (1 + 1e-9))
    y = end(k0)
    return float(y[3]), float(1.0 - y[2])


def run(capsys, tmp_path, *sets, extra=()):
    argv = ["run", "cantilever", "--json", "--quiet", "--out", str(tmp_path / "out"), *extra]
    for s in sets:
        argv += ["--set", s]
    rc = main(argv)
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    return json.loads(cap.out)


def test_nearly_incompressible_cantilever_is_mixed_and_matches_beam_theory(capsys, tmp_path):
    nu = 0.4999
    s = run(capsys, tmp_path, f"nu={nu}")
    ref = timoshenko(nu)
    assert s["formulation"] == "mixed"  # auto: nu > 0.45
    assert s["tip_deflection"] == pytest.approx(ref, rel=0.02)
    assert s["beam_theory"] == pytest.approx(ref, rel=1e-12)
    assert s["dofs"] == s["displacement_dofs"] + s["pressure_dofs"] and s["pressure_dofs"] > 0
    # files: summary.json (the same summary) and the field
    out = tmp_path / "out"
    saved = json.loads((out / "summary.json").read_text())
    assert saved["tip_deflection"] == s["tip_deflection"] and saved["formulation"] == "mixed"
    import meshio

    m = meshio.read(out / "field.vtu")
    tip = np.nonzero(np.hypot(m.points[:, 0] - L, m.points[:, 1]) < 1e-9)[0]
    assert tip.size == 1
    assert m.point_data["displacement"][tip[0], 1] == pytest.approx(s["tip_deflection"], rel=1e-12)
    assert "pressure" in m.point_data and "stress_xx" in m.cell_data
    # bending stress at the root: sxx ~ -+ M y / I, M = P L (beam theory, away from the corners)
    cells = m.cells_dict["triangle"]
    c = m.points[cells].mean(axis=1)
    sxx = m.cell_data["stress_xx"][0]
    near = (np.abs(c[:, 0] - L / 2) < 0.15) & (np.abs(c[:, 1] - 0.45) < 0.05)
    assert np.mean(sxx[near]) == pytest.approx(-P * (L / 2) * 0.45 / (H**3 / 12), rel=0.05)


def test_linear_triangles_lock_and_p2_displacement_is_reported(capsys, tmp_path):
    nu = 0.4999
    ref = timoshenko(nu)
    p1 = run(capsys, tmp_path, f"nu={nu}", "formulation=displacement", "element=P1", extra=["--no-fields"])
    assert p1["formulation"] == "displacement" and p1["element"] == "P1"
    assert p1["tip_deflection"] < 0.2 * ref  # locked
    p2 = run(capsys, tmp_path, f"nu={nu}", "formulation=displacement", extra=["--no-fields", "--overwrite"])
    assert p2["formulation"] == "displacement" and p2["dofs"] == p1["dofs"]
    assert p2["tip_deflection"] == pytest.approx(ref, rel=0.03)
    assert p2["files"] == ["summary.json"]


def test_compressible_default_is_displacement_and_within_one_percent(capsys, tmp_path):
    s = run(capsys, tmp_path)
    assert s["formulation"] == "displacement" and s["material"] == "linear-elastic"
    assert s["tip_deflection"] == pytest.approx(timoshenko(0.3), rel=0.01)


def test_large_deflection_against_the_elastica(capsys, tmp_path):
    nu = 0.4999
    Ep = E / (1 - nu**2)
    load = 1.0 * Ep * H**3 / 12 / L**2  # alpha = P L^2 / (E' I) = 1
    s = run(capsys, tmp_path, f"nu={nu}", "material=neo-hookean-incompressible", "large_deformation=true",
            f"load={load!r}", "ny=4", extra=["--no-fields", "--steps", "4"])
    dv, dh = elastica(1.0)
    assert s["formulation"] == "mixed" and s["large_deformation"] is True
    assert s["solved_material"] == "neo-hookean-incompressible"
    assert s["load_factors"][:2] == [0.0, 0.25]  # --steps sets the load increments
    ux, uy = s["tip_displacement"]
    assert uy / L == pytest.approx(dv, rel=0.01)
    assert -ux / L == pytest.approx(dh, rel=0.03)
    assert s["tip_deflection"] < 0.93 * s["beam_theory"]  # the linear answer is 10 % off at alpha = 1


def test_config_file_selects_a_hyperelastic_material(capsys, tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('problem = "cantilever"\n[parameters]\nmaterial = "neo-hookean"\nmu = 300.0\n'
                   'K = 3000.0\nny = 4\n')
    s = run(capsys, tmp_path, extra=["--config", str(cfg), "--no-fields"])
    mu, K = 300.0, 3000.0
    Eeq, nueq = 9 * K * mu / (3 * K + mu), (3 * K - 2 * mu) / (2 * (3 * K + mu))
    assert s["parameters"]["mu"] == mu and s["parameters"]["E"] == pytest.approx(Eeq)
    assert s["material"] == "neo-hookean" and s["solved_material"] == "linear-elastic"  # linearised
    Ep, G = Eeq / (1 - nueq**2), mu
    ref = P * L**3 / (3 * Ep * H**3 / 12) + P * L / (5 / 6 * G * H)
    assert s["beam_theory"] == pytest.approx(ref, rel=1e-12)
    assert s["tip_deflection"] == pytest.approx(ref, rel=0.02)


@pytest.mark.parametrize("sets,needle", [
    (["nu=0.5"], "nu=0.5"),
    (["material=rubber"], "material=rubber"),
    (["material=neo-hookean", "mu=-1"], "mu=-1"),
    (["formulation=mixed", "element=P1"], "element=P1"),
    (["ny=0"], "ny=0"),
    (["depth=2"], "depth"),
])
def test_bad_values_fail_in_one_line_with_status_2(capsys, tmp_path, sets, needle):
    argv = ["run", "cantilever", "--quiet", "--out", str(tmp_path / "never")]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and needle in err
    assert not (tmp_path / "never").exists()
