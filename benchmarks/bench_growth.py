"""Crack growth: per-step cost split and path convergence as ``da`` shrinks.

1. Per-step time of an inclined centre crack growing at both tips, split into
   mesh (gmsh + opening the crack), assembly, solve and SIF, with the share of
   remeshing.
2. The same problem with ``da``, ``da/2``, ``da/4`` (predictor-corrector on and
   off): the largest distance between successive paths, relative to the
   specimen size.

Usage::

    python benchmarks/bench_growth.py [--quick]

Writes ``benchmarks/results/growth.json`` and ``benchmarks/results/growth_convergence.png``.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from crackkit.app.api import run

HERE = Path(__file__).parent


def path_distance(p: np.ndarray, q: np.ndarray) -> float:
    """Largest distance from the vertices of ``p`` to the polyline ``q`` (over the common x range)."""
    lim = min(np.abs(p[:, 0]).max(), np.abs(q[:, 0]).max())
    p = p[np.abs(p[:, 0]) <= lim]
    a, b = q[:-1], q[1:]
    d = b - a
    out = 0.0
    for x in p:
        t = np.clip(np.einsum("ij,ij->i", x - a, d) / np.einsum("ij,ij->i", d, d), 0, 1)
        out = max(out, float(np.linalg.norm(x - (a + t[:, None] * d), axis=1).min()))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    params = dict(W=4, H=4, a=0.2, beta_deg=45, h=0.25, h_tip=0.005)
    size = math.hypot(4, 4)
    out: dict = {"problem": "center-crack", "parameters": params}

    # 1. per-step split
    res = run("center-crack", parameters=params, criterion="mts", da=0.04, steps=6 if args.quick else 15,
              corrector=False, fields=False)
    steps = sorted({r["step"] for r in res.history})
    split = {k: [next(r[f"t_{k}"] for r in res.history if r["step"] == s) for s in steps]
             for k in ("mesh", "assembly", "solve", "sif")}
    totals = {k: float(np.sum(v)) for k, v in split.items()}
    all_t = sum(totals.values())
    out["per_step"] = {"steps": len(steps), "dofs_last": res.dofs, "seconds": totals,
                       "share": {k: v / all_t for k, v in totals.items()}}
    print("per-step time split (whole run):", {k: f"{100 * v:.1f}%" for k, v in out["per_step"]["share"].items()},
          f"{all_t / len(steps):.3f} s/step, {res.dofs} DOFs")

    # 2. convergence in da
    das = [0.08, 0.04, 0.02] if not args.quick else [0.08, 0.04]
    conv = {}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for corr in (False, True):
        paths = []
        for da in das:
            r = run("center-crack", parameters=params, criterion="mts", da=da, steps=200, max_length=1.0,
                    corrector=corr, fields=False)
            paths.append(r.paths[0].points)
            ax.plot(r.paths[0].points[:, 0], r.paths[0].points[:, 1], ".-" if corr else "--",
                    label=f"da={da} {'corrector' if corr else 'plain'}", ms=2)
        devs = [path_distance(paths[i], paths[i + 1]) / size for i in range(len(das) - 1)]
        conv["corrector" if corr else "plain"] = {"da": das, "relative_change_on_halving": devs}
        print(("corrector" if corr else "plain    "), "path change on halving da (/size):",
              ", ".join(f"{d:.2e}" for d in devs))
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    ax.set_title("inclined centre crack (45 deg), MTS: paths for shrinking da")
    (HERE / "results").mkdir(exist_ok=True)
    fig.savefig(HERE / "results" / "growth_convergence.png", dpi=150, bbox_inches="tight")
    out["convergence"] = conv
    (HERE / "results" / "growth.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
