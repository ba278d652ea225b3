"""Deprecated alias of :mod:`crackkit.analyses.contact` (moved there; this path goes in the next release)."""
import sys
import warnings

from ..analyses import contact as _moved

warnings.warn("crackkit.contact.analysis moved to crackkit.analyses.contact; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
