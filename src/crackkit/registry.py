"""Registries of named components (criteria, cohesive laws, materials, problems)."""
from __future__ import annotations

import difflib
import inspect
from dataclasses import dataclass
from typing import Any, Callable, Iterator

from .errors import ParameterError, RegistrationError, UnknownNameError


@dataclass(frozen=True)
class Entry:
    """One registered component: its name, class and where it came from."""

    name: str
    cls: type
    source: str


class Registry:
    """Named component classes of one kind.

    Parameters
    ----------
    kind : str
        Human name of the kind, used in messages (``"criteria"``, ...).

    Examples
    --------
    >>> reg = Registry("criteria")
    >>> class Thirty:
    ...     name = "thirty"
    >>> reg.add(Thirty)
    >>> reg.get("thirty") is Thirty
    True
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, Entry] = {}
        self._current_source: str | None = None

    # -- registration ------------------------------------------------------
    def add(self, cls: type, *, source: str | None = None) -> None:
        """Register ``cls`` under ``cls.name``.

        Raises
        ------
        RegistrationError
            If the class has no string ``name`` or the name is taken; the
            message names both sources.
        """
        name = getattr(cls, "name", None)
        if not isinstance(name, str) or not name:
            raise RegistrationError(
                f"cannot register {cls!r} as one of the {self.kind}: it needs a non-empty "
                "string attribute 'name'"
            )
        src = source or self._current_source or getattr(cls, "__module__", "?")
        if getattr(cls, "__module__", None) and cls.__module__ not in src:
            src = f"{src} ({cls.__module__})"
        if name in self._entries:
            other = self._entries[name]
            raise RegistrationError(
                f"{self.kind} name {name!r} is registered twice: by {other.source} and by {src}"
            )
        self._entries[name] = Entry(name, cls, src)

    # -- lookup --------------------------------------------------------------
    def get(self, name: str) -> type:
        """Return the class registered as ``name``.

        Raises
        ------
        UnknownNameError
            Listing the known names and suggesting the closest one.
        """
        try:
            return self._entries[name].cls
        except KeyError:
            known = sorted(self._entries)
            close = difflib.get_close_matches(str(name), known, n=1, cutoff=0.5)
            raise UnknownNameError(self.kind, str(name), known, close[0] if close else None) from None

    def create(self, name: str, **params: Any) -> Any:
        """Build the component ``name`` with keyword parameters.

        Unknown keyword names raise :class:`ParameterError` listing the
        accepted ones, instead of a ``TypeError`` from deep inside.
        """
        cls = self.get(name)
        accepted = parameter_names(cls)
        if accepted is not None:
            for key in params:
                if key not in accepted:
                    raise ParameterError(
                        key, params[key], f"{self.kind[:-1] if self.kind.endswith('s') else self.kind} "
                        f"{name!r} accepts {', '.join(sorted(accepted)) or 'no parameters'}"
                    )
        return cls(**params)

    def source(self, name: str) -> str:
        """Where the component ``name`` came from."""
        self.get(name)
        return self._entries[name].source

    def names(self) -> list[str]:
        """Sorted registered names."""
        return sorted(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[Entry]:
        return iter(sorted(self._entries.values(), key=lambda e: e.name))

    def __len__(self) -> int:
        return len(self._entries)


def constructor_parameters(cls: type) -> dict[str, Any] | None:
    """Keyword parameters of ``cls``'s constructor and their defaults, or ``None`` if it takes ``**kwargs``.

    The one inspector of constructor signatures: a required parameter has the default
    ``inspect.Parameter.empty``; ``None`` also when the signature cannot be read.
    """
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):
        return None
    out: dict[str, Any] = {}
    for p in sig.parameters.values():
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            return None
        if p.kind in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY):
            out[p.name] = p.default
    return out


def parameter_names(cls: type) -> set[str] | None:
    """Keyword parameters of ``cls``'s constructor, or ``None`` if it takes ``**kwargs``
    (:func:`constructor_parameters` without the defaults)."""
    params = constructor_parameters(cls)
    return None if params is None else set(params)


# -- this process's components, for the layers below the plug-in manager ---------------------------
_provider: Callable[[], Any] | None = None


def provide_components(provider: Callable[[], Any]) -> None:
    """Install the function that returns this process's components.

    :mod:`crackkit.plugin.manager` installs :func:`crackkit.plugin.manager.components` when it is
    imported (importing any part of crackkit imports it, through the package root).
    """
    global _provider
    _provider = provider


def installed_components() -> Any:
    """This process's components (:class:`crackkit.plugin.manager.Components`).

    Problems and models resolve a registered name (``material="neo-hookean"``)
    through this function rather than importing :mod:`crackkit.plugin.manager`, whose
    built-in plug-in imports them: the plug-in layer sits above them and hands
    itself down (dependency inversion), so no import runs upward.

    Raises
    ------
    RegistrationError
        If no plug-in manager was installed (never, once ``crackkit`` is imported).
    """
    if _provider is None:
        raise RegistrationError("no plug-in manager is installed: import crackkit first")
    return _provider()
