"""Deprecated alias of :mod:`crackkit.analyses.cohesive_growth` (moved there; this path goes in the next release)."""
import sys
import warnings

from ..analyses import cohesive_growth as _moved

warnings.warn("crackkit.cohesive.analysis moved to crackkit.analyses.cohesive_growth; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
