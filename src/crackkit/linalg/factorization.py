"""What a factorisation is: solves, refactorisation with a reused analysis, the singularity probe.

:class:`Factorization` is the interface every back-end implements
(:class:`~crackkit.linalg.superlu.SuperLUFactorization`,
:class:`~crackkit.linalg.pardiso.PardisoFactorization`); it is made by
:func:`crackkit.linalg.factorize`. Its :meth:`~Factorization.solve` can be
called for any number of right-hand sides without refactoring.

Singular matrices
-----------------
Singular matrices raise :class:`crackkit.errors.SolverError`: exactly singular
factors are reported by the back-ends, numerically singular ones (e.g. an
elastic body with missing supports, whose rigid-body modes give round-off
pivots) are caught by a probe solve with a pseudo-random right-hand side
after factorising (``check=True``, the default; it costs two extra solves
and matrix-vector products, see :meth:`Factorization._probe`). With
``check="auto"`` PARDISO's own diagnostics decide: the probe runs only if
pivots were perturbed (a numerically singular matrix always has round-off
pivots, which PARDISO perturbs), so a regular matrix costs nothing extra;
SuperLU, which reports no such count, is always probed.

Refactorisation
---------------
:meth:`Factorization.refactor` factorises a new matrix in the same object.
When its sparsity pattern (``indptr``/``indices``) is that of the last
factorised matrix, PARDISO keeps its handle and runs only the numerical
factorisation (phase 22) on the fill-reducing ordering and symbolic analysis
of the first one (phase 11); a changed pattern (or shape) is detected and
gets the full analysis again. Phase 22 takes a fraction of the time of a fresh
analysis plus factorisation (figures in ``benchmarks/README.md``,
"Refactorisation in Newton iterations"). The analysis is reused only where it
depends on the pattern alone: for ``mtype=-2`` (no matching or scaling);
``mtype=11`` computes matching and scaling from the values (``iparm[10]``,
``iparm[12]``), so non-symmetric matrices are always analysed again. SuperLU's
:func:`~scipy.sparse.linalg.splu` takes no precomputed column permutation, so
its refactorisation is a full factorisation.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError, SolverError
from .storage import SymmetricFromUpper, as_csr, check_upper, same_pattern

__all__ = ["Factorization", "PROBE_KAPPA", "PROBE_RESIDUAL"]

#: Estimated condition numbers above this mark a matrix as numerically singular.
PROBE_KAPPA = 1e16
#: Relative residuals of the inverse-iteration probe above this mark a matrix as
#: singular (regular matrices give about ``eps * cond``).
PROBE_RESIDUAL = 0.1


class Factorization:
    """A factorised sparse matrix; call :meth:`solve` for any right-hand side.

    Attributes
    ----------
    backend : str
        Back-end actually used (``"superlu"`` or ``"pardiso"``).
    info : dict
        ``backend``, ``n``, ``nnz`` (of ``A``), ``symmetric``,
        ``factor_seconds`` and back-end details (``nnz_factor``,
        ``probe_residual``, PARDISO's ``mtype``, ``perturbed_pivots``,
        ``peak_memory_mb``, ...).
    shape : tuple of int
    """

    backend: str = ""

    def __init__(self, A: sp.csr_matrix, symmetric: bool, check: bool | str = True, upper: bool = False):
        self.shape = A.shape
        self.n = A.shape[0]
        self.symmetric = bool(symmetric)
        self.check = check
        self.upper = bool(upper)
        self._pattern: tuple[np.ndarray, np.ndarray] | None = None
        self.info: dict[str, Any] = {"backend": self.backend, "n": self.n,
                                     "nnz": int(A.nnz), "symmetric": self.symmetric,
                                     "analyses": 0, "refactorizations": 0,
                                     "analysis_reused": False, "probed": False}

    # -- public API -----------------------------------------------------------
    def solve(self, b: Any) -> np.ndarray:
        """Solve ``A x = b`` for ``b`` shaped (n,) or (n, k); returns the same shape."""
        b = np.asarray(b)
        if np.iscomplexobj(b):
            raise ParameterError("b", f"dtype {b.dtype}", "a real right-hand side")
        if b.ndim not in (1, 2) or b.shape[0] != self.n:
            raise ParameterError("b", f"array of shape {b.shape}",
                                 f"shape ({self.n},) or ({self.n}, k)")
        b = b.astype(np.float64, copy=False)
        if b.ndim == 2 and b.shape[1] == 0:
            return np.zeros(b.shape)
        x = self._solve(b)
        if not np.all(np.isfinite(x)):
            raise SolverError(f"{self.backend}: the solution has non-finite entries "
                              "(singular matrix or non-finite right-hand side)")
        return x

    __call__ = solve

    def refactor(self, A: Any, *, probe: bool | None = None) -> "Factorization":
        """Factorise ``A`` in this object, reusing the symbolic analysis if its pattern is unchanged.

        Parameters
        ----------
        A : sparse matrix or array_like
            The new matrix, in the same form as the first one (the upper
            triangle if the factorisation was made with ``upper=True``; the
            same ``symmetric`` declaration holds).
        probe : bool, optional
            Force (True) or skip (False) the singularity probe; default: the
            policy of ``check`` below.

        Returns
        -------
        Factorization
            ``self``, holding the factors of ``A``. ``info["analysis_reused"]``
            says whether the previous analysis was reused; ``info["analyses"]``
            and ``info["refactorizations"]`` count both kinds of factorisation.

        Raises
        ------
        SolverError
            As :func:`factorize`. After any failure the factorisation is closed
            (its memory released); a later :meth:`refactor` starts again with a
            full analysis. A closed factorisation can be refactorised too.

        Notes
        -----
        The pattern is compared entry by entry (``indptr`` and ``indices``,
        an O(nnz) comparison that costs well under 1% of a factorisation), so
        a matrix whose pattern changes in place is still detected.

        Singularity probe (``check`` of :func:`factorize`): with ``check=False``
        there is none; ``"auto"`` behaves as in :func:`factorize`. With
        ``check=True`` every *full* analysis is probed (the first matrix of a
        pattern: this catches missing supports and, for PARDISO, a
        non-symmetric matrix passed as symmetric), while a refactorisation
        that reuses the analysis is probed by PARDISO only if it perturbed
        pivots -- the ``check="auto"`` rule: a numerically singular matrix
        has round-off pivots, below PARDISO's perturbation threshold
        (``1e-8 ||A||``, ``iparm[9]=8``), which it replaces and counts in
        ``iparm[13]``, so a refactorisation without perturbed pivots is
        regular and the probe (two extra solves and products; on a 22k-DOF
        P2 tangent they cost more than the phase-22 refactorisation itself,
        see ``benchmarks/README.md``) would only confirm it. Singular tangents are still caught: through the
        perturbed pivots, PARDISO's own zero-pivot error, or the empty-row and
        non-finite checks, which run on every matrix. What is not re-tested is
        symmetry of the new values (``symmetric=True`` uses the upper triangle
        only); the declaration was checked on the first matrix of the pattern.
        SuperLU reports no perturbed pivots and is always probed (unless
        ``check=False``).
        """
        try:
            A = as_csr(A)
            if self.upper:
                check_upper(A)
            same = self._same_pattern(A)
            self._refactor(A, same)
        except BaseException:
            self.close()
            raise
        if probe is None:
            probe = self._probe_wanted(reused=bool(self.info["analysis_reused"]))
        self.info["probed"] = bool(probe)
        if probe:
            self._probe(self._probe_operand(A))
        return self

    def close(self) -> None:
        """Release the factor's memory (the object cannot solve afterwards)."""

    def __enter__(self) -> "Factorization":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        secs = self.info.get("factor_seconds", 0.0)
        return (f"<{type(self).__name__} backend={self.backend!r} n={self.n} "
                f"nnz={self.info.get('nnz')} factor_seconds={secs:.3g}>")

    # -- internals ------------------------------------------------------------
    def _solve(self, b: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _refactor(self, A: sp.csr_matrix, same_pattern: bool) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    def _perturbed(self) -> int | None:
        """Perturbed pivots of the last factorisation (None: the back-end does not say)."""
        return None

    def _probe_operand(self, A: sp.csr_matrix) -> Any:
        """What :meth:`_probe` multiplies with for the input matrix ``A``."""
        return A

    def _probe_wanted(self, reused: bool) -> bool:
        """Whether the ``check`` policy calls for a probe (see :meth:`refactor`)."""
        if self.check is False:
            return False
        perturbed = self._perturbed()
        if perturbed is None:                # SuperLU: no diagnostics, always probe
            return True
        if self.check == "auto" or reused:
            return perturbed > 0
        return True

    def _remember_pattern(self, A: sp.csr_matrix) -> None:
        self._pattern = (A.indptr.copy(), A.indices.copy())
        self.shape = A.shape
        self.n = A.shape[0]
        self.info.update(n=self.n, nnz=int(A.nnz))

    def _same_pattern(self, A: sp.csr_matrix) -> bool:
        return A.shape == self.shape and same_pattern(A, self._pattern)

    def _probe(self, A: sp.csr_matrix) -> None:
        """Two probe solves; raise :class:`SolverError` if ``A`` looks singular.

        The first solve uses a pseudo-random right-hand side ``r``; its
        normalised solution ``y`` is the right-hand side of the second (one
        step of inverse iteration, so ``y`` is dominated by the eigenvectors of
        the smallest eigenvalues -- for a singular matrix, by its null space).
        Two indicators follow:

        ``cond_estimate = ||A||_inf ||A^-1 y||_2``
            close to the condition number when a few small eigenvalues
            dominate (rigid-body modes). Back-ends without pivot perturbation
            (SuperLU) turn round-off pivots into huge solutions.
        ``probe_residual = ||y - A z|| / ||y||`` of the second solve
            PARDISO perturbs tiny pivots instead, so the solution stays
            moderate but cannot satisfy the equations: ``y`` then lies mostly
            in the null space, and the residual is of order one. For a regular
            matrix it is about ``eps * cond_estimate``.

        The matrix is declared singular if ``cond_estimate > PROBE_KAPPA`` or
        ``probe_residual > PROBE_RESIDUAL``. (A normwise backward error is
        also recorded, ``backward_error``, but not used: it is not
        scale-invariant enough for badly scaled saddle-point systems.)
        """
        rng = np.random.default_rng(12345)
        r = rng.standard_normal(self.n)
        if isinstance(A, SymmetricFromUpper):
            a_norm = A.inf_norm()
        else:
            a_norm = float(np.add.reduceat(np.abs(A.data), A.indptr[:-1]).max())  # ||A||_inf
        kappa = np.inf
        rho = np.inf
        eta = np.inf
        x = self._solve(r)
        if np.all(np.isfinite(x)) and np.linalg.norm(x) > 0:
            y = x / np.linalg.norm(x)
            z = self._solve(y)
            if np.all(np.isfinite(z)):
                nz = np.linalg.norm(z)
                res = np.linalg.norm(y - A @ z)
                kappa = a_norm * nz
                rho = res
                eta = res / (a_norm * nz + 1.0)
        self.info["cond_estimate"] = float(kappa)
        self.info["probe_residual"] = float(rho)
        self.info["backward_error"] = float(eta)
        if kappa <= PROBE_KAPPA and rho <= PROBE_RESIDUAL:
            return
        hint = ""
        if self.symmetric and not isinstance(A, SymmetricFromUpper):
            diff = abs(A - A.T).max()
            scale = abs(A).max()
            if diff > 1e-10 * scale:
                hint = (f"; the matrix is not symmetric (max |A - A^T| = {diff:.3g} vs "
                        f"max |A| = {scale:.3g}): pass symmetric=False")
        if not hint:
            hint = ("; for a stiffness matrix this usually means missing Dirichlet "
                    "conditions (rigid-body modes) or disconnected parts")
        self.close()
        raise SolverError(
            f"{self.backend}: the matrix (n={self.n}) is singular or numerically singular "
            f"(estimated condition number {kappa:.2e}, limit {PROBE_KAPPA:.0e}; relative "
            f"residual of a probe solve {rho:.2e}, limit {PROBE_RESIDUAL:g}){hint}")

