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
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from .shape import fill_shape, row_dot, shape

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


#: ``dN/dxi`` of the facet shape functions at its ends, ``[xi = -1, xi = +1]``, per ``nn``
_END_DN = {nn: shape(nn, np.array([-1.0, 1.0]))[1] for nn in (2, 3)}


def _combine(w: np.ndarray, X: np.ndarray) -> np.ndarray:
    """``sum_a w_a X[:, a]`` for constant weights ``w`` (nn,) and nodes ``X`` (n, nn, 2)."""
    out = w[0] * X[:, 0]
    for a in range(1, len(w)):
        out = out + w[a] * X[:, a]
    return out


def _end_tangents(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dN = _END_DN[X.shape[1]]
    return _combine(dN[0], X), _combine(dN[1], X)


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
    B = np.empty(x.shape + (2,), np.result_type(x, 0.0))
    dB, d2 = np.empty_like(B), np.empty_like(B)
    _fill_correction(nn, x, B, dB, d2)
    return B, dB, d2


def _fill_correction(nn: int, x: np.ndarray, B: np.ndarray, dB: np.ndarray, d2: np.ndarray) -> None:
    """Write ``B_S, B_E`` and their derivatives at ``x`` into ``(..., 2)`` arrays (or column slices).

    The polynomials are evaluated in factored (Horner) form: products only, no
    powers (``x**k`` is slow, on complex-step input most of all).
    """
    p, m = 1 + x, 1 - x
    if nn == 2:   # cubic Hermite end-derivative functions
        B[..., 0] = 0.25 * (m * m * p)                      # (1 - x - x^2 + x^3) / 4
        B[..., 1] = -0.25 * (p * p * m)                     # -(1 + x - x^2 - x^3) / 4
        dB[..., 0] = -0.25 * ((3 * x + 1) * m)              # (-1 - 2x + 3x^2) / 4
        dB[..., 1] = 0.25 * ((3 * x - 1) * p)               # -(1 - 2x - 3x^2) / 4
        d2[..., 0] = 0.5 * (3 * x - 1)                      # (-2 + 6x) / 4
        d2[..., 1] = 0.5 * (3 * x + 1)                      # (2 + 6x) / 4
    else:         # quartics vanishing at -1, 0, 1
        B[..., 0] = -0.25 * (x * m * m * p)                 # -(x - x^2 - x^3 + x^4) / 4
        B[..., 1] = -0.25 * (x * p * p * m)                 # -(x + x^2 - x^3 - x^4) / 4
        dB[..., 0] = 0.25 * (((4 * x + 1) * x - 1) * m)     # -(1 - 2x - 3x^2 + 4x^3) / 4
        dB[..., 1] = 0.25 * (((4 * x - 1) * x - 1) * p)     # -(1 + 2x - 3x^2 - 4x^3) / 4
        d2[..., 0] = 0.5 * ((3 - 6 * x) * x + 1)            # -(-2 - 6x + 12x^2) / 4
        d2[..., 1] = 0.5 * ((6 * x + 3) * x - 1)            # -(2 - 6x - 12x^2) / 4


def full_basis(nn: int) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The shape functions of the control array ``[nodes..., C_S, C_E]``: ``xi -> (N, dN, d2N)``.

    Each is ``(..., nn + 2)``, real for real ``xi`` and complex for complex ``xi``.
    """
    def basis(xi):
        xi = np.asarray(xi)
        N = np.empty(xi.shape + (nn + 2,), np.result_type(xi, 0.0))
        dN = np.empty_like(N)
        d2 = np.zeros_like(N) if nn == 2 else np.empty_like(N)
        fill_shape(nn, xi, N[..., :nn], dN[..., :nn], d2[..., :nn])
        _fill_correction(nn, xi, N[..., nn:], dN[..., nn:], d2[..., nn:])
        return N, dN, d2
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


def _unit(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit vectors ``t / |t|`` and lengths ``|t|`` of ``(..., 2)`` vectors (complex-step safe)."""
    l = np.sqrt(row_dot(t, t))
    return t / l[..., None], l


def _perp(u: np.ndarray) -> np.ndarray:
    """``(n, 2)`` vectors turned by +90 degrees: for a unit ``u``, ``I - u u^T = perp(u) perp(u)^T``."""
    out = np.empty_like(u)
    out[:, 0], out[:, 1] = -u[:, 1], u[:, 0]
    return out


def _outer(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Outer products ``a b^T`` ``(n, 2, 2)`` of ``(n, 2)`` vectors."""
    return a[:, :, None] * b[:, None, :]


def _blocks(b: np.ndarray, w: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Blocks ``b w_a J`` ``(n, nn, 2, 2)``: per-point scalars ``b`` (n,), node weights ``w`` (nn,), ``J`` (n, 2, 2)."""
    return (b[:, None] * w)[:, :, None, None] * J[:, None]


def hermite_control(P: np.ndarray, nn: int, w_prev: np.ndarray, w_next: np.ndarray, jacobian: bool = False):
    """Control arrays ``Y = [nodes, C_S, C_E]`` ``(n, nn + 2, 2)`` of patches ``P`` ``(n, 3 nn, 2)``.

    With ``jacobian=True`` also ``M`` ``(n, 3 nn, 2, 2)`` as a function of ``xi``:
    a callable ``xi -> M`` with ``M[:, c] = d x(xi) / d P_c`` (the master forces
    are ``M_c^T F``).
    """
    dN = _END_DN[nn]
    prev, fac, nxt = P[:, :nn], P[:, nn:2 * nn], P[:, 2 * nn:]
    tP = _combine(dN[1], prev)
    tS = _combine(dN[0], fac)
    tE = _combine(dN[1], fac)
    tN = _combine(dN[0], nxt)
    uP, lP = _unit(tP)
    uS, lS = _unit(tS)
    uE, lE = _unit(tE)
    uN, lN = _unit(tN)
    wp, wn = w_prev[:, None], w_next[:, None]
    dS, vS = _unit(wp * uP + (1 - wp) * uS)
    dE, vE = _unit(wn * uN + (1 - wn) * uE)
    n = len(P)
    Y = np.empty((n, nn + 2, 2), np.result_type(P, w_prev, w_next))
    Y[:, :nn] = fac
    Y[:, nn] = lS[:, None] * dS - tS       # C_S
    Y[:, nn + 1] = lE[:, None] * dE - tE   # C_E
    if not jacobian:
        return Y
    # d C_S / d t_S, d C_S / d t_P; d C_E / d t_E, d C_E / d t_N. The Jacobian of t -> t / |t| is
    # (I - u u^T) / |t| = perp(u) perp(u)^T / |t|, so its products are rank one:
    # l_S d(d_S)/d(t_S) = l_S (1 - w_S) (I - d_S d_S^T)(I - u_S u_S^T) / (v_S l_S)
    #                   = (1 - w_S) (d_S . u_S) / v_S perp(d_S) perp(u_S)^T, and so on.
    pS, pE = _perp(dS), _perp(dE)
    JSs = _outer(dS, uS) + ((1 - w_prev) * row_dot(dS, uS) / vS)[:, None, None] * _outer(pS, _perp(uS))
    JSp = (lS * w_prev * row_dot(dS, uP) / (vS * lP))[:, None, None] * _outer(pS, _perp(uP))
    JEe = _outer(dE, uE) + ((1 - w_next) * row_dot(dE, uE) / vE)[:, None, None] * _outer(pE, _perp(uE))
    JEn = (lE * w_next * row_dot(dE, uN) / (vE * lN))[:, None, None] * _outer(pE, _perp(uN))
    for J in (JSs, JEe):   # the - t_S (- t_E) of C_S (C_E)
        J[:, 0, 0] -= 1.0
        J[:, 1, 1] -= 1.0
    basis = full_basis(nn)

    def M(xi):
        N, _, _ = basis(xi)
        BS, BE = N[:, nn], N[:, nn + 1]
        out = np.empty((n, 3 * nn, 2, 2), np.result_type(N, JSs))
        # C_S depends on the previous facet and the facet, C_E on the facet and the next one
        out[:, :nn] = _blocks(BS, dN[1], JSp)
        out[:, nn:2 * nn] = _blocks(BS, dN[0], JSs) + _blocks(BE, dN[1], JEe)
        out[:, 2 * nn:] = _blocks(BE, dN[0], JEn)
        out[:, nn:2 * nn, 0, 0] += N[:, :nn]   # + N_a I on the facet's own nodes
        out[:, nn:2 * nn, 1, 1] += N[:, :nn]
        return out

    return Y, M


def curve(Y: np.ndarray, xi: np.ndarray, nn: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point, derivative and outward (right-hand) unit normal of control arrays ``Y`` at ``xi``."""
    N, dN, _ = full_basis(nn)(xi)
    x = np.einsum("na,naj->nj", N, Y)
    tau = np.einsum("na,naj->nj", dN, Y)
    t, _ = _unit(tau)
    nrm = np.empty_like(t)
    nrm[:, 0], nrm[:, 1] = t[:, 1], -t[:, 0]
    return x, tau, nrm
