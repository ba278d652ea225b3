"""Deprecated alias of :mod:`crackkit.app.cli` (moved there; this path goes in the next release)."""
import sys
import warnings

from .app import cli as _moved

warnings.warn("crackkit.cli moved to crackkit.app.cli; the old path will be removed in the next release",
              DeprecationWarning, stacklevel=2)
sys.modules[__name__] = _moved

if __name__ == "__main__":  # pragma: no cover  (python -m crackkit.cli)
    sys.exit(_moved.main())
