"""The PARDISO back-end (``backend="pardiso"``): Intel MKL PARDISO through ctypes.

PARDISO is called on MKL's runtime library (``<prefix>/lib/libmkl_rt*``, else
located by :mod:`pypardiso`, an optional dependency). Symmetric matrices use
``mtype=-2`` (real symmetric indefinite; faster than ``mtype=11`` with about
half its memory, figures in ``benchmarks/README.md``) and receive only the
upper triangle with every diagonal entry stored: handing the *full* matrix to
a symmetric mtype crashes MKL with a segmentation fault. Non-symmetric
matrices use ``mtype=11``. Iterative refinement runs only after perturbed
pivots (``iparm[7]=0``; pardisoinit's default of two steps in every solve
costs several times the solve time). Each factorisation owns its PARDISO
handle, so several can coexist; the handle's memory is released by
:meth:`~crackkit.linalg.factorization.Factorization.close` (also on garbage
collection). A refactorisation of the same pattern runs phase 22 only (see
:mod:`crackkit.linalg.factorization`), for ``mtype=11`` too: its scaling and
matching (``iparm[10]``, ``iparm[12]``) come from the values of the matrix
analysed, and a refactorisation keeps them; if it then perturbs more pivots
than that analysis did, the matrix is analysed afresh (``info["stale_matchings"]``
counts those), so a kept matching never costs accuracy.
"""
from __future__ import annotations

import ctypes
import functools
import glob
import os
import site
import sys
import time
import warnings
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import SolverError
from .factorization import Factorization
from .storage import SymmetricFromUpper, upper_gather, upper_with_diagonal

__all__ = ["PardisoFactorization", "mkl_pardiso", "mkl_threads"]


def _find_mkl_rt() -> Any:
    """MKL's runtime library where the ``mkl`` wheel puts it, without a recursive search.

    pypardiso's own lookup globs the whole ``sys.prefix`` recursively (2+ s on a
    busy machine, at every import); the wheel installs ``libmkl_rt.so.N`` in
    ``<prefix>/lib``, so look there (and in the user base, and at
    ``PYPARDISO_MKL_RT``) first.
    """
    cands = [os.environ.get("PYPARDISO_MKL_RT")]
    for base in (sys.prefix, getattr(site, "USER_BASE", None) or ""):
        for sub in ("lib", "Lib", "Library/bin"):
            cands += sorted(glob.glob(os.path.join(base, sub, "*mkl_rt*")), key=len)
    for path in cands:
        if not path:
            continue
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    return None


@functools.lru_cache(maxsize=1)
def mkl_pardiso() -> Any:
    """``(pardiso, pardisoinit, library)`` from MKL's runtime, or ``None``."""
    lib = _find_mkl_rt()
    if lib is None:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                from pypardiso.pardiso_wrapper import PyPardisoSolver  # optional dependency (its import searches the whole prefix: slow)
                lib = PyPardisoSolver().libmkl
        except Exception:  # ImportError, OSError: no MKL on this machine
            return None
    try:
        fn, init = lib.pardiso, lib.pardisoinit
    except AttributeError:  # a library named like mkl_rt without PARDISO
        return None
    i32p = ctypes.POINTER(ctypes.c_int32)
    fn.argtypes = [ctypes.POINTER(ctypes.c_int64), i32p, i32p, i32p, i32p, i32p,
                   ctypes.c_void_p, i32p, i32p, i32p, i32p, i32p, i32p,
                   ctypes.c_void_p, ctypes.c_void_p, i32p]
    fn.restype = None
    init.argtypes = [ctypes.POINTER(ctypes.c_int64), i32p, i32p]
    init.restype = None
    return fn, init, lib


def mkl_threads() -> int | None:
    """MKL's maximum thread count (``MKL_NUM_THREADS``), if it can be queried."""
    lib = mkl_pardiso()
    try:
        f = lib[2].MKL_Get_Max_Threads
        f.restype = ctypes.c_int
        return int(f())
    except Exception:  # pragma: no cover
        return None


_PARDISO_ERRORS = {
    -1: "input inconsistent",
    -2: "not enough memory",
    -3: "reordering problem",
    -4: "zero pivot (the matrix is singular)",
    -5: "unclassified internal error",
    -6: "reordering failed",
    -7: "diagonal matrix is singular",
    -8: "32-bit integer overflow",
    -9: "not enough memory for out-of-core",
    -10: "error opening out-of-core files",
    -11: "read/write error with out-of-core files",
}


class PardisoFactorization(Factorization):
    """A PARDISO factorisation (see the module documentation); made by :func:`crackkit.linalg.factorize`."""

    backend = "pardiso"

    def __init__(self, A: sp.csr_matrix, symmetric: bool, check: bool | str, upper: bool = False):
        super().__init__(A, symmetric, check, upper)
        self._fn, self._init, _ = mkl_pardiso()
        self.mtype = -2 if symmetric else 11
        self._pt = np.zeros(64, dtype=np.int64)
        self._iparm = np.zeros(64, dtype=np.int32)
        self._alive = False
        self._gather: np.ndarray | None = None
        #: perturbed pivots of the last full analysis (a reuse that perturbs more is analysed again)
        self._analysis_perturbed = 0
        self._refactor(A, False)
        # check="auto": a numerically singular matrix has round-off pivots, which
        # PARDISO perturbs (|pivot| < 1e-8 ||A||, iparm[9] = 8) and counts; without
        # any, the matrix is regular and the probe would only confirm it
        if self._probe_wanted(reused=False):
            self.info["probed"] = True
            self._probe(self._probe_operand(A))

    def _initialise(self) -> None:
        """A fresh handle (``pt`` zeroed by pardisoinit) and our ``iparm`` settings."""
        i32 = ctypes.c_int32
        self._pt[:] = 0
        self._iparm[:] = 0
        self._init(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                   ctypes.byref(i32(self.mtype)),
                   self._iparm.ctypes.data_as(ctypes.POINTER(i32)))
        self._iparm[0] = 1        # iparm supplied (defaults from pardisoinit)
        self._iparm[34] = 1       # zero-based indexing: pass scipy's arrays as they are
        self._iparm[17] = -1      # report nnz of the factor
        # no iterative refinement unless pivots were perturbed (pardisoinit's 2
        # steps per solve triple the solve time for no accuracy gain on FE
        # stiffness matrices; measured in benchmarks/)
        self._iparm[7] = 0

    def _values_in_analysis(self) -> bool:
        """The analysis took scaling / matching from the values (mtype 11's defaults), not the pattern only."""
        return bool(self._iparm[10] != 0 or self._iparm[12] != 0)

    def _refactor(self, A: sp.csr_matrix, same_pattern: bool) -> None:
        t0 = time.perf_counter()
        reuse = bool(same_pattern and self._alive)
        if reuse:
            # same pattern: new values into the arrays PARDISO knows, numerical factorisation only
            if self._gather is not None:
                np.take(A.data, self._gather, out=self._a)
            elif self.symmetric and not self.upper:
                self._a[:] = upper_with_diagonal(A).data
            else:
                self._a[:] = A.data
            phase = 22
        else:
            self.close()                       # the old handle's memory, if any (exactly once)
            self._initialise()
            M = upper_with_diagonal(A) if self.symmetric and not self.upper else A
            if M.nnz >= np.iinfo(np.int32).max:
                raise SolverError(f"pardiso: nnz={M.nnz} exceeds the 32-bit interface; "
                                  "use backend='superlu'")
            # keep the arrays PARDISO points to alive (it may use them in the solve
            # phase for iterative refinement, and phase 22 reads the same ia/ja)
            self._a = np.array(M.data, dtype=np.float64)
            self._ia = np.ascontiguousarray(M.indptr, dtype=np.int32)
            self._ja = np.ascontiguousarray(M.indices, dtype=np.int32)
            self._gather = upper_gather(A) if self.symmetric and not self.upper else None
            self._remember_pattern(A)
            self._alive = True
            phase = 12
        t1 = time.perf_counter()
        self._call(phase, np.zeros(1), np.zeros(1), 1)
        if reuse and self._values_in_analysis() and self._iparm[13] > self._analysis_perturbed:
            # the scaling and matching of the last analysis, taken from other values, no longer serve
            # these (pivots perturbed that the analysis of this matrix may avoid): analyse it afresh
            self.info["stale_matchings"] = self.info.get("stale_matchings", 0) + 1
            self.close()
            self._refactor(A, False)
            return
        if not reuse:
            self._analysis_perturbed = int(self._iparm[13])
        t2 = time.perf_counter()
        self.info["factor_seconds"] = t2 - t0
        self.info["pardiso_seconds"] = t2 - t1       # phase 12 (analysis + factorisation) or 22 alone
        self.info["analysis_reused"] = reuse
        self.info["analyses" if not reuse else "refactorizations"] += 1
        ip = self._iparm
        self.info.update(
            mtype=self.mtype,
            nnz_factor=int(ip[17]),
            perturbed_pivots=int(ip[13]),
            peak_memory_mb=max(int(ip[14]), int(ip[15]) + int(ip[16])) / 1024.0,
            threads=mkl_threads(),
        )
        if self.symmetric:
            self.info["inertia"] = (int(ip[21]), int(ip[22]))

    def _perturbed(self) -> int | None:
        return int(self._iparm[13])

    def _probe_operand(self, A: sp.csr_matrix) -> Any:
        return SymmetricFromUpper(A) if self.upper else A

    def _call(self, phase: int, b: np.ndarray, x: np.ndarray, nrhs: int) -> None:
        i32 = ctypes.c_int32
        i32p = ctypes.POINTER(i32)
        err = i32(0)
        self._fn(self._pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)),
                 ctypes.byref(i32(1)), ctypes.byref(i32(1)), ctypes.byref(i32(self.mtype)),
                 ctypes.byref(i32(phase)), ctypes.byref(i32(self.n)),
                 self._a.ctypes.data, self._ia.ctypes.data_as(i32p),
                 self._ja.ctypes.data_as(i32p), None, ctypes.byref(i32(nrhs)),
                 self._iparm.ctypes.data_as(i32p), ctypes.byref(i32(0)),
                 b.ctypes.data, x.ctypes.data, ctypes.byref(err))
        if err.value != 0:
            code = int(err.value)
            what = _PARDISO_ERRORS.get(code, "unknown error")
            if phase > 0:
                self.close()
            raise SolverError(f"pardiso (mtype {self.mtype}) failed in phase {phase} "
                              f"with error {code}: {what} (n={self.n})")

    def _solve(self, b: np.ndarray) -> np.ndarray:
        if not self._alive:
            raise SolverError("pardiso: the factorisation was closed")
        bf = np.asfortranarray(b)
        x = np.empty_like(bf, order="F")
        nrhs = 1 if b.ndim == 1 else b.shape[1]
        self._call(33, bf, x, nrhs)
        return x

    def close(self) -> None:
        if getattr(self, "_alive", False):
            self._alive = False
            try:
                self._call(-1, np.zeros(1), np.zeros(1), 1)
            except Exception:  # pragma: no cover - nothing sensible to do
                pass
            self._a = self._ia = self._ja = None

    def __del__(self) -> None:
        self.close()
