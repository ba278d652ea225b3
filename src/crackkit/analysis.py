"""Deprecated alias of :mod:`crackkit.analyses.base` (moved there; this path goes in the next release)."""
import sys
import warnings

from .analyses import base as _moved

warnings.warn("crackkit.analysis moved to crackkit.analyses.base; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
