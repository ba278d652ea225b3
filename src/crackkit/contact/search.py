"""Vectorised contact search: candidate facet pairs, projections, segmentation.

Everything here works on *current* positions of surface facets stored as
arrays ``(nf, nn, 2)`` (``nn = 2`` straight facets, ``nn = 3`` quadratic
facets ordered ``[start, end, middle]``, parameter ``xi`` in ``[-1, 1]``).
There is no Python loop over facets or points: candidate pairs come from a
k-d tree on facet centres followed by an exact bounding-box test, and all
projections are Newton iterations on whole arrays. The search is rerun on
every Newton iteration (large sliding), and the facet arrays are rebuilt
whenever a body's mesh changes (see :meth:`crackkit.contact.bodies.Surface`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from .shape import row_dot, shape
from .smoothing import topology

__all__ = ["shape", "facet_boxes", "master_boxes", "candidate_pairs", "project", "segment_breaks", "SearchHit",
           "closest_master", "nearest_master", "inside_test", "PREFER_ETA_TOL"]

#: Hysteresis band of the master facet choice: a slave point keeps the facet of the last
#: evaluation while its projection overshoots that facet's parameter range ``[-1, 1]`` by at most
#: this (the facet is extended by 2.5 % of its length at each end). A point next to a vertex of a
#: kinked master otherwise alternates between the two facets from one Newton iteration to the next
#: (the normal jumps at the vertex) and the iteration orbits the kink.
PREFER_ETA_TOL = 0.05


def facet_boxes(x: np.ndarray, margin: float) -> np.ndarray:
    """Axis-aligned boxes ``(nf, 4)`` = ``(xmin, ymin, xmax, ymax)`` of facets inflated by ``margin``.

    A quadratic facet can bulge beyond its nodes by at most half the offset of
    its middle node from the chord midpoint; that is added.
    """
    lo = x.min(axis=1)
    hi = x.max(axis=1)
    if x.shape[1] == 3:
        bulge = np.linalg.norm(x[:, 2] - 0.5 * (x[:, 0] + x[:, 1]), axis=1)[:, None]
        lo = lo - bulge
        hi = hi + bulge
    return np.hstack([lo - margin, hi + margin])


def candidate_pairs(box_a: np.ndarray, box_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs ``(i, j)`` of overlapping boxes of two sets.

    A k-d tree on the box centres gives every pair whose centres are closer
    than the sum of the largest half-diagonals; the exact overlap test then
    keeps the true candidates.
    """
    if len(box_a) == 0 or len(box_b) == 0:
        e = np.zeros(0, np.int64)
        return e, e
    ca = 0.5 * (box_a[:, :2] + box_a[:, 2:])
    cb = 0.5 * (box_b[:, :2] + box_b[:, 2:])
    ra = 0.5 * np.linalg.norm(box_a[:, 2:] - box_a[:, :2], axis=1).max()
    rb = 0.5 * np.linalg.norm(box_b[:, 2:] - box_b[:, :2], axis=1).max()
    ta, tb = cKDTree(ca), cKDTree(cb)
    pairs = ta.sparse_distance_matrix(tb, ra + rb, output_type="ndarray")
    i = pairs["i"].astype(np.int64)
    j = pairs["j"].astype(np.int64)
    ok = ((box_a[i, 0] <= box_b[j, 2]) & (box_b[j, 0] <= box_a[i, 2])
          & (box_a[i, 1] <= box_b[j, 3]) & (box_b[j, 1] <= box_a[i, 3]))
    return i[ok], j[ok]


def project(p: np.ndarray, xf: np.ndarray, eta0: np.ndarray | None = None, iters: int = 12,
            clip: float = 1.5, basis: Callable | None = None) -> np.ndarray:
    """Closest-point parameters of points ``p`` (n, 2) on facets ``xf`` (n, nn, 2).

    Solves ``(p - x(eta)) . x'(eta) = 0`` by Newton, vectorised; works for
    complex input (complex-step differentiation) when started from the
    converged real solution. Straight facets are solved in one step.

    Parameters
    ----------
    basis : callable, optional
        ``xi -> (N, dN, d2N)`` for the control points ``xf`` (a smoothed
        master, :func:`crackkit.contact.smoothing.full_basis`); default the
        facet's own shape functions. With a basis, the real iteration starts
        from the chord projection and falls back to a Gauss-Newton step where
        the distance is not locally convex (points beyond the centre of curvature).
    """
    nn = xf.shape[1]
    if basis is None and nn == 2:
        a, b = xf[:, 0], xf[:, 1]
        d = b - a
        num = row_dot(p - 0.5 * (a + b), d)
        return 2.0 * num / row_dot(d, d)
    guarded = basis is not None
    if basis is None:
        def basis(e):
            return shape(3, e)
    if eta0 is not None:
        eta = np.array(eta0, dtype=np.result_type(eta0, p))
    elif guarded:
        eta = np.clip(np.real(project(np.real(p), np.real(xf[:, :2]))), -1.0, 1.0)
    else:
        eta = np.zeros(len(p))
    if np.iscomplexobj(p) and not np.iscomplexobj(eta):
        eta = eta.astype(complex)
    if not (np.iscomplexobj(eta) or np.iscomplexobj(xf)):
        # real: iterate only the points still moving; a point whose step falls below 1e-14 (or
        # that is held at the clip bound) has converged and leaves the iteration
        act = np.arange(len(eta))
        pa, xa, ea = p, xf, eta
        for _ in range(iters):
            new = np.clip(ea - _newton_step(pa, xa, ea, basis, guarded), -clip, clip)
            moving = np.abs(new - ea) >= 1e-14   # (before the update: ``ea`` may be a view of ``eta``)
            eta[act] = new
            if not np.any(moving):
                break
            act, pa, xa, ea = act[moving], pa[moving], xa[moving], new[moving]
        return eta
    for _ in range(iters):
        step = _newton_step(p, xf, eta, basis, guarded)
        if not np.iscomplexobj(eta):
            new = np.clip(eta - step, -clip, clip)
            moved = new - eta   # a point held at the clip bound does not move: converged there
            eta = new
            if np.all(np.abs(moved) < 1e-14):
                break
        else:
            eta = eta - step
    return eta


def _newton_step(p: np.ndarray, xf: np.ndarray, eta: np.ndarray, basis: Callable, guarded: bool) -> np.ndarray:
    """Newton step ``f / f'`` of ``f(eta) = (p - x(eta)) . x'(eta)`` (see :func:`project`)."""
    N, dN, d2 = basis(eta)
    x = np.einsum("na,naj->nj", N, xf)
    t = np.einsum("na,naj->nj", dN, xf)
    c = np.einsum("na,naj->nj", d2, xf)
    r = p - x
    f = row_dot(r, t)
    tt = row_dot(t, t)
    df = -tt + row_dot(r, c)
    if guarded and not np.iscomplexobj(df):
        df = np.where(df < -0.1 * tt, df, -tt)
    df = np.where(np.abs(df) > 1e-300, df, -1.0)
    return f / df


def _frame(xf: np.ndarray, eta: np.ndarray, basis: Callable | None = None):
    """Point, tangent ``x'``, unit tangent and outward (right-hand) unit normal on facets."""
    N, dN, _ = shape(xf.shape[1], eta) if basis is None else basis(eta)
    x = np.einsum("na,naj->nj", N, xf)
    tau = np.einsum("na,naj->nj", dN, xf)
    t = tau / np.sqrt(row_dot(tau, tau))[:, None]
    n = np.empty_like(t)
    n[:, 0], n[:, 1] = t[:, 1], -t[:, 0]
    return x, tau, t, n


def segment_breaks(xs: np.ndarray, xm: np.ndarray, i_s: np.ndarray, i_m: np.ndarray,
                   reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Slave parameters where the ends of candidate master facets project (mortar segmentation).

    Parameters
    ----------
    xs, xm : ndarray
        Current slave and master facets ``(nf, nn, 2)``.
    i_s, i_m : ndarray
        Candidate facet pairs.
    reach : float
        Ends farther than this from the slave facet are ignored.

    Returns
    -------
    (facet, xi)
        Slave facet index and parameter in ``(-1, 1)`` of each break, unique.
    """
    if len(i_s) == 0:
        return np.zeros(0, np.int64), np.zeros(0)
    fac = np.concatenate([i_s, i_s])
    pts = np.concatenate([xm[i_m, 0], xm[i_m, 1]])
    xf = xs[fac]
    xi = project(pts, xf)
    x, _, _, _ = _frame(xf, xi)
    d = np.linalg.norm(pts - x, axis=1)
    ok = (xi > -1 + 1e-9) & (xi < 1 - 1e-9) & (d <= reach)
    fac, xi = fac[ok], xi[ok]
    if len(fac) == 0:
        return fac, xi
    key = np.round((xi + 1.0) * 1e10).astype(np.int64)
    _, idx = np.unique(np.stack([fac, key], axis=1), axis=0, return_index=True)
    return fac[idx], xi[idx]


@dataclass
class SearchHit:
    """The master facet found for each slave point (``-1`` where none).

    Attributes
    ----------
    master : ndarray of int
    eta : ndarray
        Master parameter of the closest point.
    gap : ndarray
        Normal gap (negative: penetration); ``inf`` where no master was found.
    vertex : ndarray of int8
        ``-1`` / ``+1``: the point is inside the master body and its closest
        point is the start / end vertex of a sharp (not smoothed) corner of
        ``master``, ``0`` otherwise.
    inside : ndarray of bool
        The point is inside the master body (signed distance test).
    """

    master: np.ndarray
    eta: np.ndarray
    gap: np.ndarray
    vertex: np.ndarray | None = None
    inside: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.master)
        if self.vertex is None:
            self.vertex = np.zeros(n, np.int8)
        if self.inside is None:
            self.inside = np.zeros(n, bool)


def _first_per_point(pt: np.ndarray, *keys: np.ndarray) -> np.ndarray:
    """Index of the first entry of each point after sorting by ``keys`` (last key most significant)."""
    o = np.lexsort(keys + (pt,))
    first = np.r_[True, pt[o][1:] != pt[o][:-1]] if len(o) else np.zeros(0, bool)
    return o[first]


def master_boxes(xm: np.ndarray, nn: int, margin: float) -> np.ndarray:
    """Boxes of master facets or of their control arrays ``[nodes, C_S, C_E]`` (smoothed masters).

    The end corrections of a smoothed facet move its curve off the chord by at
    most ``0.3 (|C_S| + |C_E|)`` (the largest value of the correction functions
    is 0.296); that is added to the box.
    """
    box = facet_boxes(xm[:, :nn], margin)
    if xm.shape[1] > nn:
        bulge = 0.3 * np.linalg.norm(xm[:, nn:], axis=2).sum(axis=1)[:, None]
        box = box + np.hstack([-bulge, -bulge, bulge, bulge])
    return box


def nearest_master(ps: np.ndarray, xm: np.ndarray, nn: int, pt: np.ndarray | None = None,
                   m: np.ndarray | None = None, eta: np.ndarray | None = None, near: float = 0.0,
                   basis: Callable | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest point of a master surface to each point, whatever its normal or depth.

    The candidate pairs ``(pt, m)`` with their (unclipped) projections ``eta``
    give the nearest point of the points they reach; points without one
    closer than ``near`` that lie in the master's bounding box are searched
    over the whole surface: the distance ``r0`` to the nearest master node
    bounds the distance to the surface, so the facets whose box centres lie
    within ``r0`` plus the largest box half-diagonal contain it (k-d trees,
    no loop over points in Python).

    Returns
    -------
    (facet, eta, dist)
        Facet (``-1``: none), *unclipped* parameter (``|eta| > 1``: the closest
        point is the vertex at that end) and distance.
    """
    npt = len(ps)
    best_m = np.full(npt, -1, np.int64)
    best_e = np.zeros(npt)
    best_d = np.full(npt, np.inf)

    def merge(pt_, m_, e_):
        if len(pt_) == 0:
            return
        ec = np.clip(e_, -1.0, 1.0)
        x, _, _, _ = _frame(xm[m_], ec, basis)
        d = np.linalg.norm(ps[pt_] - x, axis=1)
        k = _first_per_point(pt_, d)
        better = d[k] < best_d[pt_[k]]
        k = k[better]
        best_m[pt_[k]], best_e[pt_[k]], best_d[pt_[k]] = m_[k], e_[k], d[k]

    if pt is not None and len(pt):
        merge(pt, m, eta)
    if len(xm) == 0:
        return best_m, best_e, best_d
    box = master_boxes(xm, nn, 0.0)
    # (a point in the box without a candidate within ``near`` is searched over the whole surface)
    lo, hi = box[:, :2].min(axis=0), box[:, 2:].max(axis=0)
    need = (best_d > near) & np.all((ps >= lo) & (ps <= hi), axis=1)
    if np.any(need):
        idx = np.nonzero(need)[0]
        nodes = xm[:, :nn].reshape(-1, 2)
        r0, _ = cKDTree(nodes).query(ps[idx])
        cen = 0.5 * (box[:, :2] + box[:, 2:])
        rad = 0.5 * np.linalg.norm(box[:, 2:] - box[:, :2], axis=1).max()
        lists = cKDTree(cen).query_ball_point(ps[idx], r0 + rad * (1 + 1e-9) + 1e-300)
        cnt = np.fromiter(map(len, lists), np.int64, len(idx))
        if cnt.sum():
            pt2 = np.repeat(idx, cnt)
            m2 = np.concatenate([np.asarray(li, np.int64) for li in lists if len(li)])
            merge(pt2, m2, project(ps[pt2], xm[m2], basis=basis))
    # outside the box and no candidate within ``near``: the candidates' nearest point need not be the
    # surface's; such a point cannot be inside a body the surface bounds -- no nearest point for it
    far = (best_d > near) & ~need
    best_m[far], best_d[far] = -1, np.inf
    return best_m, best_e, best_d


def inside_test(ps: np.ndarray, xm: np.ndarray, nn: int, facet: np.ndarray, eta: np.ndarray,
                prev: np.ndarray, nxt: np.ndarray, linked_prev: np.ndarray | None = None,
                linked_next: np.ndarray | None = None, basis: Callable | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance test at the nearest master points: is each point inside the master body?

    On a facet the sign is that of ``(x - x_m) . n``; at a sharp vertex that of
    ``(x - x_v) . (n_A + n_B)``, the pseudo-normal of the two facets meeting
    there (the angle-weighted pseudo-normal of Baerentzen and Aanaes (2005),
    whose weights are equal in 2D), which decides correctly on both sides of
    convex and concave corners alike. A smoothed vertex has one normal. The
    open end of a chain, where the surface stops, and a cusp (faces folding
    back onto each other, ``n_A + n_B = 0``) decide nothing.

    Returns
    -------
    (state, signed, vertex)
        ``state`` 1 inside, 2 outside, 0 undecided (no master, or an open
        end); the signed distance; ``vertex`` -1 / +1 where the nearest point
        is the start / end vertex of a sharp corner, else 0.
    """
    npt = len(ps)
    state = np.zeros(npt, np.int8)
    signed = np.full(npt, np.inf)
    vertex = np.zeros(npt, np.int8)
    have = facet >= 0
    if not np.any(have):
        return state, signed, vertex
    i = np.nonzero(have)[0]
    f, e = facet[i], eta[i]
    end = np.where(e > 1.0 + 1e-12, 1, np.where(e < -1.0 - 1e-12, -1, 0)).astype(np.int8)
    ec = np.clip(e, -1.0, 1.0)
    x, _, _, n = _frame(xm[f], ec, basis)
    nb = np.where(end > 0, nxt[f], np.where(end < 0, prev[f], f))
    lp = np.zeros(len(f), bool) if linked_prev is None else linked_prev[f]
    ln = np.zeros(len(f), bool) if linked_next is None else linked_next[f]
    smooth_end = ((end > 0) & ln) | ((end < 0) & lp)
    sharp = (end != 0) & (nb >= 0) & ~smooth_end
    pn = n.copy()
    if np.any(sharp):
        k = np.nonzero(sharp)[0]
        _, _, _, n_nb = _frame(xm[nb[k]], -end[k].astype(float), basis)
        pn[k] = n[k] + n_nb
    rel = ps[i] - x
    s = row_dot(rel, pn)
    d = np.linalg.norm(rel, axis=1)
    pl = np.linalg.norm(pn, axis=1)
    decided = (nb >= 0) & (pl > 1e-6)
    s = np.where(sharp, -d * (s < 0) + d * (s >= 0), s)
    state[i] = np.where(decided, np.where(s < 0, 1, 2), 0)
    signed[i] = s
    vertex[i] = np.where(sharp & (s < 0), end, 0)
    return state, signed, vertex


def closest_master(ps: np.ndarray, ns: np.ndarray, owner: np.ndarray, xm: np.ndarray,
                   pair_s: np.ndarray, pair_m: np.ndarray, reach: float,
                   eta_tol: float = 1e-3, cos_max: float = -0.5,
                   prefer: np.ndarray | None = None, *, prefer_tol: float | None = None, basis: Callable | None = None,
                   nn: int | None = None, topo=None, inside: bool = True) -> SearchHit:
    """For each slave point, the best master facet among the candidates of its slave facet.

    Parameters
    ----------
    ps, ns : ndarray (np, 2)
        Slave points and their outward unit normals (current configuration).
    owner : ndarray (np,)
        Slave facet of each point.
    xm : ndarray (nfm, nc, 2)
        Current master facets (or their control arrays, with ``basis``).
    pair_s, pair_m : ndarray
        Candidate (slave facet, master facet) pairs.
    reach : float
        Largest accepted distance of a point outside the master body.
    eta_tol : float
        Accepted overshoot of the master parameter beyond ``[-1, 1]``.
    cos_max : float
        Largest accepted cosine between the slave and master outward normals
        (they must face each other) -- for points *outside* the master body.
    prefer : ndarray (np,), optional
        A master facet per point (``-1``: none) kept whenever it is still
        acceptable: hysteresis at the vertices of a kinked master, where the
        closest facet would otherwise alternate between Newton iterations
        (the normal jumps there) and the iteration orbit the kink.
    prefer_tol : float, optional
        Accepted overshoot of the master parameter of the preferred facet (the
        hysteresis band: the preferred facet is extended by ``prefer_tol / 2``
        of its length at each end); default :data:`PREFER_ETA_TOL`.
    basis : callable, optional
        Shape functions of the control arrays of a smoothed master.
    nn : int, optional
        Nodes per facet (the first ``nn`` entries of ``xm``); default ``xm.shape[1]``.
    topo : Topology, optional
        Facet neighbours (and smoothed ends) of the master, for the pseudo-normals
        of the inside test; default: joined where facet ends coincide.
    inside : bool
        Run the inside test (default). A point inside the master body -- by the
        signed distance at its nearest master point, see :func:`inside_test` --
        is taken whatever its normal and depth, at that nearest point (the
        vertex, ``SearchHit.vertex``, at a sharp corner whose vertex is
        nearest), or at the facet the filters chose if that is as near
        (within ``0.05 reach`` for the preferred facet: the hysteresis); a
        point found outside never gets a penetrating facet. Only outside
        points are subject to ``reach``, ``eta_tol`` and ``cos_max``.
    """
    npt = len(ps)
    hit = SearchHit(np.full(npt, -1, np.int64), np.zeros(npt), np.full(npt, np.inf))
    if npt == 0 or len(xm) == 0:
        return hit
    nn = xm.shape[1] if nn is None else nn
    order = np.argsort(pair_s, kind="stable")
    ps_sorted, pm_sorted = pair_s[order], pair_m[order]
    start = np.searchsorted(ps_sorted, owner, side="left")
    stop = np.searchsorted(ps_sorted, owner, side="right")
    cnt = stop - start
    pt = np.repeat(np.arange(npt), cnt)
    offs = np.arange(len(pt)) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    m = pm_sorted[np.repeat(start, cnt) + offs]
    eta = project(ps[pt], xm[m], basis=basis) if len(pt) else np.zeros(0)
    if len(pt):
        x, _, _, n = _frame(xm[m], eta, basis)
        rel = ps[pt] - x
        g = row_dot(rel, n)
        dist = np.linalg.norm(rel, axis=1)
        over = np.maximum(np.abs(eta) - 1.0, 0.0)
        band = PREFER_ETA_TOL if prefer_tol is None else prefer_tol
        tol = eta_tol if prefer is None else np.where(m == prefer[pt], max(band, eta_tol), eta_tol)
        ok = (over <= tol) & (dist <= reach) & (row_dot(ns[pt], n) <= cos_max)
        if np.any(ok):
            pt_o, m_o, eta_o, g_o, dist_o = pt[ok], m[ok], eta[ok], g[ok], dist[ok]
            other = np.ones(len(pt_o), bool) if prefer is None else (m_o != prefer[pt_o])
            k = _first_per_point(pt_o, dist_o, other)
            sel = pt_o[k]
            hit.master[sel] = m_o[k]
            hit.eta[sel] = eta_o[k]
            hit.gap[sel] = g_o[k]
            dist_sel = np.full(npt, np.inf)
            dist_sel[sel] = dist_o[k]
    if not inside:
        return hit
    if not len(pt) or not np.any(ok):
        dist_sel = np.full(npt, np.inf)
    if topo is None:
        topo = topology(xm[:, :nn], smooth=False)
    lp = getattr(topo, "link_prev", None)
    ln = getattr(topo, "link_next", None)
    # a nearest point farther than 2 reach may lie on a facet that is not a candidate: search all
    f1, e1, d1 = nearest_master(ps, xm, nn, pt, m, eta, near=2.0 * reach, basis=basis)
    state, signed, vertex = inside_test(ps, xm, nn, f1, e1, topo.prev, topo.next, lp, ln, basis)
    has = hit.master >= 0
    band = 1e-9 * reach + (0.05 * reach * (hit.master == prefer) if prefer is not None else 0.0)
    keep = has & (hit.gap < 0) & (dist_sel <= d1 + band)
    new = (state == 1) & ~keep
    hit.master[new] = f1[new]
    hit.eta[new] = np.where(vertex[new] != 0, vertex[new], np.clip(e1[new], -1.0, 1.0))
    hit.gap[new] = np.minimum(signed[new], 0.0)
    hit.vertex[new] = vertex[new]
    hit.inside[:] = state == 1
    drop = (state == 2) & has & (hit.gap < 0) & (signed > 1e-9 * reach)
    hit.master[drop] = -1
    hit.gap[drop] = np.inf
    hit.eta[drop] = 0.0
    return hit
