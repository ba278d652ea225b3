"""Files of a run: history.csv, path.csv, summary.json, VTU field series and PNG plots.

Rows are appended and flushed as each step ends, so a run that fails part-way
keeps what it had written; ``summary.json`` then says where it stopped.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from ..fem.fields import nodal_stress, vertex_displacement
from .jsonio import jsonable


class RunWriter:
    """Writes a growth run's files into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created).
    fields : bool
        Write the displacement and stress fields of every step (VTU series).
    plots : bool
        Write PNG plots at the end.
    """

    def __init__(self, out, fields: bool = True, plots: bool = True):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.fields = fields
        self.plots = plots
        self._csv = None
        self._writer = None
        self._columns: list[str] | None = None
        self._series: list[dict] = []
        self.last = None

    # -- per step -------------------------------------------------------------
    def step(self, step: int, rows: list[dict], sol, cracks) -> None:
        if self._writer is None:
            self._columns = list(rows[0].keys())
            self._csv = open(self.out / "history.csv", "w", newline="")
            self._writer = csv.DictWriter(self._csv, fieldnames=self._columns, extrasaction="ignore")
            self._writer.writeheader()
        for r in rows:
            self._writer.writerow({k: _fmt(r.get(k)) for k in self._columns})
        self._csv.flush()
        write_path(self.out / "path.csv", cracks)
        if self.fields:
            self._write_fields(step, sol)
        self.last = (sol, cracks)

    def _write_fields(self, step: int, sol) -> None:
        import meshio

        folder = self.out / "fields"
        folder.mkdir(exist_ok=True)
        mesh = sol.cmesh.mesh
        u = vertex_displacement(sol.basis, sol.u)
        s = nodal_stress(sol.basis, sol.u, sol.material, getattr(sol, "pressure", None))
        pts = np.c_[mesh.p.T, np.zeros(mesh.p.shape[1])]
        name = f"step_{step:04d}.vtu"
        m = meshio.Mesh(pts, [("triangle", mesh.t.T)],
                        point_data={"displacement": np.c_[u.T, np.zeros(u.shape[1])],
                                    "stress_xx": s[0], "stress_yy": s[1], "stress_xy": s[2],
                                    "von_mises": _von_mises(s, sol.material)})
        meshio.write(folder / name, m)
        self._series.append({"name": f"fields/{name}", "time": step})
        (self.out / "fields.vtu.series").write_text(
            json.dumps({"file-series-version": "1.0", "files": self._series}, indent=1))

    # -- end ------------------------------------------------------------------
    def finish(self, result) -> None:
        if self._csv is not None:
            self._csv.close()
        if result.paths:
            write_path(self.out / "path.csv", result.paths)
        from .runfiles import write_summary

        summary = write_summary(self.out, result.summary())
        if self.plots and result.history:
            try:
                plot_run(self.out, result, self.last[0] if self.last else None)
            except Exception as exc:  # plots are a convenience; never lose the run for them
                write_summary(self.out, {**summary, "plot_error": str(exc)})


def _von_mises(s, material) -> np.ndarray:
    sxx, syy, sxy = s
    szz = material.nu * (sxx + syy) if getattr(material, "plane", "strain") == "strain" else 0 * sxx
    return np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy**2)


def _fmt(v):
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    return v


_jsonable = jsonable


def write_path(path: Path, cracks) -> None:
    """``path.csv``: crack, vertex index, x, y, and whether the vertex is a tip."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["crack", "index", "x", "y", "tip"])
        for ci, c in enumerate(cracks):
            n = len(c.points)
            ends = {0 if e == 0 else n - 1 for e in c.tip_ends}
            for k, (x, y) in enumerate(c.points):
                w.writerow([ci, k, repr(float(x)), repr(float(y)), int(k in ends)])


def path_title(problem: str, what: str, criterion: str | None = None) -> str:
    """``"sent: crack path (mts)"``; without a criterion (a run that has none) no parentheses."""
    return f"{problem}: {what}" + (f" ({criterion})" if criterion else "")


def path_figsize(points: np.ndarray, base: float = 6.0) -> tuple[float, float]:
    """A figure size that suits equal x/y scaling of ``points`` (shape ``(n, 2)``).

    Wide or tall bodies get a wide or tall figure (up to 14 in) instead of a
    thin strip inside a square; the short side is at least 2.5 in.
    """
    pts = np.asarray(points, float).reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    if len(pts) < 2:
        return base, base
    w, h = np.ptp(pts[:, 0]), np.ptp(pts[:, 1])
    if not (w > 0 and h > 0):
        return base + 2.0, 3.0
    r = h / w
    if r < 1:
        width = float(np.clip(base / np.sqrt(r), base, 14.0))
        return width, float(np.clip(width * r + 1.0, 2.5, base))
    height = float(np.clip(base / np.sqrt(1.0 / r), base, 14.0))
    return float(np.clip(height / r + 1.0, 2.5, base)), height


def setup_path_axes(ax) -> None:
    """Axis labels ``x``, ``y`` (in the problem's length unit) and equal x/y scaling."""
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_aspect("equal")


def plot_path(file: Path, mesh, paths, title: str):
    """``path.png``: the crack paths (red) over the mesh (grey), if one is given.

    Returns
    -------
    matplotlib.figure.Figure
        The (closed) figure: labelled ``x``, ``y``, equal aspect.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts = [np.asarray(c.points, float) for c in paths]
    if mesh is not None:
        pts.append(np.asarray(mesh.p, float).T)
    fig, ax = plt.subplots(figsize=path_figsize(np.vstack(pts) if pts else np.zeros((0, 2))))
    if mesh is not None:
        ax.triplot(mesh.p[0], mesh.p[1], mesh.t.T, lw=0.2, color="0.7")
    for c in paths:
        ax.plot(c.points[:, 0], c.points[:, 1], "r.-", lw=1.5, ms=3)
    setup_path_axes(ax)
    ax.set_title(title)
    fig.savefig(file, dpi=150, bbox_inches="tight")
    plt.close(fig)
    return fig


#: per-tip markers and line styles of ``sif_angles.png``
TIP_MARKERS = ("o", "x", "^", "+", "s", "v")
TIP_LINESTYLES = ("-", "--", ":", "-.")


def plot_run(out: Path, result, sol=None) -> None:
    """PNG plots: the path over the final mesh; K_I, K_II and the criteria's angles vs crack length."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plot_path(out / "path.png", None if sol is None else sol.cmesh.mesh, result.paths,
              path_title(result.problem, "crack path", result.options.criterion))

    h = result.history
    tips = sorted({r["tip"] for r in h})
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for t in tips:
        rows = [r for r in h if r["tip"] == t]
        a = [r["crack_length"] for r in rows]
        # one marker and line style per tip, open markers shrinking with the tip index: curves of
        # tips that coincide (a symmetric crack) stay visible on top of one another
        style = dict(marker=TIP_MARKERS[t % len(TIP_MARKERS)], ls=TIP_LINESTYLES[t % len(TIP_LINESTYLES)],
                     ms=max(3.0, 8.0 - 2.0 * t), mfc="none")
        axs[0].plot(a, [r["K_I"] for r in rows], color="C0", label=f"K_I tip {t}", **style)
        axs[0].plot(a, [r["K_II"] for r in rows], color="C1", label=f"K_II tip {t}", **style)
        for k, n in enumerate(result.options.criteria):
            axs[1].plot(a, [r[f"theta_{n}_deg"] for r in rows], color=f"C{k}", label=f"{n} tip {t}", **style)
    axs[0].set_xlabel("crack length")
    axs[0].set_ylabel("K")
    axs[0].legend(fontsize=7)
    axs[1].set_xlabel("crack length")
    axs[1].set_ylabel("kink angle (deg)")
    axs[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "sif_angles.png", dpi=150)
    plt.close(fig)

    rows = [r for r in h if r["tip"] == tips[0] and "force" in r]
    if rows:
        fig, ax = plt.subplots(figsize=(5, 4))
        ax.plot([r["displacement"] for r in rows], [r["force"] for r in rows], "o-")
        ax.set_xlabel("load-point displacement at the critical load")
        ax.set_ylabel("critical force (G = G_c)")
        ax.set_title(f"{result.problem}: force-displacement record")
        fig.tight_layout()
        fig.savefig(out / "force_displacement.png", dpi=150)
        plt.close(fig)
