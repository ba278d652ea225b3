"""Sparse storage for the factorisations: checked CSR input and upper triangles.

PARDISO's symmetric types read only the upper triangle of a matrix, with
every diagonal entry present in the structure (even where it is zero);
SuperLU and the singularity probe need the full matrix or its products.
These helpers convert between the two forms without forming more than is
needed:

* :func:`as_csr` checks and converts the input of :func:`~crackkit.linalg.factorize`;
* :func:`upper_with_diagonal` and :func:`upper_gather` extract the upper
  triangle of a full CSR matrix (the latter as positions, so that a
  refactorisation with the same pattern is one gather);
* :func:`check_upper`, :func:`full_from_upper` and :class:`SymmetricFromUpper`
  work on a given upper triangle (``factorize(U, upper=True)``).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError, SolverError

__all__ = ["as_csr", "same_pattern", "upper_with_diagonal", "upper_gather", "check_upper", "full_from_upper",
           "SymmetricFromUpper"]


def as_csr(A: Any) -> sp.csr_matrix:
    """``A`` as a canonical float64 CSR matrix, checked for what a factorisation needs.

    Parameters
    ----------
    A : sparse matrix or array_like
        A square real matrix.

    Returns
    -------
    scipy.sparse.csr_matrix
        Canonical (sorted, no duplicates), float64; ``A`` itself when it
        already is one.

    Raises
    ------
    ParameterError
        Not a non-empty square real 2D matrix (key ``A``).
    SolverError
        Non-finite entries, or an empty row (a singular matrix).
    """
    if sp.issparse(A):
        A = sp.csr_matrix(A)
    else:
        arr = np.asarray(A)
        if arr.ndim != 2:
            raise ParameterError("A", f"array of shape {arr.shape}", "a square 2D matrix")
        A = sp.csr_matrix(arr)
    if A.shape[0] != A.shape[1] or A.shape[0] == 0:
        raise ParameterError("A", f"matrix of shape {A.shape}", "a non-empty square matrix")
    if np.iscomplexobj(A.data):
        raise ParameterError("A", f"dtype {A.dtype}", "a real matrix")
    if A.dtype != np.float64:
        A = A.astype(np.float64)
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()
    if not np.all(np.isfinite(A.data)):
        raise SolverError("the matrix has non-finite (inf/nan) entries")
    empty = np.flatnonzero(np.diff(A.indptr) == 0)
    if empty.size:
        raise SolverError(f"the matrix is singular: {empty.size} empty row(s), "
                          f"first at index {empty[0]} (an unconstrained or unused DOF?)")
    return A


def same_pattern(A: sp.csr_matrix, ref: tuple | None) -> bool:
    """Whether canonical CSR ``A`` has the pattern ``ref = (indptr, indices, ...)`` (False for ``None``).

    Further entries of ``ref`` (what a caller keeps with the pattern) are ignored.
    """
    if ref is None:
        return False
    indptr, indices = ref[0], ref[1]
    if A.indptr is indptr and A.indices is indices:
        return True
    return (A.indptr.shape == indptr.shape and A.indices.shape == indices.shape
            and np.array_equal(A.indptr, indptr) and np.array_equal(A.indices, indices))


def upper_with_diagonal(A: sp.csr_matrix) -> sp.csr_matrix:
    """Upper triangle of canonical CSR ``A`` with every diagonal entry stored.

    Parameters
    ----------
    A : scipy.sparse.csr_matrix
        A square matrix in canonical form.

    Returns
    -------
    scipy.sparse.csr_matrix
        The entries of ``A`` on and above the diagonal, canonical; a
        diagonal entry missing from ``A``'s structure is inserted as an
        explicit zero (PARDISO's symmetric types need the diagonal in the
        structure).
    """
    n = A.shape[0]
    rows = np.repeat(np.arange(n, dtype=A.indices.dtype), np.diff(A.indptr))
    keep = A.indices >= rows
    counts = np.bincount(rows[keep], minlength=n)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(counts, out=indptr[1:])
    indices = A.indices[keep]
    data = A.data[keep]
    first = indptr[:-1]
    has_diag = np.zeros(n, dtype=bool)
    nonempty = counts > 0
    has_diag[nonempty] = indices[first[nonempty]] == np.flatnonzero(nonempty)
    if not has_diag.all():
        missing = np.flatnonzero(~has_diag)
        r = np.concatenate([rows[keep], missing])
        c = np.concatenate([indices, missing.astype(indices.dtype)])
        d = np.concatenate([data, np.zeros(missing.size)])
        U = sp.csr_matrix((d, (r, c)), shape=A.shape)
        U.sum_duplicates()
        return U
    U = sp.csr_matrix((data, indices, indptr.astype(A.indptr.dtype)), shape=A.shape)
    U.has_sorted_indices = True
    return U


def upper_gather(A: sp.csr_matrix) -> np.ndarray | None:
    """Positions in ``A.data`` of the data of :func:`upper_with_diagonal` ``(A)``, in its order.

    Parameters
    ----------
    A : scipy.sparse.csr_matrix
        A square matrix in canonical form.

    Returns
    -------
    ndarray of int or None
        ``upper_with_diagonal(A).data == A.data[positions]``; None when ``A``
        lacks a diagonal entry (the upper triangle then gets inserted zeros,
        and is rebuilt on every refactorisation instead).
    """
    n = A.shape[0]
    rows = np.repeat(np.arange(n, dtype=A.indices.dtype), np.diff(A.indptr))
    keep = np.flatnonzero(A.indices >= rows)
    first = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows[keep], minlength=n), out=first[1:])
    nonempty = first[1:] > first[:-1]
    if not nonempty.all() or not np.array_equal(A.indices[keep[first[:-1]]], np.arange(n)):
        return None
    return keep


def check_upper(U: sp.csr_matrix) -> None:
    """Raise unless canonical CSR ``U`` is an upper triangle with every diagonal entry stored.

    Raises
    ------
    ParameterError
        Entries below the diagonal or a missing diagonal entry (key ``A``).
    """
    n = U.shape[0]
    first = U.indptr[:-1]
    if not np.array_equal(U.indices[first], np.arange(n, dtype=U.indices.dtype)):
        raise ParameterError("A", "a matrix with entries below the diagonal or missing diagonal entries",
                             "with upper=True, the upper triangle with every diagonal entry stored")


def full_from_upper(U: sp.csr_matrix) -> sp.csr_matrix:
    """The symmetric matrix ``U + U^T - diag(U)`` (canonical CSR) of its upper triangle ``U``."""
    A = (U + sp.triu(U, k=1, format="csr").T).tocsr()
    A.sum_duplicates()
    A.sort_indices()
    return A


class SymmetricFromUpper:
    """``A @ x`` and ``||A||_inf`` of the symmetric matrix whose upper triangle is ``U``.

    Parameters
    ----------
    U : scipy.sparse.csr_matrix
        Upper triangle with every diagonal entry stored (:func:`check_upper`).
    """

    def __init__(self, U: sp.csr_matrix):
        self.U = U
        self.diag = U.data[U.indptr[:-1]]              # the first entry of every row
        self.shape = U.shape

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        U = self.U
        return U @ x + U.T @ x - (self.diag * x.T).T

    def inf_norm(self) -> float:
        """The infinity norm (largest absolute row sum) of the full matrix."""
        U = self.U
        a = np.abs(U.data)
        rows = np.add.reduceat(a, U.indptr[:-1])
        cols = np.bincount(U.indices, weights=a, minlength=U.shape[0])
        return float((rows + cols - np.abs(self.diag)).max())
