"""Linear solves with prescribed DOFs: the elimination in place in the upper triangle.

The prescribed DOFs stay in the system. Their rows and columns of the upper triangle ``U`` of the
symmetric matrix ``A`` are zeroed in place (a mask over the stored entries; the pattern is kept),
their diagonal entries keep ``A``'s values ``d`` (so the pivots keep the matrix' scale) and their
right-hand sides become ``d * values``; the coupling ``A[free, fixed] @ values`` moves to the
right-hand side. There is no ``K[free][:, free]`` copy and no triangle extraction: ``U`` is what
PARDISO's symmetric types factorise. The factorisation runs with ``check="auto"`` (PARDISO: a
singularity probe only if pivots were perturbed, which a body not held against rigid motion
always produces; SuperLU: always probed), so a floating body raises :class:`SolverError`.

* :func:`solve_upper`: one solve on an upper triangle, which it modifies (the linear path of
  :mod:`crackkit.fracture.lefm`);
* :func:`solve_linear` and :class:`ConstrainedSolver`: from a full symmetric matrix (not
  modified), the factorisation kept for further loads and prescribed values;
* :func:`reactions`: ``K u - f`` at the supports.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError, SolverError
from ..linalg import Factorization, factorize
from ..linalg.storage import upper_with_diagonal

__all__ = ["solve_upper", "solve_linear", "ConstrainedSolver", "reactions"]


def _index_array(key: str, idx: Any, N: int) -> np.ndarray:
    a = np.asarray(idx if idx is not None else [], dtype=np.int64).ravel()
    if a.size and (a.min() < 0 or a.max() >= N):
        raise ParameterError(key, f"indices in [{a.min()}, {a.max()}]", f"indices in [0, {N})")
    return a


def _coupling(U: sp.csr_matrix, diag: np.ndarray, u0: np.ndarray) -> np.ndarray:
    """``A @ u0`` for the symmetric ``A`` of upper triangle ``U`` (diagonal ``diag``)."""
    d = diag if u0.ndim == 1 else diag[:, None]
    return U @ u0 + U.T @ u0 - d * u0


def _fixed_mask(U: sp.csr_matrix, isfixed: np.ndarray) -> np.ndarray:
    """The stored entries of ``U`` in a fixed row or a fixed column."""
    mask = np.repeat(isfixed, np.diff(U.indptr))     # entries of fixed rows
    mask |= isfixed[U.indices]                       # ... and of fixed columns
    return mask


def _eliminate(U: sp.csr_matrix, fixed: np.ndarray) -> np.ndarray:
    """Zero the rows and columns of ``fixed`` in ``U`` in place, keeping their diagonal.

    ``U`` stores every diagonal entry first in its row. Returns the diagonal values ``d`` the
    fixed rows keep (``A``'s, or the largest ``|A_ii|`` where ``A_ii <= 0``), one per entry of
    ``fixed``.
    """
    N = U.shape[0]
    first = U.indptr[:-1]
    diag = U.data[first]
    d = diag[fixed].copy()
    bad = ~(d > 0)
    if np.any(bad):
        scale = float(np.abs(diag).max()) or 1.0
        d[bad] = scale
    isfixed = np.zeros(N, dtype=bool)
    isfixed[fixed] = True
    U.data[_fixed_mask(U, isfixed)] = 0.0
    U.data[first[fixed]] = d
    return d


def solve_upper(U: sp.csr_matrix, f: np.ndarray, fixed: Any, values: Any,
                backend: str | None = "auto") -> tuple[np.ndarray, str]:
    """Solve ``A u = f``, ``u[fixed] = values``, ``A`` symmetric with upper triangle ``U``.

    Parameters
    ----------
    U : scipy.sparse.csr_matrix
        Upper triangle of ``A``, canonical, every diagonal entry stored (as
        :meth:`crackkit.fem.elasticity.ElasticityAssembler.upper_stiffness` gives it). Modified
        in place: the prescribed DOFs are eliminated in it (see the module docstring).
    f : ndarray
        ``(N,)`` load; its entries at prescribed DOFs are ignored.
    fixed : array_like of int
        Prescribed DOFs (duplicates allowed: the last value wins).
    values : float or array_like
        One value per entry of ``fixed``, or a scalar.
    backend : str, optional
        See :func:`crackkit.linalg.factorize`.

    Returns
    -------
    u : ndarray
        ``(N,)``.
    backend : str
        The back-end that factorised.

    Raises
    ------
    SolverError
        ``A`` with the prescribed DOFs eliminated is singular (a floating body) or the solution
        is not finite.
    """
    N = U.shape[0]
    fixed = np.asarray(fixed, dtype=np.int64).ravel()
    values = np.broadcast_to(np.asarray(values, dtype=float), fixed.shape)
    f = np.asarray(f, dtype=float)
    rhs = f.copy()
    if fixed.size:
        if np.any(values != 0.0):
            u0 = np.zeros(N)
            u0[fixed] = values
            rhs -= _coupling(U, U.data[U.indptr[:-1]], u0)
        d = _eliminate(U, fixed)
        rhs[fixed] = d * values
    fac = factorize(U, backend=backend, upper=True, check="auto")
    try:
        u = fac.solve(rhs)
    finally:
        fac.close()
    u[fixed] = values
    if not np.all(np.isfinite(u)):
        raise SolverError("the linear solve returned non-finite values; is the body held against rigid motion?")
    return u, fac.backend


class ConstrainedSolver:
    """A symmetric system with prescribed DOFs eliminated in place, factorised once.

    Parameters
    ----------
    K : sparse matrix
        ``(N, N)`` symmetric matrix (not modified).
    fixed : array_like of int
        Prescribed DOFs (sorted and made unique).
    backend : str, optional
        See :func:`crackkit.linalg.factorize`.

    Attributes
    ----------
    free, fixed : ndarray
        Free and prescribed DOF indices.
    factorization : Factorization
        Factorisation of the upper triangle of ``K`` with ``fixed`` eliminated.
    """

    def __init__(self, K: sp.spmatrix, fixed: Any, backend: str | None = "auto"):
        K = sp.csr_matrix(K)
        if not K.has_canonical_format:
            K = K.copy()
            K.sum_duplicates()
        self.N = K.shape[0]
        self.fixed = np.unique(_index_array("fixed", fixed, self.N))
        isfixed = np.zeros(self.N, dtype=bool)
        isfixed[self.fixed] = True
        self.free = np.flatnonzero(~isfixed)
        U = upper_with_diagonal(K)                      # new arrays: K is not modified
        mask = _fixed_mask(U, isfixed)
        rows = np.repeat(np.arange(self.N), np.diff(U.indptr))
        #: the entries the elimination removes: the coupling to the prescribed values
        self._coupling = sp.csr_matrix((U.data[mask], (rows[mask], U.indices[mask])), shape=U.shape)
        self._coupling_diag = self._coupling.diagonal()
        self._d = _eliminate(U, self.fixed)
        self.factorization: Factorization = factorize(U, backend=backend, upper=True, check="auto")

    @property
    def backend(self) -> str:
        """The back-end that factorised."""
        return self.factorization.backend

    @property
    def info(self) -> dict:
        """The factorisation's diagnostics (:attr:`Factorization.info`)."""
        return self.factorization.info

    def close(self) -> None:
        """Release the factorisation."""
        self.factorization.close()

    def solve(self, f: np.ndarray, fixed_values: Any = 0.0) -> np.ndarray:
        """Full displacement(s) for load(s) ``f`` (N,) or (N, k) and prescribed values.

        Parameters
        ----------
        f : ndarray
            ``(N,)`` or ``(N, k)``; the entries at prescribed DOFs are ignored.
        fixed_values : float or array_like
            A scalar, ``(nfixed,)`` (matching the sorted ``fixed`` DOFs) or ``(nfixed, k)``.

        Returns
        -------
        ndarray
            Same shape as ``f``.
        """
        f = np.asarray(f, dtype=float)
        if f.shape[0] != self.N or f.ndim not in (1, 2):
            raise ParameterError("f", f"array of shape {f.shape}",
                                 f"shape ({self.N},) or ({self.N}, k)")
        shape_D = (self.fixed.size,) + f.shape[1:]
        uD = np.asarray(fixed_values, dtype=float)
        if uD.ndim == 0:
            uD = np.full(shape_D, float(uD))
        elif uD.shape == (self.fixed.size,) and f.ndim == 2:
            uD = np.repeat(uD[:, None], f.shape[1], axis=1)
        elif uD.shape != shape_D:
            raise ParameterError("fixed_values", f"array of shape {uD.shape}",
                                 f"a scalar or shape {shape_D} (sorted unique fixed DOFs)")
        rhs = f.copy()
        if self.fixed.size:
            u0 = np.zeros(f.shape)
            u0[self.fixed] = uD
            rhs -= _coupling(self._coupling, self._coupling_diag, u0)
            rhs[self.fixed] = (self._d if f.ndim == 1 else self._d[:, None]) * uD
        u = self.factorization.solve(rhs)
        u[self.fixed] = uD
        return u


def solve_linear(K: sp.spmatrix, f: np.ndarray, fixed_dofs: Any = None,
                 fixed_values: Any = 0.0, backend: str | None = "auto"
                 ) -> tuple[np.ndarray, ConstrainedSolver]:
    """Solve ``K u = f`` with prescribed DOFs ``u[fixed_dofs] = fixed_values``.

    Parameters
    ----------
    K : sparse matrix
        ``(N, N)`` symmetric system matrix (not modified).
    f : ndarray
        ``(N,)`` or ``(N, k)`` load(s); the entries at fixed DOFs are ignored.
    fixed_dofs : array_like of int, optional
        Prescribed DOFs (duplicates allowed; they are sorted and made unique).
    fixed_values : float or array_like
        A scalar, or one value per entry of ``fixed_dofs`` (in the given
        order; for duplicates the last value wins).
    backend : str, optional
        Solver back-end (see :func:`crackkit.linalg.factorize`).

    Returns
    -------
    u : ndarray
        Full solution, same shape as ``f``.
    solver : ConstrainedSolver
        Holds the factorisation; ``solver.solve(f2, fixed_values2)`` reuses it.

    Raises
    ------
    SolverError
        If the system with the prescribed DOFs eliminated is singular (e.g. insufficient
        supports).
    """
    N = K.shape[0]
    fixed = _index_array("fixed_dofs", fixed_dofs, N)
    f = np.asarray(f, dtype=float)
    if np.ndim(fixed_values) == 0:
        vals: Any = float(fixed_values)
    else:
        v = np.asarray(fixed_values, dtype=float)
        if v.shape[0] != fixed.size:
            raise ParameterError("fixed_values", f"array of shape {v.shape}",
                                 f"a scalar or {fixed.size} values (one per fixed DOF)")
        full = np.zeros((N,) + v.shape[1:])
        full[fixed] = v
        vals = full[np.unique(fixed)]
    solver = ConstrainedSolver(K, fixed, backend)
    return solver.solve(f, vals), solver


def reactions(K: sp.spmatrix, u: np.ndarray, f: np.ndarray | None = None,
              dofs: Any = None) -> np.ndarray:
    """Reaction forces ``r = K u - f`` at ``dofs`` (all DOFs if ``None``).

    Summing the result over the x (y) DOFs of a support gives its resultant.
    """
    r = K @ np.asarray(u, dtype=float)
    if f is not None:
        r = r - np.asarray(f, dtype=float)
    if dofs is None:
        return r
    return r[_index_array("dofs", dofs, K.shape[0])]
