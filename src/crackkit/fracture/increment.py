"""The crack increment ``da``: the one default rule of the three growth analyses.

:func:`crack_increment` turns a run's ``da`` option (a length, or a fraction of
the specimen size) and what the problem says into the length by which a tip
grows. The order of precedence is the same for every analysis; what differs is
only which of the fall-backs an analysis has:

1. the run option ``da`` (times the specimen size when ``relative``);
2. the problem's parameter ``da`` (cohesive and contact growth);
3. ``elements`` cohesive element sizes ``h`` (cohesive growth: 5, contact growth: 4);
4. LEFM growth: a tenth of the shortest initial crack, at most 2% of the specimen size.
"""
from __future__ import annotations

from typing import Iterable

from ..errors import ParameterError

__all__ = ["crack_increment"]

#: LEFM default: at most this fraction of the specimen size ...
SIZE_FRACTION = 0.02
#: ... and this fraction of the shortest initial crack.
CRACK_FRACTION = 0.1


def crack_increment(da: float | None = None, *, relative: bool = False, size: float | None = None,
                    problem_da: float | None = None, h: float | None = None, elements: float | None = None,
                    crack_lengths: Iterable[float] = ()) -> float:
    """The crack increment of a growth run.

    Parameters
    ----------
    da : float, optional
        The run option (already validated ``> 0``); a fraction of ``size`` when ``relative``.
    relative : bool
        ``da`` is a fraction of the specimen size.
    size : float, optional
        The specimen size (needed with ``relative`` and for the LEFM default).
    problem_da : float, optional
        The problem's ``da`` parameter; used when set and not zero.
    h, elements : float, optional
        The cohesive element size and how many of them make the default
        increment. The cohesive analysis has used 5 and the contact growth 4
        since they were written; user problems that set no ``da`` depend on
        it, so the count stays a parameter instead of one number.
    crack_lengths : iterable of float
        The initial cracks' lengths (the LEFM default).

    Returns
    -------
    float

    Raises
    ------
    ParameterError
        When no rule applies (no ``da``, no problem ``da``, no ``h`` and no ``size``).
    """
    if da is not None:
        if relative:
            if size is None:
                raise ParameterError("da", da, "a length, or a fraction with the specimen size known")
            return float(da) * float(size)
        return float(da)
    if problem_da:
        return float(problem_da)
    if h is not None and elements is not None:
        return float(elements) * float(h)
    if size is None:
        raise ParameterError("da", None, "a crack increment, a problem parameter da, or a cohesive element size")
    return min(SIZE_FRACTION * size, CRACK_FRACTION * min(crack_lengths, default=size))
