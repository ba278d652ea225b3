"""Local residual and tangent kernels of segment-to-segment penalty contact with Coulomb friction.

:class:`PenaltyKernel` (a mixin of :class:`~crackkit.contact.segment.ContactPair`)
evaluates the residual of every point on the nodes of its slave and master
facets, vectorised and complex-step safe, and its exact tangent by complex-step
differentiation of that residual (the formulation is in
:mod:`~crackkit.contact.segment`).
"""
from __future__ import annotations

import numpy as np

from .events import _return_map, _switch
from .points import PointSet, _tile
from .search import project, shape
from .smoothing import hermite_control

__all__ = ["PenaltyKernel"]


def _transpose_apply(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``M_c^T v`` ``(n, c, 2)`` of 2 x 2 blocks ``M`` ``(n, c, 2, 2)`` and vectors ``v`` ``(n, 2)``.

    Written out (the ``einsum`` of the same contraction is several times slower on complex input).
    """
    return M[:, :, 0, :] * v[:, None, 0, None] + M[:, :, 1, :] * v[:, None, 1, None]


class PenaltyKernel:
    """Local residual, tangent and point values of a contact pair (a mixin of
    :class:`~crackkit.contact.segment.ContactPair`)."""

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
        lam = pts.lam if len(pts.lam) == len(g) else np.zeros(len(g))
        # augmented Lagrangian (:mod:`~crackkit.contact.augmented`): p = <lam - eps g>, pure penalty at lam = 0
        closed = _switch(np.real(g) - lam / self.eps, pts.lock_a, self.gap_band * self.slave.L0[pts.facet])
        p = np.where(closed, lam - self.eps * g, 0.0 * g)
        wj = pts.w * j
        # the potential density (<lam - eps g>^2 - lam^2) / (2 eps) times the variation of the Jacobian
        phi = np.where(closed, (p**2 - lam**2) / (2 * self.eps), 0.0 * g)
        rs = (-(p * wj)[:, None, None] * N[:, :, None] * n[:, None, :]
              + (phi * pts.w)[:, None, None] * dN[:, :, None] * (a / j[:, None])[:, None, :])
        if smooth:
            M = Mfun(eta)
            rm = _transpose_apply(M, (p * wj)[:, None] * n)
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
                rm = rm - _transpose_apply(M, (tau * wj)[:, None] * t)
            else:
                rm = rm - (tau * wj)[:, None, None] * Nm[:, :, None] * t[:, None, :]
            extra = {"tau": tau, "slip": slip & fric_ok, "dg": dg, "S": S, "stretch": stretch}
        r = np.concatenate([rs, rm], axis=1)
        if not full:
            return r
        return r, {"x": x_s, "g": g, "p": p, "wj": wj, "n": n, "t": t, "eta": eta, "closed": closed, **extra}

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
