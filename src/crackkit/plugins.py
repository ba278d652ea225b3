"""Deprecated alias of :mod:`crackkit.plugin.manager` (moved there; this path goes in the next release)."""
import sys
import warnings

from .plugin import manager as _moved

warnings.warn("crackkit.plugins moved to crackkit.plugin.manager; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
