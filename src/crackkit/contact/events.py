"""Event control of segment-to-segment contact: the frozen gap and stick/slip states and their hysteresis.

:class:`EventControl` (a mixin of :class:`~crackkit.contact.segment.ContactPair`)
keys every point on a fixed grid of the history points of its slave facet,
holds the gap and stick/slip state of an evaluation (:meth:`EventControl.freeze`)
and hands it to the points of the next; :func:`_switch` and :func:`_return_map`
are the contact and friction laws with that state held within hysteresis bands.
"""
from __future__ import annotations

import numpy as np

from .friction import return_map
from .points import PointSet

__all__ = ["EventControl"]


class EventControl:
    """Frozen gap and stick/slip states of a contact pair (a mixin of
    :class:`~crackkit.contact.segment.ContactPair`)."""

    # -- event control --------------------------------------------------------------------
    @property
    def n_keys(self) -> int:
        """Size of the fixed grid of point keys (slave facets times history points)."""
        return len(self.slave.X) * len(self.history.xi)

    def point_keys(self, pts: PointSet) -> np.ndarray:
        """Key of each point on the fixed grid of the history points of its slave facet.

        Fixed quadrature points (frictional, node-to-segment) are their own
        keys; segmented points (which move with the segmentation) take the key
        of the nearest history point, so the states of two evaluations compare.
        """
        hxi = self.history.xi
        k = np.argmin(np.abs(pts.xi[:, None] - hxi[None, :]), axis=1) if len(pts.xi) else np.zeros(0, np.int64)
        return pts.facet * len(hxi) + k

    def key_state(self, pts: PointSet | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(closed, slipping)`` on the key grid (a key is closed if any of its points is)."""
        pts = self.last if pts is None else pts
        n = self.n_keys
        if pts is None or len(pts.facet) == 0:
            return np.zeros(n, bool), np.zeros(n, bool)
        keys = self.point_keys(pts)
        closed = pts.closed if len(pts.closed) == len(keys) else pts.p > 0
        act = np.bincount(keys, weights=closed.astype(float), minlength=n) > 0
        slip = np.bincount(keys, weights=(closed & pts.slip).astype(float), minlength=n) > 0
        return act, slip & (self.mu > 0)

    def freeze(self, frozen: bool) -> None:
        """Hold (True) the gap and stick/slip state of the last evaluation, or release it (False).

        While held, a point switches only beyond the hysteresis bands: a closed
        point opens when ``g > gap_band h``, an open one closes when ``g <
        -gap_band h`` (so no penetration deeper than the band is ever ignored);
        a sticking point slips when ``|tau_trial| > (1 + slip_band) mu p``, a
        slipping one sticks when ``|tau_trial| < (1 - slip_band) mu p``.
        """
        self._frozen = self.key_state() if frozen and self.last is not None else None

    def _locks(self, pts: PointSet) -> None:
        """Set the frozen states of the points (``-1``: free)."""
        n = len(pts.facet)
        if self._frozen is None or n == 0:
            pts.lock_a = np.full(n, -1, np.int8)
            pts.lock_s = np.full(n, -1, np.int8)
            return
        act, slip = self._frozen
        keys = self.point_keys(pts)
        ok = keys < len(act)
        kk = np.where(ok, keys, 0)
        pts.lock_a = np.where(ok, act[kk], False).astype(np.int8)
        pts.lock_s = np.where(ok, slip[kk], False).astype(np.int8)


def _switch(g: np.ndarray, lock: np.ndarray, band: np.ndarray | float) -> np.ndarray:
    """Closed gaps: free points (``lock < 0``) ``g <= 0``; held closed (1) ``g <= band``; held open (0) ``g < -band``."""
    lock = _lock_like(lock, g)
    return np.where(lock < 0, g <= 0, np.where(lock == 1, g <= band, g < -band))


def _lock_like(lock: np.ndarray, value: np.ndarray) -> np.ndarray:
    return lock if len(lock) == len(value) else np.full(len(value), -1, np.int8)


def _return_map(tau_trial: np.ndarray, p: np.ndarray, mu: float, lock: np.ndarray, band: float):
    """:func:`~crackkit.contact.friction.return_map` with the stick/slip state held within ``band``.

    Free points (``lock < 0``) follow the Coulomb criterion; a point held
    sticking (0) slips only when ``|tau_trial| > (1 + band) mu p``, one held
    slipping (1) sticks only when ``|tau_trial| < (1 - band) mu p``. Tension
    (``p < 0``, a point held closed just beyond contact) gives no friction limit.
    """
    lock = _lock_like(lock, np.real(tau_trial))
    if not np.any(lock >= 0):
        return return_map(tau_trial, p, mu)
    tr = np.real(tau_trial)
    s = np.sign(tr)
    limit = mu * np.where(np.real(p) > 0, p, 0.0 * p)
    lim = np.real(limit)
    slip = np.where(lock < 0, np.abs(tr) > lim,
                    np.where(lock == 1, np.abs(tr) > (1 - band) * lim, np.abs(tr) > (1 + band) * lim))
    tau = np.where(slip, s * limit, tau_trial)
    dg = np.where(slip, s * tau_trial - limit, 0.0)
    return tau, slip, dg
