"""The one criterion factory: criteria by registered name, with shared parameters.

Every analysis creates its criteria here (:func:`make_criteria`): the LEFM
growth with the parameters as given, the cohesive and contact growth with a
default ``source`` (``"k"`` or ``"fields"``) and sampling radius ``r_c``.
"""
from __future__ import annotations

from typing import Any, Iterable

from ...errors import ParameterError, did_you_mean
from ...registry import installed_components, parameter_names

__all__ = ["make_criteria"]


def make_criteria(names: Iterable[str], parameters: dict | None = None, *, r_c: float | None = None,
                  source: str | None = None, registry: Any = None) -> dict:
    """Criteria by registered name, with shared parameters.

    Parameters
    ----------
    names : iterable of str
        Registered criterion names (repeats are created once, in first-seen order).
    parameters : dict, optional
        Parameters for every criterion: each gets the entries its constructor
        accepts (:func:`crackkit.registry.parameter_names`; a constructor with
        ``**kwargs`` gets all).
    r_c : float, optional
        Default sampling radius of the criteria that accept ``r_c`` (when not
        set in ``parameters``).
    source : {"k", "fields"}, optional
        Default ``source`` of the criteria that accept it (when not set in
        ``parameters``); ``None`` leaves each criterion's own default.
    registry : Registry, optional
        The criteria registry (default: the installed components' criteria,
        :func:`crackkit.registry.installed_components`).

    Returns
    -------
    dict
        ``{name: criterion}``.

    Raises
    ------
    UnknownNameError
        For a name that is not registered.
    ParameterError
        For a parameter that none of the criteria accepts (a misspelt
        ``--criterion-set`` key), with the closest accepted name.
    """
    reg = registry if registry is not None else installed_components().criteria
    params = dict(parameters or {})
    names = list(dict.fromkeys(names))
    accepts = {name: parameter_names(reg.get(name)) for name in names}
    if names and all(a is not None for a in accepts.values()):
        known = sorted(set().union(*accepts.values()))
        for key in params:
            if key not in known:
                raise ParameterError(f"criterion parameter {key}", params[key],
                                     f"{did_you_mean(key, known)}a parameter of {', '.join(names)}: "
                                     f"{', '.join(known) or 'none'}")
    out = {}
    for name in names:
        accepted = accepts[name]
        kw = {k: v for k, v in params.items() if accepted is None or k in accepted}
        if source is not None and accepted is not None and "source" in accepted:
            kw.setdefault("source", source)
        if r_c is not None and accepted is not None and "r_c" in accepted:
            kw.setdefault("r_c", r_c)
        out[name] = reg.create(name, **kw)
    return out
