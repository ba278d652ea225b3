"""Deprecated alias of :mod:`crackkit.plugin.hookspecs` (moved there; this path goes in the next release)."""
import sys
import warnings

from .plugin import hookspecs as _moved

warnings.warn("crackkit.hookspecs moved to crackkit.plugin.hookspecs; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
