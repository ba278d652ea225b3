"""What a cohesive run records: the crack measures of a row, the VTU fields, the plots and the last files.

Used by :func:`crackkit.analyses.cohesive_growth.run_cohesive` at every converged step and on every stop.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .cohesive_options import CohesiveResult
from ..cohesive.model import CohesiveModel
from ..fem.fields import vertex_displacement
from ..io.run_writer import RunWriter, von_mises
from ..io.writer import path_title, plot_path, save_xy_plot

__all__ = ["crack_measures", "cohesive_fields", "write_fields", "finish_run", "plot_cohesive"]


def crack_measures(model: CohesiveModel, index: int = 0, state: Any = None) -> dict:
    """Damage front, fully damaged (crack) length and cohesive zone length of crack ``index``.

    The front is placed midway between the last fully damaged point and the
    next one (the same for the onset edge of the process zone), so both
    lengths are geometric, independent of the quadrature weights. Returns
    NaN entries when the crack has no interface.
    """
    cc = model.cracks[index]
    path = model.cmesh.cracks[index]
    iv = cc.free_interval()
    L = path.length
    f0, f1 = (iv if iv is not None else (None, None))
    prof = model.damage_profile(index, state)
    out = {"crack_length": float(f1 - f0) if iv is not None else 0.0, "cz_length": 0.0,
           "front_x": math.nan, "front_y": math.nan, "broken_dissipation": 0.0, "broken_length": 0.0}
    if prof is None:
        return out
    s, dmg, broken = prof["s"], prof["damage"], prof["broken"]
    order = np.argsort(s, kind="stable")
    s, dmg, broken = s[order], dmg[order], broken[order]
    w, diss = prof["weights"][order], prof["dissipated"][order]
    out["broken_dissipation"] = float(np.sum((w * diss)[broken]))
    total_broken = 0.0
    total_cz = 0.0
    front_s = None
    sides = []
    if iv is None:
        sides.append(("up", 0.0))
    else:
        sides += [("up", f1), ("down", f0)]
    for side, start in sides:
        sel = s >= start - 1e-12 * max(L, 1.0) if side == "up" else s <= start + 1e-12 * max(L, 1.0)
        ss, bb, dd = s[sel], broken[sel], dmg[sel]
        if side == "down":
            ss, bb, dd = (start - ss)[::-1], bb[::-1], dd[::-1]
            base = 0.0
        else:
            ss = ss - start
            base = 0.0
        if ss.size == 0:
            continue
        fb = _edge(ss, bb)
        fd = _edge(ss, dd > 0.0)
        total_broken += fb - base
        total_cz += max(fd - fb, 0.0)
        if side == "up":
            front_s = start + fb
        elif front_s is None:
            front_s = start - fb
    out["crack_length"] = (float(f1 - f0) if iv is not None else 0.0) + total_broken
    out["broken_length"] = total_broken
    out["cz_length"] = total_cz
    if front_s is not None:
        xy = _point_at(path.points, front_s)
        out["front_x"], out["front_y"] = float(xy[0]), float(xy[1])
    return out


def _edge(s: np.ndarray, flag: np.ndarray) -> float:
    """Extent of the leading run of ``flag`` from ``s = 0``: midway to the first point without it."""
    if not flag.size or not flag[0]:
        return 0.0
    off = np.flatnonzero(~flag)
    if off.size == 0:
        return float(s[-1])
    k = off[0]
    return float(0.5 * (s[k - 1] + s[k]))


def _point_at(points: np.ndarray, s: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(points, axis=0), axis=1)
    cum = np.r_[0.0, np.cumsum(seg)]
    return np.array([np.interp(s, cum, points[:, 0]), np.interp(s, cum, points[:, 1])])


# ---------------------------------------------------------------------------------
def cohesive_fields(model: CohesiveModel, u: np.ndarray) -> tuple:
    """``(points, cells, point_data, cell_data)`` of a cohesive state for :meth:`RunWriter.field_step`.

    Triangles with displacement and stress; the cohesive segments (lines on
    the ``+`` face) with their largest damage and normal opening.
    """
    mesh = model.cmesh.mesh
    disp = vertex_displacement(model.basis, u)
    s = model.stress(u)
    cells = [("triangle", mesh.t.T)]
    ntri = mesh.t.shape[1]
    cd = {"damage": [np.zeros(ntri)], "opening": [np.zeros(ntri)]}
    for _, ci in model.active:
        # '+' face vertices of each segment: interleaved DOFs, scalar node = DOF // 2 (vertices first)
        seg = (ci.dofs_plus[0, :2] // 2).T.astype(np.int64)
        cells.append(("line", seg))
        cd["damage"].append(ci.damage().max(axis=1))
        dn, _ = ci.opening(u)
        cd["opening"].append(dn.max(axis=1))
    pd = {"displacement": disp.T, "stress_xx": s[0], "stress_yy": s[1], "stress_xy": s[2],
          "von_mises": von_mises(s, model.material)}
    return mesh.p.T, cells, pd, cd


def write_fields(writer: RunWriter, step: int, model: CohesiveModel, u: np.ndarray) -> None:
    """A VTU file of the state ``u`` at ``step`` (when the writer writes fields)."""
    if writer.fields:
        points, cells, pd, cd = cohesive_fields(model, u)
        writer.field_step(step, points, cells, point_data=pd, cell_data=cd)


def finish_run(writer: RunWriter, result: CohesiveResult) -> None:
    """path.csv, summary.json and the plots of a cohesive run (on every stop)."""
    if result.paths:
        writer.path(result.paths)
    if result.history:
        writer.plot("cohesive", lambda folder: plot_cohesive(folder, result))
    writer.finish(result.summary())


def plot_cohesive(out: Path, result: CohesiveResult) -> None:
    """``force_displacement.png`` (with the problem's closed form if it has one), ``path.png``, ``energy.png``."""
    import matplotlib  # deferred: import cost

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: import cost

    d, F = result.column("displacement"), result.column("force")
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(d, F, "o-", ms=2.5, lw=1.2, label="crackkit (cohesive)")
    ref = result.reference or {}
    if "stiffness" in ref and "peak_force" in ref:
        dd = np.linspace(0, max(d.max(), 1e-300), 200)
        ax.plot(dd, ref["stiffness"] * dd, "k:", lw=1, label="corrected beam theory, initial")
        if result.reference_curve is not None:
            dp = np.linspace(ref.get("peak_opening", dd[1]), max(d.max(), ref.get("peak_opening", 0)), 100)
            ax.plot(dp, np.asarray(result.reference_curve(dp)), "k--", lw=1, label="beam theory, propagation")
    save_xy_plot(fig, ax, out / "force_displacement.png", "displacement", "force",
                 f"{result.problem}: force vs displacement")

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for key, lab in (("W_ext", "W_ext"), ("U_S", "U_S"), ("U_G", "U_G"), ("U_coh", "U_coh")):
        ax.plot(d, result.column(key), label=lab)
    save_xy_plot(fig, ax, out / "energy.png", "displacement", "energy")

    if result.model is not None:
        plot_path(out / "path.png", result.model.cmesh.mesh, result.paths,
                  path_title(result.problem, "cohesive path", result.options.criterion if result.grows else None))
