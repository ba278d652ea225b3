"""Crack paths of the built-in benchmarks against experimental data.

Runs the three-hole beam (both experimental notch configurations) and the
semi-circular bend specimen (three crack angles) with each kink criterion
(``mts``, ``msed``, ``merr``) through :func:`crackkit.api.run`, and plots the
computed paths side by side with what is known of the experimental paths
(``benchmarks/data/*.csv``, see the README there: so far outcomes and
schematics, no digitised trajectories). Writes, in ``benchmarks/results/``
(or ``--out``):

* ``paths_<case>.png``: the specimen, the computed paths per criterion and the data;
* ``paths.png``: all cases side by side;
* ``paths_summary.csv``: per case and criterion the stop reason, the boundary
  the crack ran into, the final tip and whether that matches the data's
  ``ends_in``;
* with ``--runs DIR``, the growth API's run folders ``DIR/<case>/<criterion>/``
  (history, path, summary); by default they go to a temporary folder.

Usage::

    python benchmarks/bench_paths.py                 # all cases, all criteria
    python benchmarks/bench_paths.py --quick         # coarser increments (a few minutes)
    python benchmarks/bench_paths.py --cases three-hole-beam-B --criteria mts

The module imports without running anything (and without ``crackkit.api``),
so that its helpers can be tested.
"""
from __future__ import annotations

import argparse
import csv
import math
import re
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
RESULTS = HERE / "results"
CRITERIA = ("mts", "msed", "merr")


# --- cases -------------------------------------------------------------------------


@dataclass(frozen=True)
class Case:
    """One benchmark configuration.

    Parameters
    ----------
    name : str
        Case label (file names, plot titles).
    problem : str
        Registered problem name (``three-hole-beam`` or ``scb``).
    parameters : dict
        Problem parameters.
    da : float
        Crack increment (problem units); ``da_quick`` with ``--quick``.
    steps : int
        Maximum number of growth steps.
    data : tuple of str
        Data files in ``benchmarks/data/``.
    """

    name: str
    problem: str
    parameters: dict
    da: float
    da_quick: float
    steps: int
    data: tuple = ()
    note: str = ""


CASES: tuple[Case, ...] = (
    Case("three-hole-beam-A", "three-hole-beam", {"notch_x": 5.0, "notch_depth": 1.5}, da=0.1, da_quick=0.25,
         steps=120, note="notch 5 in from the left end, 1.5 in deep (no experimental data found)"),
    Case("three-hole-beam-B", "three-hole-beam", {"notch_x": 4.0, "notch_depth": 1.0}, da=0.1, da_quick=0.25,
         steps=120, data=("three_hole_beam_B_outcome.csv",), note="notch 4 in from the left end, 1 in deep"),
    Case("scb-beta0", "scb", {"beta_deg": 0.0}, da=1.0, da_quick=2.5, steps=60, data=("scb_beta0_schematic.csv",),
         note="pure mode I"),
    Case("scb-beta30", "scb", {"beta_deg": 30.0}, da=1.0, da_quick=2.5, steps=60, note="mixed mode"),
    Case("scb-beta50", "scb", {"beta_deg": 50.0}, da=1.0, da_quick=2.5, steps=60, data=("scb_beta50_outcome.csv",),
         note="about pure mode II"),
)


def make_problem(case: Case):
    """The problem instance of a case (from the problem classes, registered or not)."""
    from crackkit.problems.scb import SemiCircularBend
    from crackkit.problems.three_hole_beam import ThreeHoleBeam

    classes = {"three-hole-beam": ThreeHoleBeam, "scb": SemiCircularBend}
    return classes[case.problem](**case.parameters)


# --- data files --------------------------------------------------------------------


@dataclass
class PathData:
    """An experimental (or schematic) path read from a data file."""

    file: str
    meta: dict = field(default_factory=dict)
    xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))

    @property
    def kind(self) -> str:
        return self.meta.get("kind", "digitised")

    @property
    def ends_in(self) -> str | None:
        return self.meta.get("ends_in")


def read_path_data(path: str | Path) -> PathData:
    """Read a data CSV: ``# key: value`` header lines, then ``x,y`` columns.

    Header lines that are not ``key: value`` (continuations) are kept in
    ``meta["text"]``.
    """
    path = Path(path)
    meta: dict[str, Any] = {"text": []}
    rows = []
    key_re = re.compile(r"^#\s*([a-z_]+):\s*(.*)$")
    with path.open() as fh:
        for line in fh:
            s = line.strip()
            if not s:
                continue
            if s.startswith("#"):
                m = key_re.match(s)
                if m and m.group(1) in ("kind", "ends_in", "units", "source", "how", "uncertainty"):
                    meta.setdefault(m.group(1), m.group(2).strip())
                meta["text"].append(s.lstrip("#").strip())
                continue
            rows.append(s)
    reader = csv.reader(rows)
    header = next(reader)
    if [h.strip() for h in header[:2]] != ["x", "y"]:
        raise ValueError(f"{path}: the first data line must be the header 'x,y', got {header}")
    xy = np.array([[float(r[0]), float(r[1])] for r in reader if r], dtype=float).reshape(-1, 2)
    return PathData(path.name, meta, xy)


def stop_boundary(stop_reason: str) -> str | None:
    """The boundary named in a growth stop reason (``... reached the boundary 'hole2'``)."""
    m = re.search(r"boundary '([^']+)'", stop_reason or "")
    return m.group(1) if m else None


def ends_in(problem, stop_reason: str, tip) -> str | None:
    """Where a computed path ended, in the vocabulary of the data files' ``ends_in``."""
    b = stop_boundary(stop_reason)
    pts = problem.domain().points
    if "load" in pts and tip is not None:
        size = problem.size
        if math.dist(tuple(tip), pts["load"]) < 0.08 * size:
            return "load"
    return b


# --- running ---------------------------------------------------------------------------


def run_one(case: Case, criterion: str, criteria: Sequence[str], runs: Path, quick: bool, corrector: bool) -> dict:
    """Grow the crack of ``case`` with ``criterion`` (run files in ``runs``); returns a plain summary dict."""
    try:
        from crackkit.app.api import run
    except ImportError as exc:  # the growth API is not there yet
        raise SystemExit(f"crackkit.api.run is not available ({exc}); cannot run the benchmarks") from None
    problem = make_problem(case)
    folder = runs / case.name / criterion
    t0 = time.perf_counter()
    try:
        res = run(problem, criterion=criterion, criteria=list(criteria), da=case.da_quick if quick else case.da,
                  steps=case.steps, corrector=corrector, out=str(folder), overwrite=True, fields=False,
                  plots=False)
        paths = [np.asarray(c.points) for c in res.paths]
        history = list(res.history)
        stop = res.stop_reason
    except Exception as exc:  # record the failure and carry on with the other runs
        paths, history, stop = [np.asarray(c.points) for c in problem.cracks()], [], f"error: {exc}"
    tip = paths[0][-1] if paths else None
    return {"case": case.name, "criterion": criterion, "paths": paths, "history": history, "stop_reason": stop,
            "ends_in": ends_in(problem, stop, tip), "tip": tip, "wall_time": time.perf_counter() - t0,
            "steps": len({r.get("step") for r in history})}


# --- plotting ----------------------------------------------------------------------------

_COLORS = {"mts": "tab:blue", "msed": "tab:orange", "merr": "tab:green"}


def draw_specimen(ax, problem) -> None:
    """Outline, holes, load and support points of a problem."""
    d = problem.domain()
    o = d.outline
    ax.fill(o[:, 0], o[:, 1], color="0.94", zorder=0)
    ax.plot(np.r_[o[:, 0], o[0, 0]], np.r_[o[:, 1], o[0, 1]], color="0.3", lw=0.8)
    t = np.linspace(0, 2 * np.pi, 73)
    for h in d.holes:
        ax.fill(h.center[0] + h.radius * np.cos(t), h.center[1] + h.radius * np.sin(t), color="white",
                ec="0.3", lw=0.8)
    for name, (x, y) in d.points.items():
        marker = "v" if name == "load" else "^"
        ax.plot([x], [y], marker, color="k", ms=6, zorder=5)
    for c in problem.cracks():
        ax.plot(c.points[:, 0], c.points[:, 1], color="k", lw=2)
    ax.set_aspect("equal")


def plot_case(ax, case: Case, results: list[dict], data: list[PathData]) -> None:
    problem = make_problem(case)
    draw_specimen(ax, problem)
    for r in results:
        for p in r["paths"]:
            ax.plot(p[:, 0], p[:, 1], "-", color=_COLORS.get(r["criterion"], None), lw=1.4,
                    label=f"{r['criterion']} ({r['ends_in'] or 'stopped'})")
    for dd in data:
        if dd.kind == "digitised":
            ax.plot(dd.xy[:, 0], dd.xy[:, 1], "k.", ms=4, label=f"experiment ({dd.file})")
        else:
            ax.plot(dd.xy[:, 0], dd.xy[:, 1], "k--", lw=1.0, marker="o", mfc="white", ms=5,
                    label=f"experiment, {dd.kind} only: ends in {dd.ends_in}")
    ax.set_title(f"{case.name}\n{case.note}", fontsize=9)
    ax.legend(fontsize=7, loc="upper right", framealpha=0.85)


def write_summary(path: Path, results: list[dict], data_by_case: dict[str, list[PathData]]) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["case", "criterion", "steps", "stop_reason", "ends_in", "expected_ends_in", "match",
                    "tip_x", "tip_y", "wall_time_s"])
        for r in results:
            exp = next((d.ends_in for d in data_by_case.get(r["case"], []) if d.ends_in), "")
            match = "" if not exp else str(exp == r["ends_in"])
            tip = r["tip"] if r["tip"] is not None else (math.nan, math.nan)
            w.writerow([r["case"], r["criterion"], r["steps"], r["stop_reason"], r["ends_in"] or "", exp, match,
                        f"{tip[0]:.4f}", f"{tip[1]:.4f}", f"{r['wall_time']:.1f}"])


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", nargs="*", default=[c.name for c in CASES], help="case names (default: all)")
    ap.add_argument("--criteria", nargs="*", default=list(CRITERIA), help="kink criteria (default: all three)")
    ap.add_argument("--quick", action="store_true", help="coarser crack increments")
    ap.add_argument("--corrector", action="store_true", help="predictor-corrector steps (twice the cost)")
    ap.add_argument("--out", default=str(RESULTS), help="output folder (default benchmarks/results)")
    ap.add_argument("--runs", default=None, help="keep the growth run folders here (default: a temporary folder)")
    args = ap.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    known = {c.name: c for c in CASES}
    bad = [n for n in args.cases if n not in known]
    if bad:
        ap.error(f"unknown case(s) {bad}; known: {', '.join(known)}")
    cases = [known[n] for n in args.cases]
    data_by_case = {c.name: [read_path_data(DATA / f) for f in c.data] for c in cases}
    all_results: list[dict] = []
    tmp = None
    if args.runs is None:
        tmp = tempfile.TemporaryDirectory(prefix="crackkit-bench-paths-")
    runs = Path(args.runs) if args.runs is not None else Path(tmp.name)
    for case in cases:
        res = []
        for crit in args.criteria:
            r = run_one(case, crit, args.criteria, runs, args.quick, args.corrector)
            print(f"{case.name:20s} {crit:5s} {r['steps']:4d} steps {r['wall_time']:7.1f} s  "
                  f"ends in {r['ends_in']}  ({r['stop_reason']})", flush=True)
            res.append(r)
        all_results.extend(res)
        fig, ax = plt.subplots(figsize=(7, 4) if case.problem == "three-hole-beam" else (5, 3.4))
        plot_case(ax, case, res, data_by_case[case.name])
        fig.tight_layout()
        fig.savefig(out / f"paths_{case.name}.png", dpi=150)
        plt.close(fig)
    rows = [[c for c in cases if c.problem == kind] for kind in dict.fromkeys(c.problem for c in cases)]
    ncol = 6 if all(len(r) in (1, 2, 3, 6) for r in rows) else max(len(r) for r in rows)
    fig = plt.figure(figsize=(13, 3.6 * len(rows)))
    grid = fig.add_gridspec(len(rows), ncol)
    for i, row in enumerate(rows):
        span = ncol // len(row)
        for j, case in enumerate(row):
            ax = fig.add_subplot(grid[i, j * span:(j + 1) * span])
            plot_case(ax, case, [r for r in all_results if r["case"] == case.name], data_by_case[case.name])
    fig.tight_layout()
    fig.savefig(out / "paths.png", dpi=150)
    plt.close(fig)
    write_summary(out / "paths_summary.csv", all_results, data_by_case)
    if tmp is not None:
        tmp.cleanup()
    print(f"wrote {out / 'paths.png'} and {out / 'paths_summary.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
