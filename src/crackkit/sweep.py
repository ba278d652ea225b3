"""Deprecated alias of :mod:`crackkit.app.sweep` (moved there; this path goes in the next release)."""
import sys
import warnings

from .app import sweep as _moved

warnings.warn("crackkit.sweep moved to crackkit.app.sweep; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
