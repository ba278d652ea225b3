"""Cohesive DCB: convergence of the peak load and the propagation curve with the cohesive element size.

The default ``dcb`` problem (isotropic arms h = 1 mm, E = 100 GPa, nu = 0.3,
plane strain, a0 = 25 mm, L = 40 mm, bilinear law G_c = 0.3 N/mm,
sigma_max = 40 MPa, K0 = 10 E / h) is loaded to an opening of 3.8 mm with
the cohesive element size ``h_c = l_cz / n_cz`` (the bulk elements are
``max(h / 4, h_c)``), ``l_cz`` the estimated
cohesive zone length ``l_ch^(1/4) h^(3/4)`` (2.13 mm; the measured damaged
zone is about 1.4 mm), for several ``n_cz``. Against the independent
references of ``DCB`` (corrected beam theory, Williams 1989):

* the peak load vs LEFM with the corrected crack length ``a0 + chi h``
  (the cohesive peak is below it by the process zone, about 3.6% here:
  that part does not vanish with the mesh, it is the physics of a finite
  zone, ~0.47 l_cz / (a0 + chi h));
* the largest error of the force during propagation (openings beyond
  1.15 times the peak's) vs ``P = sqrt(2/3) (b G_c)^(3/4) (E' I)^(1/4) / sqrt(Delta)``;
* the initial stiffness vs ``1 / C(a0)``;
* the energy balance, the time, and how often the automatic viscous
  stabilisation had to carry the solution over a local limit point (coarse
  cohesive elements release their energy in bursts: the force oscillates
  and the equilibrium path snaps back) with the share of the viscous
  dissipation in the external work.

Usage::

    python benchmarks/bench_cohesive.py [--quick] [--full]

Prints a table, writes ``benchmarks/results/cohesive.json`` and
``benchmarks/results/cohesive_convergence.png`` (peak and propagation
errors vs elements per cohesive zone, and the force-opening curves).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent


def run_one(n_cz: float) -> dict:
    from crackkit.analyses.cohesive_growth import run_cohesive
    from crackkit.problems.dcb import DCB

    probe = DCB()
    # the cohesive element size is set directly: the bulk elements follow it where it is coarser than h / 4
    p = DCB(h_cohesive=probe.cohesive_zone_length() / n_cz, opening=3.8)
    t0 = time.perf_counter()
    # stabilization on (off by default) to show what it does on meshes that meet limit points
    res = run_cohesive(p, out=None, stabilization=0.1)
    wall = time.perf_counter() - t0
    F, d = res.column("force"), res.column("displacement")
    k = int(np.argmax(F))
    post = d > 1.15 * d[k]
    post_err = F[post] / p.propagation_force(d[post]) - 1.0 if post.any() else np.zeros(0)
    last = res.history[-1]
    cz = res.column("cz_length")
    return {
        "n_cz": n_cz, "h_cohesive": p.cohesive_element_size(), "l_cz_estimate": p.cohesive_zone_length(),
        "elements_in_measured_zone": float(np.nanmax(cz) / p.cohesive_element_size()),
        "dofs": res.dofs, "increments": res.increments, "cutbacks": res.cutbacks,
        "jumps": int(last.get("jumps", 0)), "stop_reason": res.stop_reason,
        "stabilizations": int(last.get("stabilizations", 0)),
        "viscous_fraction": float(last["U_visc"] / last["W_ext"]),
        "completed": res.stop_reason == "final load reached", "wall_time": wall,
        "peak_force": float(F[k]), "peak_reference": p.peak_force(), "peak_error": float(F[k] / p.peak_force() - 1),
        "stiffness_error": float(F[1] / d[1] * p.compliance() - 1),
        "post_peak_points": int(post.sum()),
        "post_peak_max_error": float(np.max(np.abs(post_err))) if post_err.size else None,
        # W_ext + remesh = U_S + U_G + U_coh + U_visc + U_jump (the energy released by jumps over limit points)
        "energy_error_max": float(np.nanmax(np.abs(res.column("energy_error")[1:]))),
        "jump_fraction": float(last["U_jump"] / last["W_ext"]),
        "final_crack_length": res.history[-1]["crack_length"],
        "curve": {"displacement": d.tolist(), "force": F.tolist()},
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="three meshes only (n_cz = 3, 5, 10)")
    ap.add_argument("--full", action="store_true", help="add n_cz = 28 (about 90k DOFs)")
    args = ap.parse_args()
    ns = [3.0, 5.0, 10.0] if args.quick else [2.0, 3.0, 5.0, 7.0, 10.0, 14.0, 20.0]
    if args.full:
        ns.append(28.0)
    rows = []
    print(f"{'n_cz':>5} {'h_c':>7} {'in zone':>7} {'dofs':>6} {'peak err':>9} {'post err':>9} "
          f"{'k err':>8} {'energy':>8} {'time':>6} {'stb':>3} {'U_visc/W':>8}  stop")
    for n in ns:
        r = run_one(n)
        rows.append(r)
        pe = "   -" if r["post_peak_max_error"] is None else f"{r['post_peak_max_error']:9.4%}"
        print(f"{n:5.1f} {r['h_cohesive']:7.4f} {r['elements_in_measured_zone']:7.1f} {r['dofs']:6d} "
              f"{r['peak_error']:+9.3%} {pe} {r['stiffness_error']:+8.3%} {r['energy_error_max']:8.1e} "
              f"{r['wall_time']:6.1f} {r['stabilizations']:3d} {r['viscous_fraction']:8.1e}  {r['stop_reason'][:50]}")
    out = HERE / "results"
    out.mkdir(exist_ok=True)
    (out / "cohesive.json").write_text(json.dumps(
        {"problem": "dcb (defaults)", "reference": "corrected beam theory (Williams 1989)",
         "rows": rows}, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from crackkit.problems.dcb import DCB

    p = DCB()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.2))
    n = np.array([r["elements_in_measured_zone"] for r in rows])
    axs[0].plot(n, [100 * r["peak_error"] for r in rows], "o-", label="peak vs LEFM (a0 + chi h)")
    axs[0].plot(n, [100 * (r["post_peak_max_error"] or np.nan) for r in rows], "s-",
                label="max propagation error vs beam theory")
    axs[0].plot(n, [100 * r["stiffness_error"] for r in rows], "^-", label="initial stiffness vs corrected beam theory")
    axs[0].axhline(0, color="k", lw=0.5)
    axs[0].set_xlabel("cohesive elements in the measured process zone")
    axs[0].set_ylabel("error (%)")
    axs[0].legend(fontsize=8)
    axs[0].set_title("DCB: convergence with the cohesive element size")
    for r in rows:
        axs[1].plot(r["curve"]["displacement"], r["curve"]["force"], lw=1, label=f"n_cz = {r['n_cz']:g}")
    dd = np.linspace(1e-3, p.opening, 200)
    axs[1].plot(dd, dd / p.compliance(), "k:", lw=1, label="corrected beam theory")
    dp = np.linspace(p.peak_force() * p.compliance(), p.opening, 100)
    axs[1].plot(dp, p.propagation_force(dp), "k--", lw=1, label="beam theory, propagation")
    axs[1].set_ylim(0, 1.15 * p.peak_force())
    axs[1].set_xlabel("opening (mm)")
    axs[1].set_ylabel("force (N per mm of width)")
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "cohesive_convergence.png", dpi=150)
    print(f"wrote {out / 'cohesive.json'} and {out / 'cohesive_convergence.png'}")


if __name__ == "__main__":
    main()
