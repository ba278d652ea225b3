"""Deprecated alias of :mod:`crackkit.fracture.criteria` (moved there; this path goes in the next release).

Each submodule (``base``, ``mts``, ``msed``, ``merr``, ``_search``) is aliased too, so that old and new
paths give the same module objects and classes.
"""
import importlib
import sys
import warnings

warnings.warn("crackkit.criteria moved to crackkit.fracture.criteria; the old path will be removed in the "
              "next release", DeprecationWarning, stacklevel=2)
for _name in ("base", "mts", "msed", "merr", "_search"):
    sys.modules[f"{__name__}.{_name}"] = importlib.import_module(f"crackkit.fracture.criteria.{_name}")
sys.modules[__name__] = importlib.import_module("crackkit.fracture.criteria")
