"""The cost of each insertion of a needle run against its depth, and against restarting from zero (issue 13).

Run ``python benchmarks/bench_needle_insertions.py RUN_DIR [RUN_DIR ...]`` on the folders of finished
needle (contact-growth) runs, e.g. ``crackkit run needle --set c=0 --out runs/c0``. Reads each
``history.csv`` and writes ``benchmarks/results/needle_insertions.json`` and
``benchmarks/results/needle_insertions.png``: per insertion its depth ``D``, the Newton iterations (and,
when the history has the ``wall_time`` column, the seconds) spent since the previous insertion, and the
iterations a run that restarted from zero at every insertion would spend (the paper's way: each
restart solves the whole push again to the insertion's depth; estimated by the iterations this run took
to that depth). The cost is flat in depth when the iterations per insertion do not grow with ``D``.
"""
from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


def insertion_costs(history: Path) -> dict:
    """Per insertion of one run: ``D``, iterations (and seconds) since the previous one; the restart total."""
    with open(history, newline="") as fh:
        rows = list(csv.DictReader(fh))
    its = np.array([int(float(r["iterations"] or 0)) for r in rows])
    depth = np.array([float(r["displacement"]) for r in rows])
    wall = np.array([float(r["wall_time"]) for r in rows]) if rows and "wall_time" in rows[0] else None
    cum = np.cumsum(its)
    at = [i for i, r in enumerate(rows) if r["event"] == "insertion"]
    out = []
    for k, i in enumerate(at):
        j = at[k - 1] if k else 0
        entry = {"D": float(depth[i]), "iterations": int(cum[i] - cum[j])}
        if wall is not None:
            entry["seconds"] = float(wall[i] - wall[j])
        out.append(entry)
    # restarting from zero after every insertion solves 0 -> D_k for each insertion, then 0 -> the end
    restart = int(sum(cum[i] for i in at)) + int(cum[-1])
    return {"run": history.parent.name, "total_iterations": int(cum[-1]), "insertions": out,
            "restart_from_zero_iterations": restart,
            "restart_factor": restart / max(int(cum[-1]), 1)}


def main(paths: list[str]) -> list[dict]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [insertion_costs(Path(p) / "history.csv") for p in paths]
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "needle_insertions.json").write_text(json.dumps(runs, indent=2) + "\n")
    fig, ax = plt.subplots(figsize=(6, 4))
    for run in runs:
        later = run["insertions"][1:]  # the first carries the whole indentation stage
        ax.plot([e["D"] for e in later], [e["iterations"] for e in later], "o-", label=run["run"])
    ax.set_xlabel("penetration D at the insertion (mm)")
    ax.set_ylabel("Newton iterations since the previous insertion")
    ax.set_ylim(bottom=0)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(RESULTS / "needle_insertions.png", dpi=120)
    plt.close(fig)
    return runs


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: python benchmarks/bench_needle_insertions.py RUN_DIR [RUN_DIR ...]")
    for r in main(sys.argv[1:]):
        print(json.dumps(r))
