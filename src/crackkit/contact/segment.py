"""Segment-to-segment (mortar-segmented) penalty contact with Coulomb friction.

Formulation
-----------
One slave and one master surface per :class:`ContactPair` (a rigid surface
is always the master). On every search (every Newton iteration) each slave
facet is cut at the projections of the ends of the master facets facing it
(mortar segmentation), and every piece gets ``n_gauss`` Gauss points. A Gauss
point ``x_s`` (current configuration) is projected onto its closest master
facet, ``eta`` its parameter, ``n`` the master's outward normal, and

``g = (x_s - x_m(eta)) . n``, ``p = eps_N <-g>``.

The contact virtual work is the variation of the penalty potential
``Pi_N = sum_gp eps_N/2 <-g>^2 w j`` (``j`` the current slave Jacobian, so the
pressure is a true (Cauchy) traction per current length) plus the friction
traction ``tau`` of :func:`~crackkit.contact.friction.return_map` acting along
the master tangent ``t``::

    r_slave_a  = -p N_a n w j + p^2/(2 eps_N) w dj/dx_a + tau N_a t w j
    r_master_b = +p M_b n w j                           - tau M_b t w j

Because the integrand is smooth on each piece, the integration is exact for
polynomial fields on straight interfaces, so a uniform pressure crosses
non-matching meshes exactly (the contact patch test). ``scheme="nts"`` puts
the points on the slave nodes instead (trapezoid / Simpson weights, no
segmentation): the classical node-to-segment scheme, kept for comparison,
which fails that test.

Tangent
-------
The local residual of each point depends on the nodes of its slave facet and
of its master facet only. Its exact Jacobian (geometric stiffness,
curvature, change of the closest point and of the Jacobian, friction
direction and the stick/slip branches) is taken by *complex-step
differentiation* of the vectorised local residual: one complex evaluation per
local node coordinate, no subtractive cancellation, exact to round-off. The
frictionless tangent is the Hessian of ``Pi_N`` and is symmetrised; with
friction the tangent is non-symmetric and is factorised as such.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError
from .bodies import Surface
from .friction import FrictionHistory, return_map
from .search import (candidate_pairs, closest_master, facet_boxes, inside_test, master_boxes, nearest_master, project,
                     segment_breaks, shape)
from .smoothing import SMOOTHING, full_basis, hermite_control, patch_nodes, topology

__all__ = ["ContactPair", "PointSet"]

_GAUSS = {n: np.polynomial.legendre.leggauss(n) for n in range(1, 9)}


@dataclass
class PointSet:
    """Slave points of one evaluation (real values, for output and bookkeeping)."""

    facet: np.ndarray
    xi: np.ndarray
    w: np.ndarray
    master: np.ndarray
    eta: np.ndarray
    x: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    gap: np.ndarray = field(default_factory=lambda: np.zeros(0))
    p: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tau: np.ndarray = field(default_factory=lambda: np.zeros(0))
    wj: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slip: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    dgamma: np.ndarray = field(default_factory=lambda: np.zeros(0))
    normal: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    tangent: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    S: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stretch: np.ndarray = field(default_factory=lambda: np.ones(0))
    #: -1 / +1: inside the master body at a sharp vertex (the start / end of ``master``), else 0
    vertex: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    #: the point was found inside the master body by the inside test
    inside: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    #: frozen gap state (event control): -1 free, 0 held open, 1 held closed
    lock_a: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    #: frozen friction state (event control): -1 free, 0 held sticking, 1 held slipping
    lock_s: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int8))
    #: the point carries a force (closed gap; with event control the frozen state decides)
    closed: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    @property
    def active(self) -> np.ndarray:
        return self.p > 0


class ContactPair:
    """Contact of a slave surface on a master surface.

    Parameters
    ----------
    slave, master : Surface
    mu : float
        Coulomb friction coefficient.
    penalty : float
        Normal penalty ``eps_N`` (pressure per penetration).
    penalty_t : float, optional
        Tangential (stick) penalty ``eps_T``; default ``eps_N``.
    scheme : {"sts", "nts"}
        Segmented Gauss points (default) or slave nodes.
    n_gauss : int, optional
        Gauss points per segment (default 3 for straight, 4 for quadratic facets).
    segmented : bool, optional
        Cut the slave facets at the projected master facet ends (mortar
        segmentation). Default: for frictionless pairs. A frictional pair
        keeps fixed Gauss points on each slave facet instead (``2 n_gauss``
        of them), so that the friction history lives exactly at its
        quadrature points (interpolating the elastic slip to moving points
        biases the dissipation where the pressure is strongly curved).
    reach : float, optional
        Search distance; default half the larger median facet length.
    cos_max : float
        A slave point only sees master facets whose outward normal makes an
        angle of more than ``arccos(cos_max)`` (120 degrees) with its own: this
        keeps points off the back of thin bodies and off the far side of
        convex master corners (a wedge tip), where a closest-point projection
        exists but is not a contact. Only points *outside* the master body
        are filtered: a point inside it (signed distance at its nearest master
        point, :func:`~crackkit.contact.search.inside_test`) is always taken,
        at its nearest master point, whatever its normal and depth.
    smoothing : {"none", "hermite"}
        Master geometry: the facets themselves (``"none"``, the default: a
        polygon for straight facets) or a C1 (G1) smoothing of the master
        nodes (``"hermite"``): cubic Hermite segments for straight facets,
        quartics through the three nodes of quadratic ones, with end tangents
        shared at every vertex (:mod:`~crackkit.contact.smoothing`), so that
        the normal and the closest point vary continuously along the surface.
        The tangent stays exact (complex step over the nodes of the facet and
        of its two neighbours).
    corner_deg : float
        With smoothing, vertices where the master facets turn by more than
        this (reference configuration) stay sharp corners.
    inside_test : bool
        Find every slave point inside the master body (default ``True``).
    name : str
    """

    def __init__(self, slave: Surface, master: Surface, *, mu: float = 0.0, penalty: float,
                 penalty_t: float | None = None, scheme: str = "sts", n_gauss: int | None = None,
                 segmented: bool | None = None, reach: float | None = None, cos_max: float = -0.5,
                 smoothing: str = "none", corner_deg: float = 45.0, inside_test: bool = True,
                 name: str = ""):
        if slave.owner < 0:
            raise ParameterError("slave", slave.label, "a deformable body's surface (rigid surfaces are masters)")
        if not (mu >= 0):
            raise ParameterError("mu", mu, "a friction coefficient >= 0")
        if not (penalty > 0):
            raise ParameterError("penalty", penalty, "a penalty > 0")
        if scheme not in ("sts", "nts"):
            raise ParameterError("scheme", scheme, "'sts' (segment-to-segment) or 'nts' (node-to-segment)")
        if smoothing not in SMOOTHING:
            raise ParameterError("smoothing", smoothing, "one of " + ", ".join(map(repr, SMOOTHING)))
        if not (0.0 < corner_deg < 180.0):
            raise ParameterError("corner_deg", corner_deg, "an angle in (0, 180) degrees")
        self._smoothing = smoothing
        self.corner_deg = float(corner_deg)
        self.inside_test = bool(inside_test)
        self.slave, self.master = slave, master
        self.mu = float(mu)
        self.eps = float(penalty)
        self.eps_t = float(penalty if penalty_t is None else penalty_t)
        self.scheme = scheme
        self.n_gauss = n_gauss or (4 if slave.nn == 3 else 3)
        self.reach = float(reach if reach is not None else 0.5 * max(slave.h, master.h))
        self.cos_max = float(cos_max)
        self.name = name or f"{slave.label}->{master.label}"
        ns = slave.nn
        if scheme == "nts":
            self._nodal_xi = np.array([-1.0, 1.0, 0.0][:ns])
            self._nodal_w = np.array([1.0, 1.0])if ns == 2 else np.array([1 / 3, 1 / 3, 4 / 3])
            hxi = np.sort(self._nodal_xi)
            self.segmented = False
        else:
            self.segmented = (self.mu == 0) if segmented is None else bool(segmented)
            if self.segmented:
                hxi = np.linspace(-1.0, 1.0, 5)
            else:
                self._fixed_xi, self._fixed_w = _GAUSS[min(2 * self.n_gauss, 8)]
                hxi = self._fixed_xi
        self.history = FrictionHistory.empty(len(slave.X), hxi)
        self.dissipation = 0.0
        self.last: PointSet | None = None
        self._prev_master: np.ndarray | None = None
        #: event control (:meth:`freeze`): hysteresis bands on the gap (times the slave element
        #: size) and on the slip criterion (relative to ``mu p``)
        self.gap_band = 1e-4
        self.slip_band = 0.02
        self._frozen: tuple[np.ndarray, np.ndarray] | None = None
        #: points x local coordinates evaluated at once by the complex-step tangent
        self._chunk = 20000

    # -- master geometry ------------------------------------------------------------
    @property
    def master(self) -> Surface:
        return self._master

    @master.setter
    def master(self, surface: Surface) -> None:
        self._master = surface
        self._topology()

    @property
    def smoothing(self) -> str:
        """Master geometry, ``"none"`` (the facets) or ``"hermite"`` (C1 smoothing); settable."""
        return self._smoothing

    @smoothing.setter
    def smoothing(self, mode: str) -> None:
        if mode not in SMOOTHING:
            raise ParameterError("smoothing", mode, "one of " + ", ".join(map(repr, SMOOTHING)))
        self._smoothing = mode
        self._topology()

    def _topology(self) -> None:
        m = self._master
        smooth = self._smoothing == "hermite"
        self.topo = topology(m.X, m.verts, m.L0, smooth=smooth, corner_deg=self.corner_deg)
        self._basis = full_basis(m.nn) if smooth else None

    def control(self, xm: np.ndarray) -> np.ndarray:
        """Current master geometry of every facet: its nodes, or with smoothing its control arrays."""
        if self._basis is None:
            return xm
        P = patch_nodes(xm, self.topo, np.arange(len(xm)))
        return hermite_control(P, self.master.nn, self.topo.w_prev, self.topo.w_next)

    def _patch(self, xm: np.ndarray, facets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Master nodes and dofs seen by the points of ``facets``: the facet, with smoothing its neighbours too."""
        if self._basis is None:
            return xm[facets], self.master.dofs[facets]
        return patch_nodes(xm, self.topo, facets, self.master.dofs)

    def reset(self) -> None:
        """Forget the friction history and the dissipation (a fresh start)."""
        self.history = FrictionHistory.empty(len(self.slave.X), self.history.xi)
        self.dissipation = 0.0
        self.last = None
        self._prev_master = None
        self._frozen = None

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

    # -- geometry -------------------------------------------------------------------
    def positions(self, u: np.ndarray, rigid_offset: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        xs = self.slave.current(u)
        xm = self.master.current(u, rigid_offset)
        return xs, xm

    def _candidates(self, xs, xm):
        return candidate_pairs(facet_boxes(xs, self.reach), master_boxes(xm, self.master.nn, self.reach))

    def _deep(self, xs: np.ndarray, xm: np.ndarray, pair_s: np.ndarray) -> np.ndarray:
        """Slave facets without candidates inside the master's bounding box (they may lie deep inside it)."""
        if not self.inside_test or len(xm) == 0:
            return np.zeros(0, np.int64)
        bm = master_boxes(xm, self.master.nn, 0.0)
        lo, hi = bm[:, :2].min(axis=0), bm[:, 2:].max(axis=0)
        bs = facet_boxes(xs, 0.0)
        touch = np.all(bs[:, :2] <= hi, axis=1) & np.all(bs[:, 2:] >= lo, axis=1)
        touch[pair_s] = False
        f = np.nonzero(touch)[0]
        if len(f) == 0:
            return f
        # no master facet within reach: the facet does not cross the master surface, so it lies
        # wholly inside or outside the master body; its midpoint tells which
        N, _, _ = shape(xs.shape[1], np.zeros(len(f)))
        mid = np.einsum("na,naj->nj", N, xs[f])
        f1, e1, _ = nearest_master(mid, xm, self.master.nn, basis=self._basis)
        state, _, _ = inside_test(mid, xm, self.master.nn, f1, e1, self.topo.prev, self.topo.next,
                                  self.topo.link_prev, self.topo.link_next, self._basis)
        return f[state == 1]

    def quadrature(self, xs: np.ndarray, xm: np.ndarray, pair_s: np.ndarray, pair_m: np.ndarray,
                   extra: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Slave points ``(facet, xi, w)`` of the facets that have candidates (and of ``extra`` facets)."""
        facets = np.unique(pair_s if extra is None else np.concatenate([pair_s, extra]))
        if len(facets) == 0:
            e = np.zeros(0)
            return np.zeros(0, np.int64), e, e
        if self.scheme == "nts" or not self.segmented:
            xi0, w0 = (self._nodal_xi, self._nodal_w) if self.scheme == "nts" else (self._fixed_xi, self._fixed_w)
            k = len(xi0)
            return np.repeat(facets, k), np.tile(xi0, len(facets)), np.tile(w0, len(facets))
        bf, bxi = segment_breaks(xs, xm, pair_s, pair_m, self.reach)
        f = np.concatenate([facets, facets, bf])
        x = np.concatenate([-np.ones(len(facets)), np.ones(len(facets)), bxi])
        o = np.lexsort((x, f))
        f, x = f[o], x[o]
        same = f[1:] == f[:-1]
        a, b = x[:-1][same], x[1:][same]
        fs = f[:-1][same]
        keep = b - a > 1e-10
        a, b, fs = a[keep], b[keep], fs[keep]
        gx, gw = _GAUSS[self.n_gauss]
        xi = (0.5 * (a + b))[:, None] + (0.5 * (b - a))[:, None] * gx[None, :]
        w = (0.5 * (b - a))[:, None] * gw[None, :]
        return np.repeat(fs, self.n_gauss), xi.ravel(), w.ravel()

    def search(self, xs: np.ndarray, xm: np.ndarray, facet=None, xi=None, w=None) -> PointSet:
        """Points (segmented quadrature, or the given ones) with their master facets."""
        xm = self.control(xm)
        pair_s, pair_m = self._candidates(xs, xm)
        if facet is None:
            facet, xi, w = self.quadrature(xs, xm, pair_s, pair_m, self._deep(xs, xm, pair_s))
        N, dN, _ = shape(self.slave.nn, xi)
        ps = np.einsum("na,naj->nj", N, xs[facet])
        a = np.einsum("na,naj->nj", dN, xs[facet])
        nrm = np.stack([a[:, 1], -a[:, 0]], axis=1) / np.linalg.norm(a, axis=1)[:, None]
        key = prefer = None
        if not self.segmented:  # fixed points: remember their master facets (hysteresis at kinks)
            xi0 = self._nodal_xi if self.scheme == "nts" else self._fixed_xi
            k = np.argmin(np.abs(xi[:, None] - xi0[None, :]), axis=1)
            key = facet * len(xi0) + k
            if self._prev_master is None or len(self._prev_master) != len(self.slave.X) * len(xi0):
                self._prev_master = np.full(len(self.slave.X) * len(xi0), -1, np.int64)
            prefer = self._prev_master[key]
        hit = closest_master(ps, nrm, facet, xm, pair_s, pair_m, self.reach, cos_max=self.cos_max,
                             prefer=prefer, basis=self._basis, nn=self.master.nn, topo=self.topo,
                             inside=self.inside_test)
        if key is not None:
            self._prev_master[key] = hit.master
        ok = hit.master >= 0
        pts = PointSet(facet[ok], xi[ok], w[ok], hit.master[ok], hit.eta[ok], vertex=hit.vertex[ok],
                       inside=hit.inside[ok])
        self._locks(pts)
        return pts

    # -- local residual (complex-step safe) -----------------------------------------------
    def _anchors(self, pts: PointSet):
        Sa, ch = self.history.interpolate(pts.facet, pts.xi)
        ok = np.isfinite(Sa) & (ch >= 0) & (ch == self.master.chain[pts.master])
        return np.where(ok, Sa, 0.0), ok

    def _local(self, xs, xm, pts: PointSet, Sa, fric_ok, full: bool = False):
        ns = xs.shape[1]
        N, dN, _ = shape(ns, pts.xi)
        x_s = np.einsum("na,naj->nj", N, xs)
        a = np.einsum("na,naj->nj", dN, xs)
        j = np.sqrt(np.einsum("nj,nj->n", a, a))
        nm = self.master.nn
        smooth = self._basis is not None and xm.shape[1] == 3 * nm
        vtx = pts.vertex if len(pts.vertex) == len(pts.eta) else np.zeros(len(pts.eta), np.int8)
        eta = pts.eta.astype(x_s.dtype)
        its = 3 if np.iscomplexobj(x_s) else 12
        if smooth:  # C1 master: control arrays of the patch [previous, facet, next]
            m = pts.master
            Y, Mfun = hermite_control(xm, nm, self.topo.w_prev[m], self.topo.w_next[m], jacobian=True)
            eta = project(x_s, Y, eta, iters=its, basis=self._basis)
            eta = np.where(vtx != 0, vtx.astype(float), eta)
            Nm, dNm, _ = self._basis(eta)
            geo = Y
        else:
            if xm.shape[1] == 3:
                eta = project(x_s, xm, eta, iters=its)
            else:
                eta = project(x_s, xm)
            eta = np.where(vtx != 0, vtx.astype(float), eta)
            Nm, dNm, _ = shape(xm.shape[1], eta)
            geo = xm
        x_m = np.einsum("nb,nbj->nj", Nm, geo)
        tau_v = np.einsum("nb,nbj->nj", dNm, geo)
        l = np.sqrt(np.einsum("nj,nj->n", tau_v, tau_v))
        t = tau_v / l[:, None]
        n = np.stack([t[:, 1], -t[:, 0]], axis=1)
        if np.any(vtx != 0):  # inside at a sharp vertex: the gap is minus the distance to it
            at = (vtx != 0)[:, None]
            dv = x_m - x_s
            dl = np.sqrt(np.einsum("nj,nj->n", dv, dv))
            nv = dv / np.where(vtx != 0, dl, 1.0)[:, None]
            n = np.where(at, nv, n)
            t = np.where(at, np.stack([-n[:, 1], n[:, 0]], axis=1), t)
        g = np.einsum("nj,nj->n", x_s - x_m, n)
        closed = _switch(np.real(g), pts.lock_a, self.gap_band * self.slave.L0[pts.facet])
        p = np.where(closed, -self.eps * g, 0.0 * g)
        wj = pts.w * j
        rs = (-(p * wj)[:, None, None] * N[:, :, None] * n[:, None, :]
              + (p**2 / (2 * self.eps) * pts.w)[:, None, None] * dN[:, :, None] * (a / j[:, None])[:, None, :])
        if smooth:
            M = Mfun(eta)
            rm = np.einsum("ncij,ni->ncj", M, (p * wj)[:, None] * n)
        else:
            rm = (p * wj)[:, None, None] * Nm[:, :, None] * n[:, None, :]
        extra = {}
        if self.mu > 0:
            m = pts.master
            half = 0.5 * self.master.L0[m]
            S = self.master.S0[m] + (eta + 1.0) * half
            stretch = l / half
            dS = np.real(S) - Sa
            Lc = self.master.chain_length[self.master.chain[m]]
            wrap = np.where(self.master.chain_closed[self.master.chain[m]], Lc * np.round(dS / Lc), 0.0)
            gT = stretch * (S - Sa - wrap)
            tau, slip, dg = _return_map(self.eps_t * gT, p, self.mu, pts.lock_s, self.slip_band)
            tau = np.where(fric_ok, tau, 0.0 * tau)
            dg = np.where(fric_ok, dg, 0.0)
            rs = rs + (tau * wj)[:, None, None] * N[:, :, None] * t[:, None, :]
            if smooth:
                rm = rm - np.einsum("ncij,ni->ncj", M, (tau * wj)[:, None] * t)
            else:
                rm = rm - (tau * wj)[:, None, None] * Nm[:, :, None] * t[:, None, :]
            extra = {"tau": tau, "slip": slip & fric_ok, "dg": dg, "S": S, "stretch": stretch}
        r = np.concatenate([rs, rm], axis=1)
        if not full:
            return r
        return r, {"x": x_s, "g": g, "p": p, "wj": wj, "n": n, "t": t, "eta": eta, "closed": closed, **extra}

    # -- evaluation ----------------------------------------------------------------------
    def evaluate(self, u: np.ndarray, rigid_offset: np.ndarray | None = None, tangent: bool = True
                 ) -> tuple[np.ndarray, np.ndarray, tuple | None, PointSet]:
        """Contact residual (global dofs and values), tangent triplets and the point set.

        Returns
        -------
        (dofs, values, (rows, cols, data) or None, points)
        """
        xs, xm = self.positions(u, rigid_offset)
        pts = self.search(xs, xm)
        Sa, fok = self._anchors(pts)
        XS = xs[pts.facet]
        XM, mdofs = self._patch(xm, pts.master)
        r, aux = self._local(XS, XM, pts, Sa, fok, full=True)
        self._fill(pts, aux)
        ldofs = np.concatenate([self.slave.dofs[pts.facet], mdofs], axis=1)
        act = aux["closed"]
        nloc = ldofs.shape[1] * ldofs.shape[2]
        ld = ldofs[act].reshape(int(act.sum()), nloc)
        vals = r[act].reshape(ld.shape)
        trip = None
        if tangent and act.any():
            trip = self._tangent(XS[act], XM[act], _subset(pts, act), Sa[act], fok[act], ld)
        return ld.ravel(), vals.ravel(), trip, pts

    def _tangent(self, XS, XM, pts, Sa, fok, ld):
        q = np.concatenate([XS, XM], axis=1).astype(complex)  # (np, nnode, 2)
        nsn = XS.shape[1]
        npt, nnode, _ = q.shape
        nloc = 2 * nnode
        h = 1e-30 * max(1.0, float(np.abs(np.real(q)).max()))
        K = np.zeros((npt, nloc, nloc))
        # one complex evaluation of all (point, local coordinate) perturbations at once, in chunks
        cols = np.nonzero(~np.all(ld < 0, axis=0))[0]
        rep = max(1, min(len(cols), self._chunk // max(npt, 1)))
        for c0 in range(0, len(cols), rep):
            cc = cols[c0:c0 + rep]
            nc = len(cc)
            Q = np.repeat(q[None], nc, axis=0)
            Q[np.arange(nc), :, cc // 2, cc % 2] += 1j * h
            Q = Q.reshape(nc * npt, nnode, 2)
            r = self._local(Q[:, :nsn], Q[:, nsn:], _tile(pts, nc), np.tile(Sa, nc), np.tile(fok, nc))
            K[:, :, cc] = np.moveaxis(np.imag(r).reshape(nc, npt, nloc), 0, 2) / h
        if self.mu == 0:
            K = 0.5 * (K + np.swapaxes(K, 1, 2))
        rows = np.broadcast_to(ld[:, :, None], K.shape)
        cols = np.broadcast_to(ld[:, None, :], K.shape)
        ok = (rows >= 0) & (cols >= 0)
        return rows[ok], cols[ok], K[ok]

    def _fill(self, pts: PointSet, aux: dict) -> None:
        pts.x = np.real(aux["x"])
        pts.gap = np.real(aux["g"])
        pts.p = np.real(aux["p"])
        pts.wj = np.real(aux["wj"])
        pts.normal = np.real(aux["n"])
        pts.tangent = np.real(aux["t"])
        pts.eta = np.real(aux["eta"])
        pts.closed = np.asarray(aux["closed"], bool)
        if "tau" in aux:
            pts.tau = np.real(aux["tau"])
            pts.slip = np.asarray(aux["slip"])
            pts.dgamma = np.real(aux["dg"]) / self.eps_t
            pts.S = np.real(aux["S"])
            pts.stretch = np.real(aux["stretch"])
        else:
            pts.tau = np.zeros(len(pts.p))
            pts.slip = pts.p > 0
            pts.dgamma = np.zeros(len(pts.p))
        self.last = pts

    # -- step bookkeeping --------------------------------------------------------------------
    def stored_energy(self, pts: PointSet | None = None) -> float:
        """Penalty energy ``sum w j (p^2 / 2 eps_N + tau^2 / 2 eps_T)``."""
        pts = self.last if pts is None else pts
        if pts is None or len(pts.p) == 0:
            return 0.0
        return float(np.sum(pts.wj * (pts.p**2 / (2 * self.eps) + pts.tau**2 / (2 * self.eps_t))))

    def commit(self, u: np.ndarray, rigid_offset: np.ndarray | None = None) -> float:
        """Accept the converged state: dissipation of the step, then new anchors. Returns the step's ``U_f``."""
        pts = self.last
        dU = 0.0
        if self.mu > 0 and pts is not None and len(pts.p):
            tau_old, _ = self.history.interpolate(pts.facet, pts.xi, "tau")
            tau_old = np.where(np.isfinite(tau_old), tau_old, 0.0)
            dU = float(np.sum(pts.wj * 0.5 * (np.abs(pts.tau) + tau_old) * pts.dgamma))
        self.dissipation += dU
        if self.mu == 0:
            return dU
        xs, xm = self.positions(u, rigid_offset)
        hist = self.history
        nf, nh = hist.anchor.shape
        facet = np.repeat(np.arange(nf), nh)
        xi = np.tile(hist.xi, nf)
        hp = self.search(xs, xm, facet, xi, np.ones(len(facet)))
        new = FrictionHistory.empty(nf, hist.xi)
        new.slip = hist.slip.copy()
        if len(hp.facet):
            Sa, fok = self._anchors(hp)
            _, aux = self._local(xs[hp.facet], self._patch(xm, hp.master)[0], hp, Sa, fok, full=True)
            tau = np.real(aux["tau"])
            stretch = np.real(aux["stretch"])
            S = np.real(aux["S"])
            k = np.searchsorted(hist.xi, hp.xi)
            k = np.clip(k, 0, nh - 1)
            new.anchor[hp.facet, k] = S - tau / (self.eps_t * stretch)
            new.chain[hp.facet, k] = self.master.chain[hp.master]
            new.slip[hp.facet, k] += np.real(aux["dg"]) / self.eps_t
            new.tau[hp.facet, k] = np.abs(tau)
        self.history = new
        return dU

    def rebuild(self, slave: Surface | None = None, master: Surface | None = None) -> None:
        """New surfaces after remeshing; history moved to the nearest old history point (current positions)."""
        from scipy.spatial import cKDTree

        old_hist, old_slave = self.history, self.slave
        if slave is not None:
            self.slave = slave
        if master is not None:
            self.master = master
        nf_new = len(self.slave.X)
        new = FrictionHistory.empty(nf_new, old_hist.xi)
        if slave is not None and np.isfinite(old_hist.anchor).any() and master is None:
            N, _, _ = shape(old_slave.nn, old_hist.xi)
            Xo = np.einsum("ha,faj->fhj", N, old_slave.X).reshape(-1, 2)
            N2, _, _ = shape(self.slave.nn, new.xi)
            Xn = np.einsum("ha,faj->fhj", N2, self.slave.X).reshape(-1, 2)
            _, idx = cKDTree(Xo).query(Xn)
            new.anchor = old_hist.anchor.reshape(-1)[idx].reshape(new.anchor.shape)
            new.chain = old_hist.chain.reshape(-1)[idx].reshape(new.chain.shape)
            new.slip = old_hist.slip.reshape(-1)[idx].reshape(new.slip.shape)
            new.tau = old_hist.tau.reshape(-1)[idx].reshape(new.tau.shape)
        self.history = new

    def forces(self, pts: PointSet | None = None) -> dict:
        """Resultants on the slave: normal force, tangential force and the force vector."""
        pts = self.last if pts is None else pts
        if pts is None or len(pts.p) == 0:
            return {"normal": 0.0, "tangential": 0.0, "fx": 0.0, "fy": 0.0, "active": 0, "slipping": 0,
                    "max_penetration": 0.0, "max_elastic_slip": 0.0}
        f = (pts.wj * pts.p)[:, None] * pts.normal - (pts.wj * pts.tau)[:, None] * pts.tangent
        act = pts.p > 0
        return {"normal": float(np.sum(pts.wj * pts.p)), "tangential": float(np.sum(pts.wj * pts.tau)),
                "fx": float(f[:, 0].sum()), "fy": float(f[:, 1].sum()), "active": int(act.sum()),
                "slipping": int((pts.slip & act).sum()),
                "max_penetration": float(max(0.0, -pts.gap.min())) if len(pts.gap) else 0.0,
                # the stick regularisation: reversible tangential slip |tau| / eps_T
                "max_elastic_slip": float(np.abs(pts.tau).max() / self.eps_t) if len(pts.tau) else 0.0}


def _tile(pts: PointSet, k: int) -> PointSet:
    """``k`` copies of the points, one after the other (batched complex-step perturbations)."""
    vtx = pts.vertex if len(pts.vertex) == len(pts.eta) else np.zeros(len(pts.eta), np.int8)
    return PointSet(np.tile(pts.facet, k), np.tile(pts.xi, k), np.tile(pts.w, k), np.tile(pts.master, k),
                    np.tile(pts.eta, k), vertex=np.tile(vtx, k), lock_a=np.tile(_lock(pts.lock_a, pts), k),
                    lock_s=np.tile(_lock(pts.lock_s, pts), k))


def _subset(pts: PointSet, sel: np.ndarray) -> PointSet:
    vtx = pts.vertex[sel] if len(pts.vertex) == len(pts.eta) else np.zeros(int(np.count_nonzero(sel)), np.int8)
    return PointSet(pts.facet[sel], pts.xi[sel], pts.w[sel], pts.master[sel], pts.eta[sel], vertex=vtx,
                    lock_a=_lock(pts.lock_a, pts)[sel], lock_s=_lock(pts.lock_s, pts)[sel])


def _lock(lock: np.ndarray, pts: PointSet) -> np.ndarray:
    """The frozen states of the points, all free (``-1``) when none were set."""
    return lock if len(lock) == len(pts.eta) else np.full(len(pts.eta), -1, np.int8)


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


def assemble_pairs(pairs, u: np.ndarray, ndofs: int, rigid_offsets: list, tangent: bool = True):
    """Sum the residuals and tangents of contact pairs into global arrays."""
    r = np.zeros(ndofs)
    rows, cols, data = [], [], []
    ref = np.zeros(ndofs)
    nonsym = False
    for pr in pairs:
        off = rigid_offsets[-1 - pr.master.owner] if pr.master.owner < 0 else None
        d, v, trip, _ = pr.evaluate(u, off, tangent)
        ok = d >= 0
        r += np.bincount(d[ok], weights=v[ok], minlength=ndofs)
        ref += np.bincount(d[ok], weights=np.abs(v[ok]), minlength=ndofs)
        if trip is not None:
            rows.append(trip[0])
            cols.append(trip[1])
            data.append(trip[2])
            nonsym |= pr.mu > 0
    K = None
    if tangent:
        if rows:
            K = sp.csr_matrix((np.concatenate(data), (np.concatenate(rows), np.concatenate(cols))),
                              shape=(ndofs, ndofs))
        else:
            K = sp.csr_matrix((ndofs, ndofs))
    return r, K, float(np.linalg.norm(ref)), nonsym
