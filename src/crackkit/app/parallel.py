"""Run independent jobs in processes: a local pool by default, a Dask cluster when asked.

gmsh keeps global state, so parallel work always uses separate processes.
"""
from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Iterable, Iterator
from ..errors import ParameterError


def iter_jobs(fn: Callable, jobs: Iterable, *, workers: int | None = None, scheduler: str = "process",
              address: str | None = None) -> Iterator[tuple[int, Any]]:
    """Run ``fn`` on every job in parallel; yield ``(index, result)`` as each job finishes.

    ``scheduler``: ``"process"``, a local process pool (``spawn`` start method, so
    no gmsh or BLAS state is inherited); ``"dask"``, a Dask cluster reached at
    ``address`` or started locally (worker processes) when it is None;
    ``"serial"``, in this process. ``workers`` caps the processes (default: the
    number of cores).

    For long sweeps: the caller can write each result and report progress as
    it comes, so an interrupted sweep keeps what it has done. An exception in
    a job propagates (wrap ``fn`` to record failures instead).
    """
    jobs = list(jobs)
    if scheduler == "serial" or len(jobs) <= 1 or workers == 1:
        for i, j in enumerate(jobs):
            yield i, fn(j)
        return
    if scheduler == "dask":
        try:
            from distributed import Client  # optional dependency
            from distributed import as_completed as dask_completed  # optional dependency
        except ImportError:
            raise ParameterError("scheduler", "dask", "installed Dask: pip install 'crackkit[dask]'") from None
        with Client(address) if address else Client(processes=True, n_workers=workers or os.cpu_count()) as client:
            futures = client.map(fn, jobs, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            for fut in dask_completed(futures):
                yield index[fut.key], fut.result()
        return
    if scheduler != "process":
        raise ParameterError("scheduler", scheduler, "process, dask or serial")
    n = min(len(jobs), workers or os.cpu_count() or 1)
    with ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("spawn")) as ex:
        futures = {ex.submit(fn, j): i for i, j in enumerate(jobs)}
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        except BaseException:  # Ctrl-C, or the caller closed the iterator: do not start the jobs still queued
            ex.shutdown(wait=True, cancel_futures=True)
            raise
