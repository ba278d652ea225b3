"""The linear algebra of one Newton: the free-DOF reduction and the kept, refactorised factorisation.

:class:`Reducer` gathers the free-DOF block of CSR tangents that share one
sparsity pattern by one cached index map. :class:`KeptFactorization` keeps one
:class:`~crackkit.linalg.Factorization` across iterations and
increments and calls its :meth:`~crackkit.linalg.Factorization.refactor`,
so PARDISO computes the ordering and symbolic analysis once per sparsity
pattern and only the numerical factorisation afterwards (a changed pattern,
e.g. contact pairs becoming active, is detected by ``refactor`` and analysed
again; :class:`PatternUnion` keeps such a pattern still by embedding each matrix in the union of
the patterns seen).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError
from ..linalg import Factorization, factorize
from ..linalg.storage import as_csr, same_pattern

__all__ = ["Reducer", "PatternUnion", "KeptFactorization"]


class Reducer:
    """Free-DOF submatrix of CSR matrices sharing one sparsity pattern, by a cached gather.

    Parameters
    ----------
    free : ndarray of int
        The free DOFs (sorted).
    n : int
        Size of the full matrices.
    """

    def __init__(self, free: np.ndarray, n: int) -> None:
        self.free = free
        self.n = n
        self.map = -np.ones(n, dtype=np.int64)
        self.map[free] = np.arange(free.size)
        self._indptr = self._indices = self._select = None
        self._pattern_ref: tuple | None = None

    def reduce(self, K: Any) -> sp.csr_matrix:
        """The free-DOF block ``K[free][:, free]`` (one gather of the data once the pattern is known)."""
        K = K.tocsr() if not sp.isspmatrix_csr(K) else K
        if K.shape != (self.n, self.n):
            raise ParameterError("K", K.shape, f"a square matrix of size {self.n}")
        if not K.has_sorted_indices:
            K = K.sorted_indices()
        if not same_pattern(K, self._pattern_ref):
            rows = np.repeat(np.arange(self.n), np.diff(K.indptr))
            rm = self.map[rows]
            cm = self.map[K.indices]
            sel = np.flatnonzero((rm >= 0) & (cm >= 0))
            counts = np.bincount(rm[sel], minlength=self.free.size)
            self._indptr = np.concatenate([[0], np.cumsum(counts)]).astype(K.indptr.dtype)
            self._indices = cm[sel].astype(K.indices.dtype)
            self._select = sel
            self._pattern_ref = (K.indptr.copy(), K.indices.copy())
        m = self.free.size
        return sp.csr_matrix((K.data[self._select], self._indices, self._indptr), shape=(m, m))


class PatternUnion:
    """A sparsity pattern that holds every pattern seen since it was last reset: matrices embedded in it.

    A tangent whose pattern changes a little from one Newton iteration to the next (contact points
    coming into contact, changing master facet) would need a fresh ordering and symbolic analysis each
    time; embedded (explicit zeros where it has no entry) in the union of the patterns seen, it keeps
    one pattern, and the factorisation only its numerical phase, while the union stops growing.

    Parameters
    ----------
    slack : float
        The union is reset to the new matrix's pattern when it would hold more than ``1 + slack``
        times that matrix's entries (the zeros cost fill and time): a pattern that changed much
        (a remesh) starts a new union.

    Attributes
    ----------
    stats : dict
        ``embedded`` (the union held the matrix), ``grown`` (it took new entries), ``reset``
        (it restarted from the matrix's pattern, the first time included).
    """

    def __init__(self, slack: float = 0.05) -> None:
        self.slack = float(slack)
        self._keys: np.ndarray | None = None     # sorted row * n + column of the union
        self._indptr = self._indices = None
        self._n = -1
        #: the pattern of the last matrix embedded and its entries' places in the union
        self._last: tuple | None = None
        self.stats = {"embedded": 0, "grown": 0, "reset": 0}

    @staticmethod
    def _entry_keys(A: sp.csr_matrix) -> np.ndarray:
        rows = np.repeat(np.arange(A.shape[0], dtype=np.int64), np.diff(A.indptr))
        return rows * A.shape[0] + A.indices.astype(np.int64)

    def _take(self, keys: np.ndarray, n: int) -> None:
        self._keys, self._n = keys, n
        rows = keys // n
        self._indices = (keys - rows * n).astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=n))]).astype(np.int32)

    def embed(self, A: sp.csr_matrix) -> sp.csr_matrix:
        """``A`` (canonical CSR) in the union's pattern, the union grown (or reset) to hold it."""
        if self._n == A.shape[0] and same_pattern(A, self._last):
            # the pattern of the last matrix (most Newton iterations): its places in the union are known
            pos = self._last[2]
            self.stats["embedded"] += 1
        else:
            pos = self._places(A)
            if pos is None:
                return A
            self._last = (A.indptr.copy(), A.indices.copy(), pos)
        data = np.zeros(self._keys.size)
        data[pos] = A.data
        return sp.csr_matrix((data, self._indices, self._indptr), shape=A.shape)

    def _places(self, A: sp.csr_matrix) -> np.ndarray | None:
        """The places of ``A``'s entries in the union, grown to hold them; None when it was reset to ``A``."""
        n = A.shape[0]
        self._last = None
        keys = self._entry_keys(A)
        if self._keys is None or self._n != n:
            self._take(keys, n)
            self.stats["reset"] += 1
            return None
        pos = np.searchsorted(self._keys, keys)
        inside = pos < self._keys.size
        inside[inside] = self._keys[pos[inside]] == keys[inside]
        # the new entries (sorted, as ``keys`` is) go in at their places: one O(nnz) insert, no sort
        union = self._keys if inside.all() else np.insert(self._keys, pos[~inside], keys[~inside])
        if union.size > (1.0 + self.slack) * keys.size:
            self._take(keys, n)
            self.stats["reset"] += 1
            return None
        if union is not self._keys:
            self._take(union, n)
            self.stats["grown"] += 1
            return np.searchsorted(self._keys, keys)
        self.stats["embedded"] += 1
        return pos


class KeptFactorization:
    """One factorisation kept across Newton iterations and increments, refactorised in place.

    Parameters
    ----------
    reuse : bool
        Refactorise the kept factorisation (reusing the ordering and symbolic
        analysis of an unchanged pattern); False: a fresh factorisation each time.
    union : bool
        Embed each matrix in the union of the patterns seen (:class:`PatternUnion`), so that a
        pattern that changes a little (contact) keeps the analysis; only with ``reuse``.

    Attributes
    ----------
    stats : dict
        ``factorizations`` = ``analyses`` (ordering, symbolic and numerical) +
        ``refactorizations`` (numerical only).
    """

    def __init__(self, reuse: bool = True, union: bool = True) -> None:
        self.reuse = bool(reuse)
        self.stats = {"factorizations": 0, "analyses": 0, "refactorizations": 0}
        self._fac: Factorization | None = None
        self._key: tuple | None = None
        #: the union of the patterns seen (None with ``union=False``)
        self.union: PatternUnion | None = PatternUnion() if union else None

    def factor(self, A: Any, *, backend: str = "auto", symmetric: bool = True, check: bool = True) -> Factorization:
        """The factorised ``A``; refactorises the kept one when the settings match.

        The previous factorisation must not be used afterwards (with reuse it is
        the same object, overwritten; without, it is closed). On a
        :class:`~crackkit.errors.SolverError` nothing is kept.
        """
        self.stats["factorizations"] += 1
        key = (backend, bool(symmetric), bool(check))
        fac, self._fac = self._fac, None
        if fac is not None and (not self.reuse or key != self._key or fac.shape != A.shape):
            fac.close()
            fac = None
        if self.reuse and self.union is not None and sp.issparse(A):
            A = self.union.embed(as_csr(A))
        if fac is None:
            fac = factorize(A, backend=backend, symmetric=symmetric, check=check)
        else:
            fac.refactor(A)                      # closes itself if it raises
        self.stats["refactorizations" if fac.info.get("analysis_reused") else "analyses"] += 1
        self._fac, self._key = fac, key
        return fac

    @property
    def current(self) -> Factorization | None:
        """The kept factorisation (None before the first and after :meth:`close`)."""
        return self._fac

    def close(self) -> None:
        """Release the kept factorisation (if any); the object stays usable."""
        fac, self._fac = self._fac, None
        if fac is not None:
            fac.close()
