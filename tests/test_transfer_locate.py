"""Point location of the state transfer (crackkit.cohesive.transfer.locate) against brute force.

Reference: the triangle that contains a point, found by testing every triangle (barycentric
coordinates >= 0). The case that failed on the needle (da = 0.5 mm, the fourth insertion): the
container of a probe next to a crack was a slim triangle whose centroid was farther than twelve
small ones across the crack, and the node took the other face's displacement (det F = -9.2).
"""
from __future__ import annotations

import numpy as np
import skfem
from hypothesis import given, settings, strategies as st

from crackkit.cohesive.transfer import _barycentric, locate


def _containers(mesh: skfem.MeshTri1, x: np.ndarray) -> list[set]:
    """Every triangle containing each point (brute force)."""
    out = []
    for j in range(x.shape[1]):
        lam = _barycentric(mesh.p[:, mesh.t], np.repeat(x[:, j:j + 1], mesh.t.shape[1], axis=1))
        out.append(set(np.flatnonzero(lam.min(axis=0) >= -1e-12).tolist()))
    return out


def test_a_slim_container_behind_many_small_triangles_is_found():
    # one large triangle (0,0)-(1,0)-(0,1); on its left, a fan of 40 tiny triangles round (0,0)
    ang = np.linspace(0.5 * np.pi, 1.5 * np.pi, 41)
    ring = 0.01 * np.vstack([np.cos(ang), np.sin(ang)])
    p = np.hstack([[[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], ring])
    t = np.array([[0, 1, 2]] + [[0, 3 + i, 4 + i] for i in range(40)]).T
    mesh = skfem.MeshTri1(p, t)
    x = np.array([[1e-3, 2e-3], [1e-3, 1e-4]])            # inside the large triangle, next to the fan
    assert locate(mesh, x).tolist() == [0, 0]
    y = np.array([[-2e-3], [1e-4]])                        # inside the fan
    assert locate(mesh, y)[0] in _containers(mesh, y)[0]


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(3, 12))
def test_every_point_gets_a_triangle_that_contains_it(seed, n):
    rng = np.random.default_rng(seed)
    mesh = skfem.MeshTri1.init_tensor(np.linspace(0, 1, n + 1) ** 2, np.linspace(0, 1, n + 1) ** 3)
    x = rng.uniform(0.0, 1.0, size=(2, 40))
    found = locate(mesh, x, k=3)                           # few first candidates: the widening search works
    for e, cont in zip(found, _containers(mesh, x)):
        assert e in cont
