"""Kinds of analysis a problem can ask for, dispatched by ``crackkit run``.

A problem names its analysis in the class attribute ``analysis`` (default
``"lefm-growth"``). An analysis is a function
``fn(problem, *, out, progress, **options) -> result`` whose result has a
``summary() -> dict`` method; ``options`` are the run settings of the command
line and config file (``criterion``, ``criteria``, ``da``, ``steps``, ``solver``,
...), each analysis taking those it understands.
"""
from __future__ import annotations

from typing import Callable

from ..errors import ParameterError

_ANALYSES: dict[str, Callable] = {}

#: The modules of the built-in analyses (imported on first lookup: each registers itself).
BUILTIN_ANALYSES = ("crackkit.analyses.lefm_growth", "crackkit.analyses.cohesive_growth",
                    "crackkit.analyses.static", "crackkit.analyses.contact", "crackkit.analyses.contact_growth")


def register_analysis(name: str) -> Callable[[Callable], Callable]:
    """Decorator registering an analysis function under ``name``."""

    def deco(fn: Callable) -> Callable:
        _ANALYSES[name] = fn
        return fn

    return deco


def get_analysis(name: str) -> Callable:
    """The analysis function registered as ``name``."""
    _load_builtin()
    try:
        return _ANALYSES[name]
    except KeyError:
        raise ParameterError("analysis", name, "one of " + ", ".join(sorted(_ANALYSES))) from None


def _load_builtin() -> None:
    import importlib

    for mod in BUILTIN_ANALYSES:
        importlib.import_module(mod)


@register_analysis("lefm-growth")
def lefm_growth(problem, *, out=None, progress=None, **options):
    """Quasi-static LEFM growth with remeshing (:func:`crackkit.api.run`)."""
    from .lefm_growth import run_lefm_growth

    return run_lefm_growth(problem, out=out, progress=progress, **options)
