"""Deprecated alias of :mod:`crackkit.fracture.tip` (moved there; this path goes in the next release)."""
import sys
import warnings

from .fracture import tip as _moved

warnings.warn("crackkit.tip moved to crackkit.fracture.tip; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
