"""Deprecated alias of :mod:`crackkit.nonlinear` (moved there; this path goes in the next release)."""
import sys
import warnings

from .. import nonlinear as _moved

warnings.warn("crackkit.solvers.nonlinear moved to crackkit.nonlinear; the old path will be removed in the next "
              "release", DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
