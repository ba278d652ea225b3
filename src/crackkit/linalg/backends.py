"""Choosing a back-end, and the entry points :func:`factorize` and :func:`solve`.

``factorize(A)`` returns a :class:`~crackkit.linalg.factorization.Factorization`
whose ``solve`` can be called for any number of right-hand sides without
refactoring.

Back-ends
---------
``"superlu"``
    :func:`scipy.sparse.linalg.splu` with a symmetric ordering for symmetric
    matrices (:mod:`crackkit.linalg.superlu`).
``"pardiso"``
    Intel MKL PARDISO through ctypes, ``mtype=-2`` on the upper triangle for
    symmetric matrices, ``mtype=11`` otherwise (:mod:`crackkit.linalg.pardiso`).
``"auto"``
    ``"pardiso"`` if it can be loaded, else ``"superlu"``.

The environment variable ``CRACKKIT_SOLVER`` (``auto``, ``superlu``,
``pardiso``) selects the back-end when the ``backend`` argument is ``"auto"``
or ``None``; an explicit argument wins.

``factorize(U, upper=True)`` takes only the upper triangle (every diagonal
entry stored) of a symmetric matrix, which PARDISO's symmetric types use as
it is (the full matrix is never formed unless SuperLU or the probe needs it).
Singular matrices and the probe: see :mod:`crackkit.linalg.factorization`.
"""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..errors import ParameterError
from .factorization import Factorization
from .pardiso import PardisoFactorization, mkl_pardiso
from .storage import as_csr, check_upper
from .superlu import SuperLUFactorization

__all__ = ["BACKENDS", "ENV_VAR", "available_backends", "resolve_backend", "factorize", "solve"]

#: Names accepted by :func:`factorize` (besides ``"auto"``).
BACKENDS: tuple[str, ...] = ("superlu", "pardiso")
#: Environment variable consulted when ``backend`` is ``"auto"`` or ``None``.
ENV_VAR = "CRACKKIT_SOLVER"


def available_backends() -> list[str]:
    """Back-ends usable on this machine, in order of preference for ``"auto"``."""
    names = []
    if mkl_pardiso() is not None:
        names.append("pardiso")
    names.append("superlu")
    return names


def resolve_backend(backend: str | None = "auto") -> str:
    """The concrete back-end name for ``backend`` (and ``$CRACKKIT_SOLVER``).

    Raises
    ------
    ParameterError
        For an unknown name (key ``solver``), or ``"pardiso"`` when MKL
        cannot be loaded.
    """
    allowed = ("auto",) + BACKENDS
    source = ""
    name = backend
    if name is None or (isinstance(name, str) and name.strip().lower() == "auto"):
        env = os.environ.get(ENV_VAR, "").strip()
        if env:
            name, source = env, f" (from the environment variable {ENV_VAR})"
        else:
            name = "auto"
    if not isinstance(name, str) or name.strip().lower() not in allowed:
        raise ParameterError("solver", name,
                             "one of " + ", ".join(repr(a) for a in allowed) + source)
    name = name.strip().lower()
    if name == "auto":
        return available_backends()[0]
    if name == "pardiso" and mkl_pardiso() is None:
        raise ParameterError("solver", name,
                             "one of the available back-ends "
                             + ", ".join(repr(a) for a in ["auto"] + available_backends())
                             + " (pardiso needs pypardiso and the MKL runtime)" + source)
    return name


def factorize(A: Any, backend: str | None = "auto", symmetric: bool = True, *,
              check: bool | str = True, upper: bool = False) -> Factorization:
    """Factorise a sparse square matrix.

    Parameters
    ----------
    A : sparse matrix or array_like
        Square real matrix (converted to CSR, float64).
    backend : {"auto", "superlu", "pardiso"} or None
        Back-end; ``"auto"``/``None`` consults ``$CRACKKIT_SOLVER`` and then
        prefers PARDISO when available.
    symmetric : bool
        ``A`` is symmetric (its pattern and values). Selects the symmetric
        ordering for SuperLU and ``mtype=-2`` (upper triangle) for PARDISO.
        For PARDISO only the upper triangle is used, so a non-symmetric matrix
        passed with ``symmetric=True`` is caught by the probe (``check``).
    check : bool or "auto"
        ``True``: probe the factorisation with a pseudo-random right-hand side
        and raise :class:`SolverError` if ``A`` is numerically singular (two
        extra solves). ``"auto"``: probe only when the back-end's diagnostics
        call for it -- PARDISO: only if it perturbed pivots (a numerically
        singular matrix always gives round-off pivots, which are perturbed);
        SuperLU: always. ``"auto"`` does not test symmetry: a non-symmetric
        matrix passed with ``symmetric=True`` to PARDISO is caught only by
        ``check=True``. ``False``: no probe (exactly singular factors are
        still reported by the back-ends).
    upper : bool
        ``A`` holds only the upper triangle, with every diagonal entry stored,
        of a symmetric matrix (implies ``symmetric=True``). PARDISO uses it as
        it is; SuperLU gets the full matrix built from it.

    Returns
    -------
    Factorization
        Call :meth:`Factorization.refactor` with a matrix of the same pattern
        to factorise it reusing this analysis.

    Raises
    ------
    ParameterError
        Unknown back-end (key ``solver``) or malformed matrix.
    SolverError
        Singular matrix, non-finite entries, back-end failure.
    """
    name = resolve_backend(backend)
    if isinstance(check, str):
        if check != "auto":
            raise ParameterError("check", check, "True, False or 'auto'")
    else:
        check = bool(check)
    A = as_csr(A)
    if upper:
        check_upper(A)
        if name == "pardiso":
            fac = PardisoFactorization(A, True, check, upper=True)
        else:
            fac = SuperLUFactorization(A, True, check, upper=True)
        fac.info["upper"] = True
        return fac
    if name == "pardiso":
        return PardisoFactorization(A, bool(symmetric), check)
    return SuperLUFactorization(A, bool(symmetric), check)


def solve(A: Any, b: Any, backend: str | None = "auto", symmetric: bool = True, *,
          check: bool = True) -> np.ndarray:
    """Solve ``A x = b`` once (see :func:`factorize` for the arguments)."""
    fact = factorize(A, backend=backend, symmetric=symmetric, check=check)
    try:
        return fact.solve(b)
    finally:
        fact.close()
