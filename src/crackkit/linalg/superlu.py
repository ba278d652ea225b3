"""The SuperLU back-end (``backend="superlu"``): :func:`scipy.sparse.linalg.splu`.

For symmetric matrices :func:`~scipy.sparse.linalg.splu` is called with
``permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0`` and ``SymmetricMode`` (a
symmetric ordering and diagonal pivots; several times faster than the default
COLAMD ordering on FE stiffness matrices, figures in ``benchmarks/README.md``);
non-symmetric matrices use the defaults. An upper triangle
(``factorize(U, upper=True)``) is expanded to the full matrix first. SuperLU
takes no precomputed column permutation, so every factorisation, a
refactorisation included, is a full one; it reports no perturbed pivots, so
it is always probed (unless ``check=False``).
"""
from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .factorization import Factorization
from .storage import full_from_upper

__all__ = ["SuperLUFactorization"]


class SuperLUFactorization(Factorization):
    """A SuperLU factorisation (see the module documentation); made by :func:`crackkit.linalg.factorize`."""

    backend = "superlu"

    def __init__(self, A: sp.csr_matrix, symmetric: bool, check: bool | str, upper: bool = False):
        super().__init__(A, symmetric, check, upper)
        self._lu = None
        self._refactor(A, False)
        if check:  # True or "auto": SuperLU reports no perturbed pivots, so always probe
            self.info["probed"] = True
            self._probe(self._probe_operand(A))

    def _refactor(self, A: sp.csr_matrix, same_pattern: bool) -> None:
        # splu takes no precomputed column permutation: every factorisation is a full one
        t0 = time.perf_counter()
        self._remember_pattern(A)
        F = full_from_upper(A) if self.upper else A
        if self.symmetric:
            opts = dict(permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                        options={"SymmetricMode": True})
        else:
            opts = {}
        # (diag_pivot_thresh=0 still pivots off the diagonal when a diagonal
        # entry is zero, so symmetric indefinite matrices are handled)
        self._lu = None
        try:
            self._lu = spla.splu(F.tocsc(), **opts)
        except RuntimeError as exc:
            raise SolverError(f"superlu: the matrix (n={self.n}) is singular: {exc}") from None
        except MemoryError:
            raise SolverError(f"superlu: out of memory factorising n={self.n}, "
                              f"nnz={F.nnz}") from None
        self.info["factor_seconds"] = time.perf_counter() - t0
        self.info["nnz_factor"] = int(self._lu.nnz)
        self.info["ordering"] = opts.get("permc_spec", "COLAMD")
        self.info["analysis_reused"] = False
        self.info["analyses"] += 1

    def _probe_operand(self, A: sp.csr_matrix) -> Any:
        return full_from_upper(A) if self.upper else A

    def _solve(self, b: np.ndarray) -> np.ndarray:
        if self._lu is None:
            raise SolverError("superlu: the factorisation was closed")
        return self._lu.solve(b)

    def close(self) -> None:
        self._lu = None
