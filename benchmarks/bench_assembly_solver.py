"""Benchmark: P2 elasticity assembly and sparse direct solvers.

Plane-strain P2 elasticity on the unit square (``skfem.MeshTri.init_tensor``),
left edge clamped, unit traction on the right edge. Every case runs in a fresh
Python subprocess (so the peak-memory figures are not polluted by earlier
cases and ``MKL_NUM_THREADS`` takes effect before MKL loads):

* ``assembly``: crackkit's :class:`ElasticityAssembler` (first call including
  the sparsity pattern, then a re-assembly with the cached pattern) against
  ``skfem.asm(linear_elasticity)``.
* ``spsolve``: ``scipy.sparse.linalg.spsolve`` with its defaults (SuperLU,
  COLAMD ordering, partial pivoting).
* ``superlu``: ``crackkit.solvers.factorize(A, "superlu")`` (symmetric mode,
  MMD on A^T + A, diagonal pivots).
* ``pardiso``: ``factorize(A, "pardiso")`` (MKL PARDISO, mtype -2, upper
  triangle).
* ``pardiso-nonsym``: ``factorize(A, "pardiso", symmetric=False)`` (mtype 11).
* ``pypardiso``: plain ``pypardiso.PyPardisoSolver`` (mtype 11, its default
  settings; two iterative refinement steps in every solve).

Peak memory is the growth of the resident set's high-water mark (``VmHWM``
from ``/proc/self/status``, reset through ``/proc/self/clear_refs`` before
the measured operation) over the resident size just before it, so it counts C
allocations (SuperLU, MKL) that ``tracemalloc`` cannot see.

Usage::

    PYTHONPATH=src python benchmarks/bench_assembly_solver.py            # 50k, 200k DOFs
    PYTHONPATH=src python benchmarks/bench_assembly_solver.py --max-dofs 1e6   # + 800k

Results go to ``benchmarks/results/assembly_solver.json``; a Markdown table
is printed.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CASES = ("assembly", "spsolve", "superlu", "pardiso", "pardiso-nonsym", "pypardiso")


# ----------------------------------------------------------------------------
# memory helpers (Linux)
# ----------------------------------------------------------------------------
def _status_kb(key: str) -> float:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return float(line.split()[1])
    except OSError:
        pass
    return float("nan")


def _reset_peak() -> bool:
    """Reset VmHWM to the current RSS (Linux >= 4.0)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


class _Clock:
    """Wall-clock and process CPU time of the enclosed block.

    On a shared machine the CPU time of a single-threaded run is the figure
    least disturbed by other processes (waiting for a core is not counted).
    """

    def __enter__(self) -> "_Clock":
        self.w0 = time.perf_counter()
        self.c0 = time.process_time()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.wall = time.perf_counter() - self.w0
        self.cpu = time.process_time() - self.c0


class _Peak:
    """Context manager: peak RSS growth (MB) of the enclosed block."""

    def __enter__(self) -> "_Peak":
        self.reset = _reset_peak()
        self.rss0 = _status_kb("VmRSS")
        self.hwm0 = _status_kb("VmHWM")
        return self

    def __exit__(self, *exc: Any) -> None:
        hwm = _status_kb("VmHWM")
        if self.reset:
            self.mb = (hwm - self.rss0) / 1024.0
        else:  # a lower bound: only growth beyond the previous peak is seen
            self.mb = max(hwm - self.hwm0, 0.0) / 1024.0


# ----------------------------------------------------------------------------
# child side
# ----------------------------------------------------------------------------
def _problem(n: int):
    import numpy as np
    import skfem

    from crackkit.fem.elasticity import ElasticityAssembler
    from crackkit.fem.loads import boundary_dofs, traction_load
    from crackkit.materials import LinearElastic

    t0 = time.perf_counter()
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, n), np.linspace(0, 1, n))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=2)
    t_basis = time.perf_counter() - t0
    mat = LinearElastic(E=1.0, nu=0.3, plane="strain")
    return mesh, basis, mat, t_basis, ElasticityAssembler, boundary_dofs, traction_load


def _system(n: int):
    import numpy as np

    mesh, basis, mat, t_basis, Asm, boundary_dofs, traction_load = _problem(n)
    K = Asm(basis, mat).stiffness()
    f = traction_load(basis, lambda x: np.isclose(x[0], 1.0), [1.0, 0.0])
    D = boundary_dofs(basis, lambda x: np.isclose(x[0], 0.0))
    free = np.setdiff1d(np.arange(basis.N), D)
    A = K[free][:, free].tocsr()
    A.sort_indices()
    return A, f[free], basis.N


def _run_assembly(n: int, repeat: int) -> dict:
    import skfem
    from skfem.models.elasticity import linear_elasticity

    mesh, basis, mat, t_basis, Asm, _, _ = _problem(n)
    out: dict[str, Any] = {"dofs": int(basis.N), "elements": int(mesh.nelements),
                           "basis_seconds": t_basis}
    asm = Asm(basis, mat)
    with _Peak() as pk, _Clock() as ck:
        K = asm.stiffness()
    out.update(first_seconds=ck.wall, first_cpu_seconds=ck.cpu, first_peak_mb=pk.mb,
               nnz=int(K.nnz))
    walls, cpus = [], []
    for _ in range(max(repeat, 2)):
        with _Clock() as ck:
            K = asm.stiffness(lam=mat.lam, mu=mat.mu)
        walls.append(ck.wall)
        cpus.append(ck.cpu)
    out.update(reassembly_seconds=min(walls), reassembly_cpu_seconds=min(cpus))
    form = linear_elasticity(mat.lam, mat.mu)
    walls, cpus = [], []
    for i in range(repeat):
        with _Peak() as pk, _Clock() as ck:
            Kref = skfem.asm(form, basis)
        walls.append(ck.wall)
        cpus.append(ck.cpu)
        if i == 0:
            out["skfem_peak_mb"] = pk.mb
    out.update(skfem_seconds=min(walls), skfem_cpu_seconds=min(cpus),
               skfem_nnz=int(Kref.nnz),
               max_rel_diff=float(abs(K - Kref).max() / abs(Kref).max()))
    return out


def _run_solver(case: str, n: int, repeat: int) -> dict:
    import numpy as np
    import scipy.sparse.linalg as spla

    from crackkit.linalg import factorize

    A, b, N = _system(n)
    out: dict[str, Any] = {"dofs": int(N), "n": int(A.shape[0]), "nnz": int(A.nnz)}
    ftimes, fcpu, stimes = [], [], []
    x = None
    for i in range(repeat):
        if case == "spsolve":
            with _Peak() as pk, _Clock() as ck:
                x = spla.spsolve(A.tocsc(), b)
        elif case == "pypardiso":
            import pypardiso
            solver = pypardiso.PyPardisoSolver()
            with _Peak() as pk, _Clock() as ck:
                solver.factorize(A)
            for _ in range(2):
                t0 = time.perf_counter()
                x = solver.solve(A, b)
                stimes.append(time.perf_counter() - t0)
            solver.free_memory(everything=True)
        else:
            backend = "superlu" if case == "superlu" else "pardiso"
            sym = case != "pardiso-nonsym"
            with _Peak() as pk, _Clock() as ck:
                fact = factorize(A, backend, symmetric=sym, check=False)
            for _ in range(2):
                t0 = time.perf_counter()
                x = fact.solve(b)
                stimes.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            fact._probe(A)
            out["probe_seconds"] = min(out.get("probe_seconds", np.inf),
                                       time.perf_counter() - t0)
            out["nnz_factor"] = fact.info.get("nnz_factor")
            if "peak_memory_mb" in fact.info:
                out["pardiso_reported_peak_mb"] = fact.info["peak_memory_mb"]
            fact.close()
            del fact
        ftimes.append(ck.wall)
        fcpu.append(ck.cpu)
        if i == 0:
            out["factor_peak_mb"] = pk.mb
    out["factor_seconds"] = min(ftimes)
    out["factor_cpu_seconds"] = min(fcpu)
    out["factor_seconds_all"] = ftimes
    if stimes:
        out["solve_seconds"] = min(stimes)
    out["residual"] = float(np.linalg.norm(A @ x - b) / np.linalg.norm(b))
    return out


def _jsonable(x: Any) -> Any:
    """numpy scalars/arrays -> Python (for json.dumps)."""
    if hasattr(x, "tolist"):
        return x.tolist()
    raise TypeError(f"not JSON serialisable: {type(x).__name__}")


def _child(spec: dict) -> dict:
    case, n, repeat = spec["case"], spec["n"], spec["repeat"]
    if case == "assembly":
        return _run_assembly(n, repeat)
    return _run_solver(case, n, repeat)


# ----------------------------------------------------------------------------
# parent side
# ----------------------------------------------------------------------------
def _n_for(dofs: float) -> int:
    """Vertices per side so that 2 (2 n - 1)^2 ~ dofs."""
    return max(2, round((math.sqrt(dofs / 2.0) + 1.0) / 2.0))


def _run_case(case: str, n: int, repeat: int, threads: int | None, timeout: float) -> dict:
    env = dict(os.environ)
    src = str(ROOT / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    if threads:
        for k in ("MKL_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
            env[k] = str(threads)
    spec = json.dumps({"case": case, "n": n, "repeat": repeat})
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    t0 = time.perf_counter()
    try:
        proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", spec],
                              env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"case": case, "error": f"timeout after {timeout:g} s"}
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        return {"case": case, "error": (proc.stderr or proc.stdout).strip()[-2000:]}
    res = json.loads(proc.stdout.strip().splitlines()[-1])
    res.update(case=case, wall_seconds=wall, load_before=load)
    return res


def _fmt(x: Any, spec: str = ".2f") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return format(x, spec)


def _tables(results: list[dict]) -> str:
    lines = ["| DOFs | elements | crackkit first call (s) | crackkit re-assembly (s) | "
             "skfem asm (s) | speed-up first / re-asm (cpu) | peak MB crackkit / skfem |",
             "|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        if r.get("case") != "assembly" or "error" in r:
            continue
        fc = r.get("first_cpu_seconds", r["first_seconds"])
        rc = r.get("reassembly_cpu_seconds", r["reassembly_seconds"])
        sc = r.get("skfem_cpu_seconds", r["skfem_seconds"])
        lines.append(
            f"| {r['dofs']:,} | {r['elements']:,} | {r['first_seconds']:.3f} ({fc:.3f}) | "
            f"{r['reassembly_seconds']:.3f} ({rc:.3f}) | {r['skfem_seconds']:.3f} ({sc:.3f}) | "
            f"{sc / fc:.1f}x / {sc / rc:.1f}x | "
            f"{_fmt(r['first_peak_mb'], '.0f')} / {_fmt(r['skfem_peak_mb'], '.0f')} |")
    lines += ["", "| DOFs | solver | threads | factor wall (s) | factor cpu (s) | solve (s) | "
              "probe (s) | peak MB | factor nnz | residual |",
              "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in results:
        if r.get("case") in (None, "assembly"):
            continue
        if "error" in r:
            lines.append(f"| {r.get('target_dofs', '?')} | {r['case']} | {r.get('threads')} | "
                         f"error: {r['error'].splitlines()[-1][:60]} | | | | | | |")
            continue
        nf = r.get("nnz_factor")
        lines.append(
            f"| {r['dofs']:,} | {r['case']} | {r.get('threads')} | {_fmt(r['factor_seconds'])} | "
            f"{_fmt(r.get('factor_cpu_seconds'))} | "
            f"{_fmt(r.get('solve_seconds'), '.3f')} | {_fmt(r.get('probe_seconds'), '.3f')} | "
            f"{_fmt(r.get('factor_peak_mb'), '.0f')} | "
            f"{f'{nf / 1e6:.1f}M' if nf else '-'} | {r['residual']:.1e} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--child", help=argparse.SUPPRESS)
    p.add_argument("--max-dofs", type=float, default=250_000,
                   help="largest problem size (default 250000: the 50k and 200k cases; "
                        "1e6 adds ~800k)")
    p.add_argument("--sizes", type=float, nargs="*", default=[50_000, 200_000, 800_000],
                   help="target DOF counts")
    p.add_argument("--cases", nargs="*", default=list(CASES), choices=CASES)
    p.add_argument("--threads", type=int, nargs="+", default=[1],
                   help="MKL/OpenMP/OpenBLAS threads in the children (0: leave unset); "
                        "several values repeat the MKL cases (SuperLU and the assembly "
                        "are single-threaded, they run with the first value only)")
    p.add_argument("--repeat", type=int, default=2, help="repetitions (the minimum is kept)")
    p.add_argument("--spsolve-max-dofs", type=float, default=300_000,
                   help="skip the slow default spsolve above this size")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds per case")
    p.add_argument("--out", type=Path, default=HERE / "results" / "assembly_solver.json")
    p.add_argument("--merge", action="store_true",
                   help="keep the other entries of an existing --out file (entries with "
                        "the same case, size and threads are replaced)")
    p.add_argument("--table", type=Path, metavar="JSON",
                   help="only print the Markdown tables of a saved results file")
    args = p.parse_args(argv)

    if args.table:
        print(_tables(json.loads(args.table.read_text())["results"]))
        return 0
    if args.child:
        print(json.dumps(_child(json.loads(args.child)), default=_jsonable))
        return 0

    try:
        sys.path.insert(0, str(ROOT / "src"))
        from crackkit.linalg import available_backends
        backends = available_backends()
    except Exception:  # pragma: no cover
        backends = ["superlu"]
    results: list[dict] = []
    for ti, threads in enumerate(args.threads):
        for target in args.sizes:
            if target > args.max_dofs:
                continue
            n = _n_for(target)
            for case in args.cases:
                mkl = case.startswith("pardiso") or case == "pypardiso"
                if mkl and "pardiso" not in backends:
                    continue
                if not mkl and ti > 0:
                    continue
                if case == "spsolve" and target > args.spsolve_max_dofs:
                    continue
                res = _run_case(case, n, args.repeat, threads or None, args.timeout)
                res.update(target_dofs=target, threads=threads or "unset")
                results.append(res)
                brief = {k: (round(v, 3) if isinstance(v, float) else v)
                         for k, v in res.items()
                         if k in ("case", "dofs", "threads", "first_seconds",
                                  "first_cpu_seconds", "reassembly_seconds", "skfem_seconds",
                                  "factor_seconds", "factor_cpu_seconds", "solve_seconds",
                                  "factor_peak_mb", "load_before", "error")}
                print(json.dumps(brief), flush=True)
    meta = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "threads": args.threads,
        "repeat": args.repeat,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }
    try:
        import numpy, scipy, skfem  # noqa: E401
        meta.update(numpy=numpy.__version__, scipy=scipy.__version__, skfem=skfem.__version__)
    except Exception:  # pragma: no cover
        pass
    if args.merge and args.out.exists():
        old = json.loads(args.out.read_text())

        def ident(r: dict) -> tuple:
            return (r.get("case"), r.get("target_dofs"), r.get("threads"))

        new_ids = {ident(r) for r in results}
        kept = [r for r in old.get("results", []) if ident(r) not in new_ids]
        for r in results:
            r["run_date"] = meta["date"]
        results = kept + results
        meta = {**old.get("meta", {}), "merged": meta}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"meta": meta, "results": results}, indent=2) + "\n")
    print()
    print(_tables(results))
    print(f"\nwritten {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
