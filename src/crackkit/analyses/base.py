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
* the files go through :class:`crackkit.io.run_writer.RunWriter`;
* :class:`Options`: the base of the options classes, which validates the
  declared fields (:func:`option`: type, range, choices), the criterion names
  (once) and unknown keys ("did you mean ...?");
* the problem an analysis reads is one of the typed protocols of
  :mod:`crackkit.protocols` (:attr:`Analysis.problem_type`, checked by
  :meth:`Analysis.check_problem` with :func:`crackkit.protocols.require`).
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace
from typing import Any, Callable, ClassVar, Iterator, Sequence, TypeVar

import numpy as np

from .._version import __version__
from ..errors import OptionError, ParameterError, did_you_mean
from ..io.runfiles import stop_reason as _stop_reason
from ..protocols import NamedProblem, require
from ..registry import installed_components
from ..validate import boolean, choice, integer, number

__all__ = ["Stop", "RunResult", "Analysis", "recording", "analysis_for", "get_analysis", "Options", "option",
           "GrowthCriteriaOptions", "RUN_OPTIONS", "criterion_names"]

#: The run options that ``crackkit run`` and :func:`crackkit.api.run` may hand to any analysis; one that an
#: analysis has no use for is ignored by an :class:`Options` class that lists it in ``ignores``.
RUN_OPTIONS: frozenset[str] = frozenset({
    "criterion", "criteria", "criterion_parameters", "da", "da_relative", "adaptive", "corrector", "kink_control",
    "steps", "max_length", "solver", "sif_method", "sif_radius", "fields", "plots"})

_O = TypeVar("_O", bound="Options")


@dataclass(frozen=True)
class Spec:
    """What an option accepts (the metadata of a field made by :func:`option`).

    Attributes
    ----------
    kind : {"float", "int", "bool", "str", "names", "floats", "dict", "any"}
        ``names``: a tuple of names (a comma-separated string is split);
        ``floats``: a tuple of numbers (the bounds apply to each).
    gt, ge, lt, le : float, optional
        Bounds of numbers.
    choices : tuple of str, optional
        The allowed strings.
    optional : bool
        ``None`` is allowed (the analysis derives the value).
    """

    kind: str
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple[str, ...] | None = None
    optional: bool = False

    def check(self, key: str, value: Any) -> Any:
        """``value`` validated and converted (strings of the command line included).

        Raises
        ------
        ParameterError
            Naming ``key``, the value and what is allowed.
        """
        if value is None:
            if self.optional:
                return None
            raise ParameterError(key, value, "a value is required")
        kind = self.kind
        if kind == "float":
            return number(key, value, gt=self.gt, ge=self.ge, lt=self.lt, le=self.le)
        if kind == "int":
            return integer(key, value, ge=None if self.ge is None else int(self.ge))
        if kind == "bool":
            return boolean(key, value)
        if kind == "str":
            if self.choices is not None:
                return choice(key, value, self.choices)
            if not isinstance(value, str):
                raise ParameterError(key, value, "a name")
            return value
        if kind == "names":
            names = value.split(",") if isinstance(value, str) else value
            if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
                raise ParameterError(key, value, "names (a list, or separated by commas)")
            return tuple(n for n in names if n)
        if kind == "floats":
            if not isinstance(value, (list, tuple)):
                raise ParameterError(key, value, "a list of numbers")
            return tuple(number(key, v, gt=self.gt, ge=self.ge, lt=self.lt, le=self.le) for v in value)
        if kind == "dict":
            if not isinstance(value, dict):
                raise ParameterError(key, value, "a dict of parameters")
            return dict(value)
        return value


def option(default: Any = None, *, kind: str | None = None, gt: float | None = None, ge: float | None = None,
           lt: float | None = None, le: float | None = None, choices: Sequence[str] | None = None,
           optional: bool | None = None, doc: str = "") -> Any:
    """A declared field of an :class:`Options` class.

    Parameters
    ----------
    default : Any
        The default; its type sets ``kind`` unless given (a dict or tuple default is copied per instance).
    kind : str, optional
        See :class:`Spec`.
    gt, ge, lt, le : float, optional
        Bounds of numbers.
    choices : sequence of str, optional
        The allowed strings.
    optional : bool, optional
        ``None`` is allowed (default: when the default is None).
    doc : str
        One line, kept in the field's metadata.
    """
    if kind is None:
        kind = {bool: "bool", int: "int", float: "float", str: "str", dict: "dict", tuple: "names"}.get(
            type(default), "any")
    spec = Spec(kind, gt, ge, lt, le, None if choices is None else tuple(choices),
                default is None if optional is None else optional)
    meta = {"option": spec, "doc": doc}
    if isinstance(default, dict):
        return field(default_factory=lambda: dict(default), metadata=meta)
    return field(default=default, metadata=meta)


def criterion_names(criterion: str, criteria: Sequence[str] = ()) -> tuple[str, ...]:
    """The driving criterion then the recorded ones, once each, every name registered.

    Raises
    ------
    UnknownNameError
        For a criterion that is not registered, listing the registered ones.
    """
    comps = installed_components()
    names = tuple(dict.fromkeys((criterion, *criteria)))
    for name in names:
        comps.criteria.get(name)
    return names


@dataclass(frozen=True)
class Options:
    """The base of the options classes of the analyses: declared fields, validated once.

    A subclass is a frozen dataclass whose fields are made by :func:`option`
    (kind, range, choices). :meth:`from_options` builds it from run options
    (``None`` means "the default" unless the option may be None; an unknown key fails with "did you mean
    ...?", a key listed in ``ignores`` is dropped); :meth:`checked` validates
    every declared field, and, when the class has ``criterion`` and
    ``criteria``, puts the driving criterion first in ``criteria`` and checks
    every name against the registry (:func:`criterion_names`); :meth:`check`
    is the hook for rules across fields.
    """

    #: the analysis's name (for the messages)
    analysis: ClassVar[str] = ""
    #: run options accepted and ignored (those of other analyses, see :data:`RUN_OPTIONS`)
    ignores: ClassVar[frozenset[str]] = frozenset()

    @classmethod
    def names(cls) -> list[str]:
        """The declared options."""
        return [f.name for f in fields(cls)]

    @classmethod
    def from_options(cls: type[_O], options: dict[str, Any]) -> _O:
        """The options of a run, checked.

        Raises
        ------
        OptionError
            For a key that is neither an option nor ignored (a :class:`TypeError` too),
            "did you mean ...?" when one is close.
        ParameterError
            For a bad value.
        """
        known = cls.names()
        for key, value in options.items():
            if key not in known and key not in cls.ignores:
                raise OptionError(key, value, f"{did_you_mean(key, known)}a {cls.analysis} run takes the options "
                                  f"{', '.join(sorted(known))}")
        specs = {f.name: f.metadata.get("option") for f in fields(cls)}
        given = {k: v for k, v in options.items()
                 if k in known and (v is not None or (specs[k] is not None and specs[k].optional))}
        return cls(**given).checked()

    def checked(self: _O) -> _O:
        """These options with every declared field validated, the criteria checked once and :meth:`check` run."""
        values = {}
        for f in fields(self):
            spec = f.metadata.get("option")
            if spec is not None:
                values[f.name] = spec.check(f.name, getattr(self, f.name))
        if "criterion" in values and "criteria" in values:
            values["criteria"] = criterion_names(values["criterion"], values["criteria"])
        out = replace(self, **values)
        out.check()
        return out

    def check(self) -> None:
        """Rules across fields (raise :class:`ParameterError`); default none."""


@dataclass(frozen=True)
class GrowthCriteriaOptions(Options):
    """The options every growing analysis shares: the criteria and the crack increment.

    A subclass redeclares ``criterion`` for its own default driver.
    """

    criterion: str = option("mts", doc="the driving criterion")
    criteria: tuple = option((), doc="more criteria, recorded")
    criterion_parameters: dict = option({}, doc="parameters of every criterion")
    da: float | None = option(None, kind="float", gt=0.0, doc="crack increment (length of an inserted segment)")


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
    #: the protocol of the problems it runs (:mod:`crackkit.protocols`)
    problem_type: ClassVar[type] = NamedProblem

    def check(self, **options: Any) -> None:
        """Validate the run options before the output folder is touched (default: nothing; ``run`` checks)."""

    def check_problem(self, problem: Any) -> None:
        """Check that ``problem`` is a :attr:`problem_type` before the output folder is touched.

        Raises
        ------
        ProblemError
            One line naming what the problem must define.
        """
        if self.problem_type is not NamedProblem:
            require(problem, self.problem_type, self.name)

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
