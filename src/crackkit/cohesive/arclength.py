"""Cohesive history along a crack path: projection on the path and transfer by arc length.

When the mesh is rebuilt around a longer path, the history of the new
quadrature points is interpolated from the old ones by their arc-length
coordinate along the path (:func:`transfer_state`; the coordinates of points
off a polyline by :func:`project_on_polyline`). New points beyond the old
interface are virgin, and since the history variables never decrease and are
combined by maximum, damage never decreases.
:meth:`crackkit.cohesive.interface.CohesiveInterface.transfer_state_from`
applies it to two interfaces.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from ..errors import ParameterError
from ..validate import choice
from .base import State

__all__ = ["transfer_state", "project_on_polyline"]


def transfer_state(old_s: Any, old_state: Mapping[str, Any], new_s: Any, *, method: str = "linear",
                   new_state: Mapping[str, Any] | None = None,
                   extent: tuple[float, float] | None = None) -> State:
    """Carry history arrays from old to new points by arc length along the path.

    Parameters
    ----------
    old_s : array_like
        Arc-length coordinates of the old quadrature points (any shape).
    old_state : mapping of str to array_like
        Old history arrays, each of ``old_s``'s shape.
    new_s : array_like
        Arc-length coordinates of the new points.
    method : {"linear", "nearest", "max"}
        Linear interpolation, value of the nearest old point, or the larger of
        the two old points bracketing the new one (conservative: never below
        either neighbour). Where old points coincide (shared nodes of
        Lobatto rules) their largest value is used.
    new_state : mapping, optional
        History the new points already have; the result is the point-wise
        maximum of it and the transferred one, so damage never decreases.
    extent : (float, float), optional
        Arc-length range the old interface covered (default: that of its
        points). New points inside it beyond the first/last old point take the
        end value; points outside it are virgin (zero) -- the crack's new
        extension carries no damage.

    Returns
    -------
    dict of str to ndarray
        History arrays of ``new_s``'s shape.

    Notes
    -----
    Every history variable is assumed non-decreasing and zero when virgin (the
    contract of :mod:`crackkit.cohesive.base`), so that interpolation between
    admissible states and the maximum with ``new_state`` are admissible.
    """
    method = choice("method", method, ("linear", "nearest", "max"))
    old_s = np.asarray(old_s, dtype=float)
    new_s = np.asarray(new_s, dtype=float)
    flat_old = old_s.ravel()
    flat_new = new_s.ravel()
    order = np.argsort(flat_old, kind="stable")
    s_sorted = flat_old[order]
    if s_sorted.size == 0:
        raise ParameterError("old_s", old_s, "at least one old point")
    span = max(float(s_sorted[-1] - s_sorted[0]), 1.0)
    tol = 1e-9 * span
    # group coincident points
    new_group = np.concatenate([[True], np.diff(s_sorted) > tol])
    starts = np.flatnonzero(new_group)
    us = s_sorted[starts]
    lo, hi = (us[0], us[-1]) if extent is None else (float(extent[0]), float(extent[1]))
    inside = (flat_new >= lo - tol) & (flat_new <= hi + tol)

    idx = np.searchsorted(us, flat_new, side="left")
    i_right = np.clip(idx, 0, us.size - 1)
    i_left = np.clip(idx - 1, 0, us.size - 1)
    hit = np.abs(us[i_right] - flat_new) <= tol
    result: State = {}
    for key, values in old_state.items():
        v = np.asarray(values, dtype=float)
        if v.shape != old_s.shape:
            raise ParameterError(f"old_state[{key!r}]", v.shape, f"an array of old_s's shape {old_s.shape}")
        uv = np.maximum.reduceat(v.ravel()[order], starts)
        if method == "linear":
            out = np.interp(flat_new, us, uv)
        elif method == "nearest":
            closer_left = np.abs(flat_new - us[i_left]) <= np.abs(us[i_right] - flat_new)
            out = np.where(closer_left, uv[i_left], uv[i_right])
        else:
            out = np.where(hit, uv[i_right], np.maximum(uv[i_left], uv[i_right]))
        out = np.where(inside, out, 0.0)
        if new_state is not None and key in new_state:
            out = np.maximum(out, np.broadcast_to(np.asarray(new_state[key], dtype=float), new_s.shape).ravel())
        result[key] = out.reshape(new_s.shape)
    return result


def project_on_polyline(points: np.ndarray, path: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """Arc length of the closest point of the polyline ``path`` (2, P) to each of ``points`` (2, ...)."""
    path = np.asarray(path, dtype=float)
    if path.ndim != 2 or path.shape[0] != 2 or path.shape[1] < 2:
        raise ParameterError("path", getattr(path, "shape", path), "an array of shape (2, npoints >= 2)")
    pts = np.asarray(points, dtype=float)
    shape = pts.shape[1:]
    pts = pts.reshape(2, -1)
    a = path[:, :-1]
    d = np.diff(path, axis=1)
    L = np.hypot(d[0], d[1])
    s0 = np.concatenate([[0.0], np.cumsum(L)])[:-1]
    L2 = np.where(L > 0, L * L, 1.0)
    out = np.empty(pts.shape[1])
    for start in range(0, pts.shape[1], chunk):  # chunks bound the (M, P) temporaries
        p = pts[:, start:start + chunk]
        rx = p[0][:, None] - a[0][None, :]
        ry = p[1][:, None] - a[1][None, :]
        lam = np.clip((rx * d[0] + ry * d[1]) / L2, 0.0, 1.0)
        dist2 = (rx - lam * d[0]) ** 2 + (ry - lam * d[1]) ** 2
        j = np.argmin(dist2, axis=1)
        out[start:start + chunk] = s0[j] + lam[np.arange(j.size), j] * L[j]
    return out.reshape(shape)
