"""Deprecated alias of :mod:`crackkit.fracture.lefm` (moved there; this path goes in the next release)."""
import sys
import warnings

from .fracture import lefm as _moved

warnings.warn("crackkit.lefm moved to crackkit.fracture.lefm; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
