"""Wall time of a short needle run and where its factorisations went (issue 13, the quick default's cost).

Run ``python benchmarks/bench_needle_speed.py [depth_mm]`` (default 2 mm; about 1.5 min on one core);
writes ``benchmarks/results/needle_speed.json``. The run: the ``needle`` problem (``c = 32``, friction 0.3,
finite strain) on a 40 x 40 mm block, the sharp 2 mm entry with no free crack, ``h_crack = 0.5``,
``h_gel = 5``, ``h_mouth = 0.25``, a 2 mm needle mesh (0.3 at its tip), the depth in 0.5 mm increments,
fields and plots off, pushed before any insertion (the indentation stage, where a quick run spends most
of its time). Recorded: wall time, accepted steps, Newton iterations, factorisations and how many of
them reused the kept analysis (:class:`crackkit.nonlinear.factor.KeptFactorization`), the final push
force, and the BLAS/MKL thread settings (run with ``OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1`` for the
one-core figure of ``benchmarks/README.md``).
"""
from __future__ import annotations

import json
import os
import sys
import tempfile
import time
from pathlib import Path

PARAMS = {"W": 40.0, "H": 40.0, "h_gel": 5.0, "free_crack": 0.0, "a_cz": 1.5, "h_mouth": 0.25, "h_needle": 2.0,
          "h_needle_tip": 0.3, "refine_radius": 16.0}


def main(depth: float = 2.0) -> dict:
    import crackkit.nonlinear.factor as factor
    from crackkit.api import run

    counts = {"analyses": 0, "reused": 0}
    original = factor.KeptFactorization.factor

    def counting(self, A, **kw):
        fac = original(self, A, **kw)
        counts["reused" if fac.info.get("analysis_reused") else "analyses"] += 1
        return fac

    factor.KeptFactorization.factor = counting
    try:
        params = dict(PARAMS, depth=depth, steps=max(1, round(depth / 0.5)))
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            res = run("needle", parameters=params, out=str(Path(out) / "run"), plots=False, fields=False)
            wall = time.perf_counter() - t0
    finally:
        factor.KeptFactorization.factor = original
    h = res.history
    result = {"parameters": params, "wall_seconds": round(wall, 1), "steps": len(h) - 1,
              "newton_iterations": int(sum(r.get("iterations", 0) for r in h)),
              "factorizations": counts["analyses"] + counts["reused"], "analysis_reused": counts["reused"],
              "force_end": h[-1].get("force"), "dofs": h[-1].get("dofs"), "stop_reason": res.stop_reason,
              "threads": {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                                                          "OMP_NUM_THREADS")}}
    path = Path(__file__).parent / "results" / "needle_speed.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 2.0)
