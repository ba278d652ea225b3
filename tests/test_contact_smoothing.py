"""Smoothed (C1) master surfaces and the inside test of the contact search (issue 12, items 1-2).

* every slave point inside a master body is found, whatever its normal and depth (brute-force
  point-in-polygon on random deep-penetration states);
* the smoothed master's normal and closest point are continuous across vertices, and its
  contact tangent is exact (central differences);
* a rounded tool pressed on a face, then turned through 60 deg while it slides along it: the
  contact force history is continuous with the smoothed master;
* Hertz (rigid plane) with the smoothed master is as accurate as with the facets.
"""
from __future__ import annotations

import numpy as np
import pytest
import skfem
from hypothesis import given, settings
from hypothesis import strategies as st
from matplotlib.path import Path

from crackkit.contact import Body, ContactModel, Fix, PairSpec
from crackkit.contact.bodies import Surface
from crackkit.contact.segment import ContactPair, assemble_pairs
from crackkit.contact.smoothing import curve, hermite_control, patch_nodes, topology
from crackkit.contact.solver import solve
from crackkit.materials import LinearElastic


# -- surfaces built by hand ------------------------------------------------------------------
def _surface(X: np.ndarray, owner: int, closed: bool) -> Surface:
    nf = len(X)
    L0 = np.linalg.norm(X[:, 1] - X[:, 0], axis=1)
    verts = np.stack([np.arange(nf), (np.arange(nf) + 1) % nf if closed else np.arange(1, nf + 1)], axis=1)
    return Surface(owner, X, np.full(X.shape, -1, np.int64), np.zeros(nf, np.int64), np.r_[0, np.cumsum(L0)[:-1]],
                   L0, np.array([L0.sum()]), np.array([closed]), verts=verts)


def _star(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random star-shaped polygon (counter-clockwise: the body on the left of each edge)."""
    th = 2 * np.pi * (np.arange(n) + rng.uniform(0.05, 0.95, n)) / n   # gaps below pi: simple, star-shaped
    r = rng.uniform(0.4, 1.5, n)
    return np.c_[r * np.cos(th), r * np.sin(th)]


def _dist_to_polygon(p: np.ndarray, poly: np.ndarray) -> np.ndarray:
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    s = np.clip(np.einsum("pnj,nj->pn", p[:, None] - a[None], d) / np.einsum("nj,nj->n", d, d), 0, 1)
    q = a[None] + s[..., None] * d[None]
    return np.linalg.norm(p[:, None] - q, axis=2).min(axis=1)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(5, 24), st.sampled_from(["none", "hermite"]))
def test_search_finds_every_slave_point_inside_a_master_body(seed, n, smoothing):
    """Random deep-penetration states: slave facets anywhere in and around a star-shaped master
    body, pointing in any direction. Every point inside (brute-force point-in-polygon) is found,
    at its distance to the surface; no point outside is given a penetration."""
    rng = np.random.default_rng(seed)
    poly = _star(rng, n)
    master = _surface(np.stack([poly, np.roll(poly, -1, axis=0)], axis=1), 1, closed=True)
    ns = 60
    c = rng.uniform(-1.8, 1.8, (ns, 2))
    d = rng.standard_normal((ns, 2))
    d *= rng.uniform(0.05, 0.3, ns)[:, None] / np.linalg.norm(d, axis=1)[:, None]
    slave = _surface(np.stack([c - d, c + d], axis=1), 0, closed=False)
    pr = ContactPair(slave, master, penalty=1.0, smoothing=smoothing)
    xs, xm = slave.X, master.X
    # (1) given points: the facet midpoints (one point per facet)
    pts = pr.search(xs, xm, np.arange(ns), np.zeros(ns), np.ones(ns))
    _, aux = pr._local(xs[pts.facet], pr._patch(xm, pts.master)[0], pts, np.zeros(len(pts.facet)),
                       np.zeros(len(pts.facet), bool), full=True)
    gap = np.full(ns, np.inf)
    gap[pts.facet] = np.real(aux["g"])
    inside = Path(poly).contains_points(c)
    dist = _dist_to_polygon(c, poly)
    # the smoothed surface leaves the polygon by less than this (a fraction of the facet length)
    band = 0.0 if smoothing == "none" else 0.3 * 2 * master.L0.max()
    sure_in, sure_out = inside & (dist > band + 1e-9), ~inside & (dist > band + 1e-9)
    assert np.all(gap[sure_in] < 0), (gap[sure_in], dist[sure_in])
    assert not np.any(gap[sure_out] < 0)
    if smoothing == "none":  # the gap is minus the distance to the polygon
        assert np.allclose(gap[inside], -dist[inside], atol=1e-12)
    # (2) the pair's own quadrature (fixed Gauss points of a frictional pair), deep facets included
    fr = ContactPair(slave, master, penalty=1.0, mu=0.3, smoothing=smoothing)
    got = fr.search(xs, xm)
    xi = fr._fixed_xi
    P = (0.5 * (1 - xi))[None, :, None] * xs[:, None, 0] + (0.5 * (1 + xi))[None, :, None] * xs[:, None, 1]
    P = P.reshape(-1, 2)
    ins = Path(poly).contains_points(P) & (_dist_to_polygon(P, poly) > band + 1e-9)
    found = np.zeros(len(P), bool)
    k = got.facet * len(xi) + np.argmin(np.abs(got.xi[:, None] - xi[None]), axis=1)
    _, aux = fr._local(xs[got.facet], fr._patch(xm, got.master)[0], got, np.zeros(len(k)),
                       np.zeros(len(k), bool), full=True)
    found[k[np.real(aux["g"]) < 0]] = True
    assert np.all(found[ins])


def test_inside_point_at_a_concave_corner_goes_to_the_vertex():
    """Inside a re-entrant corner the nearest master point is the vertex: the gap is minus the
    distance to it and the normal points from the point to the vertex, whatever the slave normal."""
    L = np.array([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]], float)  # an L, counter-clockwise
    master = _surface(np.stack([L, np.roll(L, -1, axis=0)], axis=1), 1, closed=True)
    p = np.array([0.9, 0.9])
    slave = _surface(np.array([[p - [0.01, 0], p + [0.01, 0]]]), 0, closed=False)
    pr = ContactPair(slave, master, penalty=1.0)
    pts = pr.search(slave.X, master.X, np.array([0]), np.array([0.0]), np.array([1.0]))
    assert len(pts.facet) == 1 and pts.vertex[0] != 0
    _, aux = pr._local(slave.X[pts.facet], master.X[pts.master], pts, np.zeros(1), np.zeros(1, bool), full=True)
    assert np.real(aux["g"])[0] == pytest.approx(-np.hypot(0.1, 0.1))
    assert np.allclose(np.real(aux["n"])[0], np.array([1, 1]) / np.sqrt(2))


# -- continuity and tangent --------------------------------------------------------------------
@pytest.mark.parametrize("nn", [2, 3])
def test_smoothed_normal_and_closest_point_are_continuous_across_vertices(nn):
    rng = np.random.default_rng(7)
    th = 2 * np.pi * (np.arange(11) + rng.uniform(0.2, 0.8, 11)) / 11
    r = 1 + 0.1 * rng.standard_normal(11)
    V = np.c_[r * np.cos(th), r * np.sin(th)]
    X = np.stack([V, np.roll(V, -1, axis=0)], axis=1)
    if nn == 3:
        mid = 0.5 * (X[:, 0] + X[:, 1])
        X = np.concatenate([X, (mid * (1 + 0.05 * rng.standard_normal(len(mid)))[:, None])[:, None]], axis=1)
    verts = np.stack([np.arange(11), (np.arange(11) + 1) % 11], axis=1)
    topo = topology(X, verts, corner_deg=90.0)
    assert topo.link_next.all()
    Y = hermite_control(patch_nodes(X, topo, np.arange(11)), nn, topo.w_prev, topo.w_next)
    f, g = np.arange(11), topo.next
    jumps = []
    for dlt in (1e-2, 1e-3, 1e-4, 0.0):
        xa, _, na = curve(Y[f], np.full(11, 1.0 - dlt), nn)
        xb, _, nb = curve(Y[g], np.full(11, -1.0 + dlt), nn)
        jumps.append((np.linalg.norm(xa - xb, axis=1).max(), np.linalg.norm(na - nb, axis=1).max()))
    jumps = np.array(jumps)
    assert jumps[-1, 0] < 1e-14 and jumps[-1, 1] < 1e-12          # G1 at the vertex itself
    assert np.all(np.diff(jumps[:3, 1]) < 0)                      # and the jump -> 0 with the offset
    assert jumps[2, 1] < 0.05 * jumps[0, 1] and jumps[2, 0] < 0.05 * jumps[0, 0]   # O(offset)
    # the facets' own normals jump there
    _, _, na0 = curve(np.concatenate([X, 0 * X[:, :2]], axis=1)[f], np.ones(11), nn)
    _, _, nb0 = curve(np.concatenate([X, 0 * X[:, :2]], axis=1)[g], -np.ones(11), nn)
    assert np.linalg.norm(na0 - nb0, axis=1).max() > 0.1
    # closest point of penetrating points crossing the normal line of each vertex (through the search)
    master = Surface(1, X, np.full(X.shape, -1, np.int64), np.zeros(11, np.int64), np.zeros(11),
                     np.linalg.norm(X[:, 1] - X[:, 0], axis=1), np.array([1.0]), np.array([True]), verts=verts)
    _, tau, nv = curve(Y[g], -np.ones(11), nn)
    tv = tau / np.linalg.norm(tau, axis=1)[:, None]
    bis = na0 + nb0                     # the polygon switches facets on the bisector of the normals
    bis /= np.linalg.norm(bis, axis=1)[:, None]
    for smoothing, limit in (("hermite", 1e-4), ("none", None)):   # offsets +-1e-7: O(curvature 1e-7)
        if smoothing == "none":
            nv, tv = bis, np.c_[-bis[:, 1], bis[:, 0]]
        side = []
        for e in (-1e-7, 1e-7):
            p = X[g, 0] - 0.02 * nv + e * tv   # penetrating the master by 0.02
            sl = _surface(np.stack([p + 1e-3 * tv, p - 1e-3 * tv], axis=1), 0, closed=False)  # facing the master
            pr = ContactPair(sl, master, penalty=1.0, smoothing=smoothing, corner_deg=90.0)
            pts = pr.search(sl.X, master.X, np.arange(11), np.zeros(11), np.ones(11))
            assert len(pts.facet) == 11
            _, aux = pr._local(sl.X[pts.facet], pr._patch(master.X, pts.master)[0], pts, np.zeros(11),
                               np.zeros(11, bool), full=True)
            x_m = np.real(aux["x"]) - np.real(aux["g"])[:, None] * np.real(aux["n"])
            side.append((x_m, np.real(aux["n"])))
        dn = np.linalg.norm(side[0][1] - side[1][1], axis=1).max()
        dx = np.linalg.norm(side[0][0] - side[1][0], axis=1).max()
        if limit is not None:
            assert dn < limit and dx < limit
        elif nn == 2:  # the polygon: the normal jumps as the point crosses the bisector
            assert dn > 0.05


def _two_blocks(mu, element, smoothing):
    def block(y0, y1, nx, ny, bump):
        m = skfem.MeshTri.init_tensor(np.linspace(0, 1, nx + 1), np.linspace(y0, y1, ny + 1))
        m = skfem.MeshTri(m.p + np.array([[0.0], [1.0]]) * bump * np.sin(3.0 * m.p[0]) * (m.p[1] - y0), m.t)
        return m.with_boundaries({"bottom": lambda x: np.isclose(x[1], y0), "top": lambda x: x[1] > y1 - 0.05})

    mat = LinearElastic(1000.0, 0.3)
    low = Body("low", block(-0.5, 0, 5, 3, 0.04), mat, [Fix("bottom", ux=0.0, uy=0.0)], element=element)
    up = Body("up", block(0.2, 0.6, 7, 3, 0.0), mat, [Fix("top", ux=0.0, uy=0.0)], element=element)
    m = ContactModel([low, up], [PairSpec("up", ["bottom"], "low", ["top"], mu=mu, segmented=False,
                                          smoothing=smoothing)])
    assert m.pairs[0].smoothing == smoothing               # the declaration reaches the pair
    return m


@pytest.mark.parametrize("mu,element", [(0.0, "P1"), (0.0, "P2"), (0.3, "P1"), (0.3, "P2")])
def test_smoothed_contact_tangent_matches_finite_differences(mu, element):
    """A curved deformable master (a sine bump), smoothed: complex-step tangent against central
    differences of the residual (measured 1.4e-10 to 2.4e-10 relative)."""
    m = _two_blocks(mu, element, "hermite")
    rng = np.random.default_rng(3)
    x = np.zeros(m.mb.ndofs)
    u = m.mb.displacement(np.ones(m.mb.ndofs)) > 0
    x[u] = 1e-3 * rng.standard_normal(u.sum())
    up = slice(m.mb.offsets[1], m.mb.offsets[1] + m.mb.bodies[1].model.n_u)
    x[up][1::2] -= 0.2 - 0.02 * np.sin(3.0 * m.mb.bodies[1].model.basis.doflocs[0]) + 5e-3  # onto the bump
    if mu > 0:
        m.pairs[0].commit(m.mb.displacement(x))
        x[up][0::2] += 2e-2
    r, K, _, _ = assemble_pairs(m.pairs, x, m.mb.ndofs, [])
    pr = m.pairs[0]
    assert (pr.last.p > 0).sum() > 10 and pr.topo.link_next.sum() > 3
    if mu > 0:
        assert pr.last.slip[pr.last.p > 0].all()
    d = np.zeros_like(x)
    d[u] = rng.standard_normal(u.sum()) * 1e-8
    rp = assemble_pairs(m.pairs, x + d, m.mb.ndofs, [], tangent=False)[0]
    rm = assemble_pairs(m.pairs, x - d, m.mb.ndofs, [], tangent=False)[0]
    fd = 0.5 * (rp - rm)
    assert np.linalg.norm(K @ d - fd) < 1e-6 * np.linalg.norm(fd)
    if mu == 0:
        assert abs(K - K.T).max() < 1e-9 * abs(K).max()


# -- a rounded tool turned and slid along a face -----------------------------------------------
def _ring(R: float, Ri: float, nt: int, centre) -> skfem.MeshTri:
    """One layer of triangles between radii ``Ri`` and ``R`` (``nt`` facets on the rim)."""
    th = -np.pi / 2 + 2 * np.pi * np.arange(nt) / nt
    P = np.concatenate([np.c_[Ri * np.cos(th), Ri * np.sin(th)], np.c_[R * np.cos(th), R * np.sin(th)]]).T
    P = P + np.asarray(centre, float)[:, None]
    j = np.arange(nt)
    a, b, c, d = j, (j + 1) % nt, nt + (j + 1) % nt, nt + j
    m = skfem.MeshTri(P, np.concatenate([np.stack([a, b, c]), np.stack([a, c, d])], axis=1))
    rad = lambda x: np.hypot(x[0] - centre[0], x[1] - centre[1])  # noqa: E731
    return m.with_boundaries({"rim": lambda x: rad(x) > 0.5 * (R + Ri)})


def turning_tool(smoothing: str, *, nt: int = 24, nx: int = 66, depth: float = 0.02, slide: float = 0.5,
                 turn_deg: float = 60.0, t_press: float = 0.1, penalty_factor: float = 10.0) -> ContactModel:
    """A rounded tool (a ring of radius 1 with ``nt`` straight rim facets, rigid: every node
    prescribed) pressed by ``depth`` into an elastic block (E = 1, P1, h = 0.025) for
    ``t < t_press``, then turned through ``turn_deg`` about its centre while it slides by ``slide``
    along the block (frictionless; the rim slides over the face by ``slide + R turn``)."""
    C = np.array([0.0, 1.0])
    tool_mesh = _ring(1.0, 0.8, nt, C)
    ys = -0.6 * np.linspace(0, 1, 11)[::-1] ** 2
    blk = skfem.MeshTri.init_tensor(np.linspace(-0.65, 1.0, nx + 1), ys)
    blk = blk.with_boundaries({"top": lambda x: np.isclose(x[1], 0.0), "bottom": lambda x: np.isclose(x[1], -0.6)})

    def motion(t):
        if t <= t_press:
            return np.array([0.0, -depth * t / t_press]), 0.0
        s = (t - t_press) / (1 - t_press)
        return np.array([slide * s, -depth]), np.radians(turn_deg) * s

    def comp(X0, k):
        def f(t):
            c, th = motion(t)
            d = X0 - C
            rot = np.array([np.cos(th) * d[0] - np.sin(th) * d[1], np.sin(th) * d[0] + np.cos(th) * d[1]])
            return float(c[k] + rot[k] - d[k])
        return f

    bcs = [Fix(lambda x, X0=X0: (np.abs(x[0] - X0[0]) < 1e-9) & (np.abs(x[1] - X0[1]) < 1e-9),
               ux=comp(X0, 0), uy=comp(X0, 1)) for X0 in tool_mesh.p.T]
    tool = Body("tool", tool_mesh, LinearElastic(100.0, 0.3), bcs, element="P1")
    block = Body("block", blk, LinearElastic(1.0, 0.3), [Fix("bottom", ux=0.0, uy=0.0)], element="P1")
    h = 1.65 / nx
    pen = penalty_factor * (1.0 / (1 - 0.3**2)) / h   # against the block's modulus (the tool is rigid)
    return ContactModel([block, tool], [PairSpec("block", ["top"], "tool", ["rim"], penalty=pen, smoothing=smoothing)])


def force_jumps(res, t_press: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Normal force of the sliding phase and its jumps between neighbouring equal steps / mean."""
    t = np.array([s.t for s in res.steps])
    F = np.array([next(iter(s.pairs.values()))["normal"] for s in res.steps])
    slid = np.nonzero(t > t_press + 1e-9)[0]
    k = slid[2:]
    eq = np.abs((t[k] - t[k - 1]) - (t[k - 1] - t[k - 2])) < 1e-9
    return F[slid], np.abs(F[k] - F[k - 1])[eq] / F[slid].mean()


def test_turning_tool_force_history_is_continuous_with_the_smoothed_master():
    """Measured (24 rim facets, 20 steps): smoothed, largest jump 0.3 % of the mean normal
    force; the polygonal master under the same schedule: see docs/contact.md."""
    res = solve(turning_tool("hermite"), t_end=1.0, steps=20)
    assert res.converged, res.stop_reason
    F, jumps = force_jumps(res)
    assert len(jumps) >= 12
    assert jumps.max() < 0.01, jumps
    assert np.ptp(F) < 0.02 * F.mean()


# -- Hertz ----------------------------------------------------------------------------------------
def _hertz(smoothing, **kw):
    from crackkit.problems.hertz import Hertz

    pb = Hertz(**kw)
    setup = pb.contact_setup()
    model = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    model.pairs[0].smoothing = smoothing
    res = solve(model, t_end=setup.t_end, steps=setup.steps, seat_substeps=setup.seat_substeps)
    assert res.converged
    return pb.contact_summary(res), res


def test_hertz_with_the_smoothed_master_is_as_accurate():
    """Rigid plane (the master, one straight facet: smoothing leaves it exact): the same figures.

    With a P2 master (the elastic half-space, whose top is the master) the quartic smoothing of
    quadratic facets is *less* accurate (peak pressure +28 % against -0.1 %, measured in
    benchmarks/bench_contact_smoothing.py): smoothing is opt-in and meant for straight-facet
    (polygonal) masters; see docs/contact.md."""
    kw = dict(h_contact=0.15, steps=2)   # coarse (h = a/7): a -6.6 %, both
    s0, _ = _hertz("none", **kw)
    s1, r1 = _hertz("hermite", **kw)
    for k in ("half_width_error", "peak_pressure_error"):
        assert abs(s1[k]) <= abs(s0[k]) + 1e-6, (k, s0[k], s1[k])
        assert abs(s1[k]) < 0.1
    assert max(r.energy_error for r in r1.steps) < 0.01
