"""Deprecated alias of :mod:`crackkit.analyses.static` (moved there; this path goes in the next release)."""
import sys
import warnings

from ..analyses import static as _moved

warnings.warn("crackkit.continuum.analysis moved to crackkit.analyses.static; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved
