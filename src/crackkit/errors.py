"""Exceptions raised by crackkit for bad input and failed computations."""
from __future__ import annotations

from typing import Any, Iterable
import difflib


class CrackkitError(Exception):
    """Base class of every error crackkit raises on purpose."""


class ParameterError(CrackkitError, ValueError):
    """A parameter has a wrong name, type or value.

    Parameters
    ----------
    key : str
        The parameter's name as the user spells it.
    value : Any
        The offending value.
    allowed : str
        What would have been accepted.
    """

    def __init__(self, key: str, value: Any, allowed: str):
        self.key = key
        self.value = value
        self.allowed = allowed
        shown = value if isinstance(value, str) and value and " " not in value else repr(value)
        super().__init__(f"{key}={shown} is not allowed: {allowed}")


class OutputFolderError(ParameterError):
    """The output folder (``--out``, ``out=``) cannot be used; checked before any work starts.

    Parameters
    ----------
    key : str
        How the user gave the folder (``"--out"`` on the command line, ``"out"`` in Python).
    value : Any
        The folder as given.
    reason : str
        Why it cannot be used and what to do, e.g. ``"cannot create the folder (Permission denied)"``.
    """

    def __init__(self, key: str, value: Any, reason: str):
        super().__init__(key, value, reason)
        self.reason = reason
        self.args = (f"{key} {str(value)!r}: {reason}",)


class OptionError(ParameterError, TypeError):
    """A run option that the analysis does not take (also a :class:`TypeError`, like an unexpected keyword).

    Parameters
    ----------
    key : str
        The option as given.
    value : Any
        Its value.
    allowed : str
        What the analysis takes (the message starts with "did you mean ...?" when one is close).
    """


class ProblemError(CrackkitError, NotImplementedError):
    """A problem does not define what its analysis calls; the message names what to define.

    Also a :class:`NotImplementedError` (what a missing method of the
    :class:`~crackkit.problems.base.Problem` base raised before).

    Parameters
    ----------
    message : str
        One line: the problem, the analysis and the methods to define.
    """


def did_you_mean(name: Any, known: Iterable[str]) -> str:
    """``"did you mean 'x'? "`` for the closest of ``known`` to ``name``, or ``""`` (a message prefix).

    Parameters
    ----------
    name : Any
        What the user typed.
    known : iterable of str
        The accepted names.
    """
    close = difflib.get_close_matches(str(name), list(known), n=1, cutoff=0.6)
    return f"did you mean {close[0]!r}? " if close else ""


class UnknownNameError(CrackkitError, KeyError):
    """A component name that is not registered."""

    def __init__(self, kind: str, name: str, known: list[str], suggestion: str | None):
        self.kind = kind
        self.name = name
        self.known = known
        hint = f"; did you mean {suggestion!r}?" if suggestion else ""
        known_txt = ", ".join(known) if known else "(none)"
        msg = f"unknown {kind} {name!r}{hint} Known {kind}: {known_txt}"
        super().__init__(msg)

    def __str__(self) -> str:  # KeyError would quote the message
        return self.args[0]


class RegistrationError(CrackkitError):
    """Two components claim the same name, or a component is malformed."""


class SolverError(CrackkitError):
    """A solve failed (singular system, no convergence); the message says why."""


class GeometryError(CrackkitError):
    """A geometry is invalid (a crack outside the domain, self-intersecting path)."""


class CrackkitWarning(UserWarning):
    """Base class of the warnings crackkit issues on purpose."""


class SifDomainWarning(CrackkitWarning):
    """A stress intensity factor comes from a domain that does not fit the body.

    Issued by :func:`crackkit.fracture.lefm.solve_problem` for each tip whose SIF
    domain (interaction-integral annulus, Williams-fit ring, correlation
    radius) reaches the boundary, a hole, another crack or tip, or holds too
    few elements (see :func:`crackkit.fracture.sif.domain_validity`); the result's
    ``valid`` is then false and ``reason`` says why. Filter it with
    ``warnings.filterwarnings("ignore", category=SifDomainWarning)``.
    """


class ReferenceRangeWarning(CrackkitWarning):
    """A problem's handbook reference is used outside its stated range of validity."""
