"""The analysis protocol: what ``crackkit run`` does with a problem.

A problem names its analysis in the class attribute ``analysis`` (default
``"lefm-growth"``). An analysis is a small class with a ``name`` and
``run(problem, *, out, progress, **options) -> RunResult``, registered
through the hook ``crackkit_register_analyses`` (the built-ins by
:mod:`crackkit.plugin.builtin`, a plug-in's by its own hook), so
:func:`crackkit.api.run` only looks the name up and dispatches. ``options``
are the run settings of the command line and config file (``criterion``,
``criteria``, ``da``, ``steps``, ``solver``, ...), each analysis taking those
it understands.

The parts every analysis shares:

* :class:`Stop`: raised inside the loop to end the run normally, with its reason;
* :class:`RunResult`: the result base (``summary()``, ``stop_reason``, ``out``,
  ``history``, ``paths``, ``column()``);
* :func:`recording`: the one stop rule around the loop (a :class:`Stop` sets
  ``stop_reason``; any other exception or Ctrl-C records it, writes the files
  of what exists, re-raises);
* the files go through :class:`crackkit.io.run_writer.RunWriter`.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Iterator

import numpy as np

from .._version import __version__
from ..io.runfiles import stop_reason as _stop_reason
from ..registry import installed_components

__all__ = ["Stop", "RunResult", "Analysis", "recording", "analysis_for", "get_analysis"]


class Stop(Exception):
    """Ends an analysis's loop normally: the run stopped for ``reason`` (a criterion, the boundary, ...).

    Parameters
    ----------
    reason : str
        The ``stop_reason`` of the run.
    """

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass(kw_only=True)
class RunResult:
    """The result base of every analysis (its fields are keyword-only).

    Attributes
    ----------
    problem : str
        The problem's name.
    parameters : dict
        The problem's parameters.
    history : list of dict
        The rows of ``history.csv``.
    paths : list
        The crack paths at the end.
    stop_reason : str
        Why the run stopped.
    wall_time : float
        Seconds.
    out : str or None
        The output folder.
    """

    #: the registered name of the analysis (``summary()["analysis"]``)
    analysis: ClassVar[str] = ""

    problem: str = ""
    parameters: dict = field(default_factory=dict)
    history: list = field(default_factory=list)
    paths: list = field(default_factory=list)
    stop_reason: str = ""
    wall_time: float = 0.0
    out: str | None = None

    def column(self, key: str, event: str | None = None) -> np.ndarray:
        """One column of the history as an array (rows of one ``event`` only, if given)."""
        return np.array([r.get(key, np.nan) for r in self.history
                         if event is None or r.get("event") == event], dtype=float)

    def summary(self) -> dict:
        """``summary.json``: at least ``problem``, ``analysis``, ``parameters``, ``stop_reason``, ``wall_time``."""
        return {"problem": self.problem, "analysis": self.analysis, "parameters": self.parameters,
                "stop_reason": self.stop_reason, "wall_time": self.wall_time, "crackkit_version": __version__}


class Analysis:
    """An analysis: a ``name`` and :meth:`run`. Subclass it, or any class with both registers.

    Register it from a plug-in::

        @hookimpl
        def crackkit_register_analyses(registry):
            registry.add(MyAnalysis)
    """

    name: ClassVar[str] = ""

    def check(self, **options: Any) -> None:
        """Validate the run options before the output folder is touched (default: nothing; ``run`` checks)."""

    def run(self, problem: Any, *, out: Any = None, progress: Callable | None = None,
            **options: Any) -> RunResult:
        """Run ``problem``; write the files into ``out`` (checked by the caller) if given."""
        raise NotImplementedError(f"{type(self).__name__}.run")


@contextmanager
def recording(result: RunResult, where: Callable[[], str], on_error: Callable[[], Any]) -> Iterator[None]:
    """The one stop rule around an analysis's loop.

    A :class:`Stop` ends the block with ``result.stop_reason`` set to its
    reason (the code after the block finishes the run); any other exception
    (or Ctrl-C) sets ``stop_reason`` (:func:`crackkit.io.runfiles.stop_reason`
    at ``where()``), calls ``on_error()`` (which writes the files of what
    exists) and is re-raised.
    """
    try:
        yield
    except Stop as stop:
        result.stop_reason = stop.reason
    except BaseException as exc:  # an error or Ctrl-C: keep the steps done, say why and where in summary.json
        result.stop_reason = _stop_reason(exc, where())
        on_error()
        raise


def analysis_for(name: str) -> Analysis:
    """An instance of the analysis registered as ``name``.

    Raises
    ------
    UnknownNameError
        Listing the registered analyses.
    """
    return installed_components().analyses.get(name)()


def get_analysis(name: str) -> Callable[..., Any]:
    """The ``run`` of the analysis registered as ``name`` (:func:`analysis_for`)."""
    return analysis_for(name).run
