"""Sparse direct linear algebra: factorisations behind :func:`factorize`.

* :mod:`~crackkit.linalg.backends`: choosing a back-end (``"auto"``,
  ``$CRACKKIT_SOLVER``), :func:`factorize` and :func:`solve`;
* :mod:`~crackkit.linalg.factorization`: :class:`Factorization`, its solves,
  the refactorisation that reuses the symbolic analysis, the singularity probe;
* :mod:`~crackkit.linalg.superlu`, :mod:`~crackkit.linalg.pardiso`: the two back-ends;
* :mod:`~crackkit.linalg.storage`: checked CSR input and upper triangles.
"""
from __future__ import annotations

from .backends import BACKENDS, ENV_VAR, available_backends, factorize, resolve_backend, solve
from .factorization import Factorization

__all__ = ["BACKENDS", "ENV_VAR", "Factorization", "available_backends", "factorize",
           "resolve_backend", "solve"]
