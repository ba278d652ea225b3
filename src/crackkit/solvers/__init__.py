"""Solvers. The sparse direct back-ends moved to :mod:`crackkit.linalg` and are re-exported here."""
from __future__ import annotations

from ..linalg import (BACKENDS, ENV_VAR, Factorization, available_backends, factorize,
                     resolve_backend, solve)

__all__ = ["BACKENDS", "ENV_VAR", "Factorization", "available_backends", "factorize",
           "resolve_backend", "solve"]
