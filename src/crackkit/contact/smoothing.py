"""C1-smoothed master surfaces: Hermite end tangents shared at the vertices, and the facet topology.

A master facet (``nn = 2`` straight, ``nn = 3`` quadratic ``[start, end, middle]``,
parameter ``xi`` in ``[-1, 1]``) is replaced by a curve through the same nodes
whose end derivatives point along a *nodal tangent* shared with the
neighbouring facet::

    x(xi) = sum_a N_a(xi) x_a + B_S(xi) C_S + B_E(xi) C_E,
    C_S = |t_S| d_S - t_S,   C_E = |t_E| d_E - t_E,

``t_S = x'(-1)``, ``t_E = x'(+1)`` the end derivatives of the facet itself,
``d_S``, ``d_E`` the unit nodal tangents and ``B_S``, ``B_E`` the correction
functions that vanish at the nodes and have unit end derivative at their own
end, zero at the other: a cubic Hermite segment for straight facets (Wriggers,
Krstulovic-Opara and Korelc 2001; the Overhauser/Bessel tangents of Puso and
Laursen 2002), a quartic through the three nodes for quadratic ones. The
curve keeps its nodes (so the facet ends, and the middle node, lie on it),
its end derivatives keep their lengths and only turn onto the shared
direction: the surface is G1 (normal and closest point continuous) across
every smoothed vertex, and a facet whose ends are not smoothed is unchanged.

The nodal tangent at the vertex between facets ``A`` (before) and ``B``
(after) is the Bessel average of their unit end tangents,
``d = normalize(L_B u_A + L_A u_B)`` with the reference facet lengths (constant
weights: the same direction is computed from both facets), exact to first
order on a circle with unequal facets. Vertices where the facets meet at more
than ``corner_deg`` (reference configuration) are corners and stay sharp:
smoothing them would cut the corner by a large part of a facet.

Everything is vectorised over points and complex-step safe (no ``abs``,
no conjugates), and :func:`hermite_control` also returns the derivatives of
``C_S``, ``C_E`` with respect to the patch nodes (previous facet, facet, next
facet), from which the master forces ``M_c^T F`` follow exactly.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .shape import shape

__all__ = ["SMOOTHING", "Topology", "topology", "correction_basis", "full_basis", "hermite_control",
           "patch_nodes", "curve"]

#: accepted values of ``ContactPair(smoothing=...)``
SMOOTHING = ("none", "hermite")


@dataclass
class Topology:
    """Neighbours of each facet of a surface and how its ends are smoothed.

    Attributes
    ----------
    prev, next : ndarray of int (nf,)
        Facet sharing the start / end vertex (``-1``: open end of a chain).
    w_prev, w_next : ndarray (nf,)
        Weight of the neighbour's unit end tangent in the nodal tangent of the
        start / end vertex (``0``: the end is a corner or open, not smoothed).
    """

    prev: np.ndarray
    next: np.ndarray
    w_prev: np.ndarray
    w_next: np.ndarray

    @property
    def link_prev(self) -> np.ndarray:
        return self.w_prev > 0

    @property
    def link_next(self) -> np.ndarray:
        return self.w_next > 0


def _end_tangents(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    nn = X.shape[1]
    _, dN, _ = shape(nn, np.array([-1.0, 1.0]))
    return np.einsum("a,fai->fi", dN[0], X), np.einsum("a,fai->fi", dN[1], X)


def topology(X: np.ndarray, verts: np.ndarray | None = None, L0: np.ndarray | None = None,
             smooth: bool = True, corner_deg: float = 45.0) -> Topology:
    """Facet neighbours and smoothing weights of a surface (set-up, reference configuration).

    Parameters
    ----------
    X : ndarray (nf, nn, 2)
        Reference facets, body on the left.
    verts : ndarray (nf, 2), optional
        Vertex ids ``[start, end]`` (body surfaces). Without them the facets
        are joined where an end coincides with a start (rigid polylines); crack
        faces, whose two sides have coincident nodes, need the ids.
    L0 : ndarray (nf,), optional
        Reference facet lengths (Bessel weights); default the chords.
    smooth : bool
        ``False``: neighbours only, all weights zero (the polygonal master).
    corner_deg : float
        Vertices where the end tangents turn by more than this stay sharp.
    """
    nf = len(X)
    nxt = np.full(nf, -1, np.int64)
    if nf:
        if verts is not None:
            v0, v1 = np.asarray(verts[:, 0]), np.asarray(verts[:, 1])
            order = np.argsort(v0, kind="stable")
            pos = np.clip(np.searchsorted(v0[order], v1), 0, nf - 1)
            ok = v0[order][pos] == v1
            nxt[ok] = order[pos[ok]]
        else:
            scale = float(np.ptp(X.reshape(-1, 2), axis=0).max()) or 1.0
            d, j = cKDTree(X[:, 0]).query(X[:, 1])
            ok = d <= 1e-12 * scale
            nxt[ok] = j[ok]
        nxt[nxt == np.arange(nf)] = -1
    prv = np.full(nf, -1, np.int64)
    has = nxt >= 0
    prv[nxt[has]] = np.nonzero(has)[0]
    L = np.linalg.norm(X[:, 1] - X[:, 0], axis=1) if L0 is None else np.asarray(L0, float)
    w_next = np.zeros(nf)
    w_prev = np.zeros(nf)
    if smooth and has.any():
        tS, tE = _end_tangents(X)
        f = np.nonzero(has)[0]
        g = nxt[f]
        uE = tE[f] / np.linalg.norm(tE[f], axis=1)[:, None]
        uS = tS[g] / np.linalg.norm(tS[g], axis=1)[:, None]
        smooth_ok = np.einsum("ni,ni->n", uE, uS) >= np.cos(np.radians(corner_deg))
        f, g = f[smooth_ok], g[smooth_ok]
        # Bessel tangent at the vertex between f (before) and g (after): d ~ L_g u_f + L_f u_g
        w_next[f] = L[f] / (L[f] + L[g])      # weight of u_g seen from f
        w_prev[g] = L[g] / (L[f] + L[g])      # weight of u_f seen from g
    return Topology(prv, nxt, w_prev, w_next)


def correction_basis(nn: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``B_S, B_E`` with first and second derivatives, each ``(..., 2)``.

    ``B(+-1) = 0`` (and ``B(0) = 0`` for ``nn = 3``), ``B_S'(-1) = 1``,
    ``B_S'(1) = 0``, ``B_E'(-1) = 0``, ``B_E'(1) = 1``.
    """
    x = np.asarray(xi)
    if nn == 2:   # cubic Hermite end-derivative functions
        B = [(1 - x - x**2 + x**3) / 4, -(1 + x - x**2 - x**3) / 4]
        dB = [(-1 - 2 * x + 3 * x**2) / 4, -(1 - 2 * x - 3 * x**2) / 4]
        d2 = [(-2 + 6 * x) / 4, (2 + 6 * x) / 4]
    else:         # quartics vanishing at -1, 0, 1
        B = [-(x - x**2 - x**3 + x**4) / 4, -(x + x**2 - x**3 - x**4) / 4]
        dB = [-(1 - 2 * x - 3 * x**2 + 4 * x**3) / 4, -(1 + 2 * x - 3 * x**2 - 4 * x**3) / 4]
        d2 = [-(-2 - 6 * x + 12 * x**2) / 4, -(2 - 6 * x - 12 * x**2) / 4]
    return np.stack(B, axis=-1), np.stack(dB, axis=-1), np.stack(d2, axis=-1)


def full_basis(nn: int):
    """The shape functions of the control array ``[nodes..., C_S, C_E]``: ``xi -> (N, dN, d2N)``."""
    def basis(xi):
        N, dN, d2 = shape(nn, xi)
        B, dB, dB2 = correction_basis(nn, xi)
        d2 = d2.astype(B.dtype) if np.iscomplexobj(B) else d2
        return (np.concatenate([N, B], axis=-1), np.concatenate([dN, dB], axis=-1),
                np.concatenate([d2, dB2], axis=-1))
    return basis


def patch_nodes(x: np.ndarray, topo: Topology, facets: np.ndarray, dofs: np.ndarray | None = None):
    """Nodes ``(n, 3 nn, 2)`` of the patches ``[previous, facet, next]`` of ``facets`` (and their dofs).

    Where a neighbour is missing the facet itself stands in, with dofs ``-1``
    (its weight is zero, so it has no influence).
    """
    p, q = topo.prev[facets], topo.next[facets]
    pp, qq = np.where(p >= 0, p, facets), np.where(q >= 0, q, facets)
    P = np.concatenate([x[pp], x[facets], x[qq]], axis=1)
    if dofs is None:
        return P
    dp = np.where((p >= 0)[:, None, None], dofs[pp], -1)
    dq = np.where((q >= 0)[:, None, None], dofs[qq], -1)
    return P, np.concatenate([dp, dofs[facets], dq], axis=1)


def _unit(t):
    l = np.sqrt(np.einsum("...i,...i->...", t, t))
    return t / l[..., None], l


def _dunit(u, l):
    """Jacobian ``(I - u u^T) / l`` of ``t -> t / |t|``."""
    eye = np.eye(2)
    return (eye - u[..., :, None] * u[..., None, :]) / l[..., None, None]


def hermite_control(P: np.ndarray, nn: int, w_prev: np.ndarray, w_next: np.ndarray, jacobian: bool = False):
    """Control arrays ``Y = [nodes, C_S, C_E]`` ``(n, nn + 2, 2)`` of patches ``P`` ``(n, 3 nn, 2)``.

    With ``jacobian=True`` also ``M`` ``(n, 3 nn, 2, 2)`` as a function of ``xi``:
    a callable ``xi -> M`` with ``M[:, c] = d x(xi) / d P_c`` (the master forces
    are ``M_c^T F``).
    """
    _, dN, _ = shape(nn, np.array([-1.0, 1.0]))
    prev, fac, nxt = P[:, :nn], P[:, nn:2 * nn], P[:, 2 * nn:]
    tP = np.einsum("a,nai->ni", dN[1], prev)
    tS = np.einsum("a,nai->ni", dN[0], fac)
    tE = np.einsum("a,nai->ni", dN[1], fac)
    tN = np.einsum("a,nai->ni", dN[0], nxt)
    uP, lP = _unit(tP)
    uS, lS = _unit(tS)
    uE, lE = _unit(tE)
    uN, lN = _unit(tN)
    wp, wn = w_prev[:, None], w_next[:, None]
    dS, vS = _unit(wp * uP + (1 - wp) * uS)
    dE, vE = _unit(wn * uN + (1 - wn) * uE)
    CS = lS[:, None] * dS - tS
    CE = lE[:, None] * dE - tE
    Y = np.concatenate([fac, CS[:, None], CE[:, None]], axis=1)
    if not jacobian:
        return Y
    eye = np.eye(2)
    DdS, DdE = _dunit(dS, vS), _dunit(dE, vE)
    # d C_S / d t_S, d C_S / d t_P; d C_E / d t_E, d C_E / d t_N
    JSs = (dS[:, :, None] * uS[:, None, :] + lS[:, None, None] * (1 - wp)[:, :, None] * DdS @ _dunit(uS, lS)
           - eye)
    JSp = lS[:, None, None] * wp[:, :, None] * DdS @ _dunit(uP, lP)
    JEe = (dE[:, :, None] * uE[:, None, :] + lE[:, None, None] * (1 - wn)[:, :, None] * DdE @ _dunit(uE, lE)
           - eye)
    JEn = lE[:, None, None] * wn[:, :, None] * DdE @ _dunit(uN, lN)
    n = len(P)
    z = np.zeros((n, nn, 2, 2), dtype=JSs.dtype)
    # d C / d P_c for the 3 nn patch nodes
    JS = np.concatenate([dN[1][None, :, None, None] * JSp[:, None], dN[0][None, :, None, None] * JSs[:, None], z],
                        axis=1)
    JE = np.concatenate([z, dN[1][None, :, None, None] * JEe[:, None], dN[0][None, :, None, None] * JEn[:, None]],
                        axis=1)

    def M(xi):
        N, _, _ = shape(nn, xi)
        B, _, _ = correction_basis(nn, xi)
        out = B[:, 0, None, None, None] * JS + B[:, 1, None, None, None] * JE
        out = out.astype(np.result_type(out, N))
        out[:, nn:2 * nn] += N[:, :, None, None] * eye
        return out

    return Y, M


def curve(Y: np.ndarray, xi: np.ndarray, nn: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point, derivative and outward (right-hand) unit normal of control arrays ``Y`` at ``xi``."""
    N, dN, _ = full_basis(nn)(xi)
    x = np.einsum("na,naj->nj", N, Y)
    tau = np.einsum("na,naj->nj", dN, Y)
    t, _ = _unit(tau)
    return x, tau, np.stack([t[:, 1], -t[:, 0]], axis=1)
