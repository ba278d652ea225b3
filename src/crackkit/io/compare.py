"""Files of ``crackkit compare``: one table and one overlay plot of the paths."""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from .writer import path_figsize, setup_path_axes


def write_comparison(out: Path, problem: str, results: list[dict]):
    """``compare.csv``, ``compare.json`` and ``compare_paths.png`` in ``out``; returns the (closed) figure."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "compare.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["criterion", "steps", "stop_reason", "final_length", "tip_x", "tip_y", "first_theta_deg",
                    "wall_time"])
        for r in results:
            s = r["summary"]
            first = next((h for h in r["history"] if h["step"] == 0), {})
            theta = s["kinks"][0]["theta_deg"] if s.get("kinks") else first.get("theta_deg", "")  # cohesive runs
            last = r["paths"][0][-1] if r["paths"] else [np.nan, np.nan]
            w.writerow([r["criterion"], s["steps"], s["stop_reason"], s["final_length"][0] if s["final_length"] else "",
                        last[0], last[1], theta, s["wall_time"]])
    (out / "compare.json").write_text(json.dumps(
        [{"criterion": r["criterion"], "summary": r["summary"], "paths": r["paths"]} for r in results], indent=1,
        default=float))
    import matplotlib  # deferred: import cost

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # deferred: import cost

    pts = [np.asarray(p, float).reshape(-1, 2) for r in results for p in r["paths"]]
    fig, ax = plt.subplots(figsize=path_figsize(np.vstack(pts) if pts else np.zeros((0, 2))))
    for r in results:
        for k, p in enumerate(r["paths"]):
            p = np.asarray(p)
            ax.plot(p[:, 0], p[:, 1], ".-", label=r["criterion"] if k == 0 else None)
    setup_path_axes(ax)
    ax.legend()
    ax.set_title(f"{problem}: paths by criterion")
    fig.savefig(out / "compare_paths.png", dpi=150, bbox_inches="tight")
    plt.close(fig)
    return fig
