"""Deprecated alias of :mod:`crackkit.analyses.lefm_growth` (moved there; this path goes in the next release)."""
import sys
import warnings

from .analyses import lefm_growth as _moved

warnings.warn("crackkit.growth moved to crackkit.analyses.lefm_growth; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
