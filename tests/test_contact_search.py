"""Contact search: candidate pairs, projections, segmentation, surfaces from named boundaries."""
from __future__ import annotations

import numpy as np
import pytest
import skfem
from hypothesis import given, settings
from hypothesis import strategies as st

from crackkit.contact.bodies import Body, MultiBody, RigidSurface, curved_mesh
from crackkit.contact.search import (PREFER_ETA_TOL, candidate_pairs, closest_master, project,
                                    segment_breaks, shape)
from crackkit.materials import LinearElastic


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 40), st.integers(1, 40))
def test_candidate_pairs_match_brute_force(seed, na, nb):
    rng = np.random.default_rng(seed)
    lo_a = rng.uniform(0, 10, (na, 2))
    box_a = np.hstack([lo_a, lo_a + rng.uniform(0.01, 2, (na, 2))])
    lo_b = rng.uniform(0, 10, (nb, 2))
    box_b = np.hstack([lo_b, lo_b + rng.uniform(0.01, 2, (nb, 2))])
    i, j = candidate_pairs(box_a, box_b)
    got = set(zip(i.tolist(), j.tolist()))
    want = {(p, q) for p in range(na) for q in range(nb)
            if box_a[p, 0] <= box_b[q, 2] and box_b[q, 0] <= box_a[p, 2]
            and box_a[p, 1] <= box_b[q, 3] and box_b[q, 1] <= box_a[p, 3]}
    assert got == want


def test_projection_on_quadratic_facet_is_orthogonal():
    rng = np.random.default_rng(1)
    n = 200
    xf = np.zeros((n, 3, 2))
    xf[:, 0] = [-1.0, 0.0]
    xf[:, 1] = [1.0, 0.0]
    xf[:, 2] = np.c_[rng.uniform(-0.1, 0.1, n), rng.uniform(-0.2, 0.2, n)]
    p = np.c_[rng.uniform(-0.8, 0.8, n), rng.uniform(-0.3, 0.3, n)]
    eta = project(p, xf)
    N, dN, _ = shape(3, eta)
    x = np.einsum("na,naj->nj", N, xf)
    t = np.einsum("na,naj->nj", dN, xf)
    assert np.abs(np.einsum("nj,nj->n", p - x, t)).max() < 1e-12


def test_segment_breaks_are_projected_master_ends():
    xs = np.array([[[0.0, 0.0], [1.0, 0.0]]])
    xm = np.array([[[0.7, 1e-3], [0.3, 1e-3]], [[0.3, 1e-3], [-0.2, 1e-3]]])
    f, xi = segment_breaks(xs, xm, np.array([0, 0]), np.array([0, 1]), reach=0.1)
    assert f.tolist() == [0, 0]
    assert np.allclose(np.sort(xi), [2 * 0.3 - 1, 2 * 0.7 - 1])


def test_closest_master_rejects_facets_that_do_not_face_the_point():
    # a thin strip: the slave point below the strip must see its bottom face only
    xm = np.array([[[0.0, 0.0], [1.0, 0.0]],   # bottom face of 0 < y < 0.1, outward normal -y
                   [[1.0, 0.1], [0.0, 0.1]]])  # top face, outward normal +y
    ps = np.array([[0.5, 0.05 - 0.06]])
    ns = np.array([[0.0, 1.0]])  # slave below, facing up
    hit = closest_master(ps, ns, np.array([0]), xm, np.array([0, 0]), np.array([0, 1]), reach=1.0)
    assert hit.master[0] == 0 and hit.gap[0] == pytest.approx(0.01)


def test_a_point_keeps_its_facet_within_the_hysteresis_band_at_a_kink():
    # master above y = 0 with a kink at x = 1: facet 0 along y = 0, facet 1 rising to (2, 0.1)
    xm = np.array([[[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [2.0, 0.1]]])
    ns = np.array([[0.0, 1.0]])
    pair_s, pair_m = np.array([0, 0]), np.array([0, 1])

    def hit(x, prefer):
        return closest_master(np.array([[x, -0.01]]), ns, np.array([0]), xm, pair_s, pair_m, reach=1.0,
                              prefer=None if prefer is None else np.array([prefer]))

    # just past the vertex (facet 0's parameter 2 x - 1 = 1.02: overshoot 0.02, inside the band of 0.05)
    assert PREFER_ETA_TOL == 0.05
    assert hit(1.01, None).master[0] == 1  # no history: the facet the point projects onto
    kept = hit(1.01, 0)
    assert kept.master[0] == 0 and kept.gap[0] == pytest.approx(0.01)  # the distance to the line y = 0
    assert hit(1.01, 1).master[0] == 1
    # beyond the band (overshoot 0.1): the preferred facet is let go
    assert hit(1.05, 0).master[0] == 1


def _square():
    m = skfem.MeshTri.init_tensor(np.linspace(0, 1, 5), np.linspace(0, 1, 5))
    return m.with_boundaries({"bottom": lambda x: np.isclose(x[1], 0), "top": lambda x: np.isclose(x[1], 1)})


def test_surface_orientation_outward_normals_and_chains():
    body = Body("b", _square(), LinearElastic(1.0, 0.3))
    mb = MultiBody([body])
    for name, n_out in (("bottom", [0, -1]), ("top", [0, 1])):
        s = mb.surface("b", [name])
        d = s.X[:, 1] - s.X[:, 0]
        n = np.c_[d[:, 1], -d[:, 0]] / np.linalg.norm(d, axis=1)[:, None]
        assert np.allclose(n, n_out)
        assert len(s.chain_length) == 1 and s.chain_length[0] == pytest.approx(1.0)
        assert np.allclose(np.sort(s.S0), [0, 0.25, 0.5, 0.75])
    g = MultiBody([body], [RigidSurface("g", [(-1, 0), (2, 0)], side="left")]).surface("g")
    d = g.X[:, 1] - g.X[:, 0]
    assert np.allclose(np.c_[d[:, 1], -d[:, 0]] / np.linalg.norm(d, axis=1)[:, None], [[0, 1]])


def test_crack_faces_are_contact_surfaces():
    from crackkit.geometry import CrackPath, Domain
    from crackkit.mesh import build_mesh

    cm = build_mesh(Domain.rectangle(0, -1, 2, 1), [CrackPath.straight((0, 0), (1, 0))], h=0.25, h_tip=0.05)
    body = Body("b", cm, LinearElastic(1.0, 0.3))
    mb = MultiBody([body])
    plus, minus = mb.surface("b", ["crack0_plus"]), mb.surface("b", ["crack0_minus"])
    for s, sign in ((plus, -1), (minus, 1)):
        d = s.X[:, 1] - s.X[:, 0]
        n = np.c_[d[:, 1], -d[:, 0]] / np.linalg.norm(d, axis=1)[:, None]
        # the + face (upper side) has its outward normal pointing down into the crack
        assert np.allclose(n[:, 1], sign)
    assert plus.L0.sum() == pytest.approx(1.0) and minus.L0.sum() == pytest.approx(1.0)


def test_curved_mesh_puts_midside_nodes_on_the_circle():
    from crackkit.problems.hertz import Hertz

    pb = Hertz(h_contact=0.3)
    cm = pb._mesh(pb.domain())
    m2 = curved_mesh(cm, {"surface": ((0.0, 1.0), 1.0)})
    b = Body("c", m2, LinearElastic(1.0, 0.3))
    s = MultiBody([b]).surface("c", ["surface"])
    r = np.linalg.norm(s.X - np.array([0.0, 1.0]), axis=2)
    assert np.abs(r - 1.0).max() < 1e-12
