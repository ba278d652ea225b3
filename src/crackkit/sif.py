"""Deprecated alias of :mod:`crackkit.fracture.sif` (moved there; this path goes in the next release)."""
import sys
import warnings

from .fracture import sif as _moved

warnings.warn("crackkit.sif moved to crackkit.fracture.sif; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
