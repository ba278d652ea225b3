"""Plots and path helpers of a run's files: ``path.png``, ``sif_angles.png``, ``force_displacement.png``.

The files themselves (history.csv, path.csv, the VTU series, summary.json) are
written by the one writer, :class:`crackkit.io.run_writer.RunWriter` (also
importable from here, as are :func:`write_path`); the analyses hand their plots
to :meth:`~crackkit.io.run_writer.RunWriter.plot`.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .run_writer import RunWriter, write_path  # noqa: F401  (the writer's old home)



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


def save_xy_plot(fig, ax, file: Path, xlabel: str, ylabel: str, title: str | None = None) -> None:
    """Label the axes (and title), add the legend, save ``file`` at 150 dpi and close the figure."""
    import matplotlib.pyplot as plt  # deferred: import cost

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(file, dpi=150)
    plt.close(fig)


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
    import matplotlib  # deferred: import cost

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: import cost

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
    import matplotlib  # deferred: import cost

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: import cost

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
