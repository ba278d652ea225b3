"""Deprecated: moved to the package :mod:`crackkit.linalg` (this path goes in the next release).

The public names are re-exported from there, and so are the private names
other modules used to import (``_upper_with_diagonal`` and the back-end
classes, now :func:`crackkit.linalg.storage.upper_with_diagonal`,
:class:`crackkit.linalg.superlu.SuperLUFactorization`,
:class:`crackkit.linalg.pardiso.PardisoFactorization`).
"""
from __future__ import annotations

import warnings

from ..linalg.backends import BACKENDS, ENV_VAR, available_backends, factorize, resolve_backend, solve
from ..linalg.factorization import PROBE_KAPPA, PROBE_RESIDUAL, Factorization
from ..linalg.pardiso import PardisoFactorization as _PardisoFactorization
from ..linalg.pardiso import mkl_pardiso as _mkl_pardiso
from ..linalg.storage import as_csr as _as_csr
from ..linalg.storage import upper_with_diagonal as _upper_with_diagonal
from ..linalg.superlu import SuperLUFactorization as _SuperLUFactorization

__all__ = ["BACKENDS", "ENV_VAR", "Factorization", "available_backends", "resolve_backend", "factorize",
           "solve", "PROBE_KAPPA", "PROBE_RESIDUAL", "_PardisoFactorization", "_SuperLUFactorization",
           "_mkl_pardiso", "_as_csr", "_upper_with_diagonal"]

warnings.warn("crackkit.solvers.linear moved to crackkit.linalg; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
