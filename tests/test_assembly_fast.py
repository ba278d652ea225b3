"""Lazy basis, fast facets and the upper-triangle assembly (crackkit.assembly)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from skfem.models.elasticity import linear_elasticity

from crackkit.fem.basis import LazyCellBasis, prime_facets
from crackkit.fem.elasticity import ElasticityAssembler
from crackkit.materials import LinearElastic

P2V = skfem.ElementVector(skfem.ElementTriP2())


def _meshes():
    rng = np.random.default_rng(5)
    x = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 6)]))
    yield skfem.MeshTri.init_tensor(x, np.linspace(0, 2, 5))
    yield skfem.MeshTri.init_circle(2)
    yield skfem.MeshTri.init_symmetric().refined(2)


@pytest.mark.parametrize("mesh", list(_meshes()))
def test_prime_facets_equals_skfem(mesh):
    ref_f, ref_t2f = skfem.MeshTri1.build_entities(mesh.t, mesh.elem.refdom.facets)
    m = type(mesh)(mesh.p, mesh.t)
    prime_facets(m)
    assert np.array_equal(m.facets, ref_f) and m.facets.dtype == ref_f.dtype
    assert m.facets.flags.c_contiguous
    assert np.array_equal(m.t2f, ref_t2f) and m.t2f.dtype == ref_t2f.dtype
    ref_f2t = skfem.MeshTri1.build_inverse(mesh.t, ref_t2f)
    assert np.array_equal(m.f2t, ref_f2t) and m.f2t.dtype == ref_f2t.dtype
    prime_facets(m)  # a second call leaves them alone
    assert np.array_equal(m.facets, ref_f)


@pytest.mark.parametrize("mesh", list(_meshes()))
@pytest.mark.parametrize("elem", [skfem.ElementTriP2(), skfem.ElementTriP1()], ids=["P2", "P1"])
def test_lazy_basis_equals_cell_basis(mesh, elem):
    ev = skfem.ElementVector(elem)
    ref = skfem.Basis(mesh, ev, intorder=2)
    m = type(mesh)(mesh.p, mesh.t)
    prime_facets(m)
    lazy = LazyCellBasis(m, ev, intorder=2)
    assert isinstance(lazy, skfem.CellBasis)
    assert np.array_equal(lazy.element_dofs, ref.element_dofs) and lazy.N == ref.N
    K = ElasticityAssembler(lazy, LinearElastic(E=3.0, nu=0.3)).stiffness()
    assert "_lazy_basis" not in lazy.__dict__ and "_lazy_dx" not in lazy.__dict__
    mat = LinearElastic(E=3.0, nu=0.3)
    Kref = skfem.asm(linear_elasticity(mat.lam, mat.mu), ref)
    assert abs(K - Kref).max() <= 1e-12 * abs(Kref).max()
    assert np.array_equal(lazy.dx, ref.dx) and np.array_equal(lazy.doflocs, ref.doflocs)
    for a, b in zip(lazy.basis, ref.basis):
        assert np.array_equal(a[0].grad, b[0].grad) and np.array_equal(np.asarray(a[0]), np.asarray(b[0]))
    # it interpolates like the original
    u = np.random.default_rng(0).standard_normal(ref.N)
    assert np.allclose(lazy.interpolate(u).grad, ref.interpolate(u).grad, rtol=0, atol=1e-12)


def _curved_basis():
    m = skfem.MeshTri2.init_circle(1)
    return skfem.Basis(m, P2V, intorder=4)


@pytest.mark.parametrize("case", ["affine-P2", "affine-P1", "curved", "pointwise", "per-element"])
def test_upper_stiffness_is_the_upper_triangle(case):
    mesh = skfem.MeshTri.init_symmetric().refined(2)
    lam = mu = None
    if case == "affine-P1":
        basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()), intorder=1)
    elif case == "curved":
        basis = _curved_basis()
    else:
        basis = skfem.Basis(mesh, P2V, intorder=2)
    a = ElasticityAssembler(basis, LinearElastic(E=2.0, nu=0.25))
    if case == "pointwise":
        x = np.asarray(basis.global_coordinates())
        lam, mu = 1.0 + x[0] ** 2, 2.0 + np.sin(x[1])
    elif case == "per-element":
        xc = mesh.p[:, mesh.t].mean(axis=1)
        mu = np.where(xc[0] > 0.5, 10.0, 1.0)
        lam = 1.5 * mu
    assert a._affine == (case != "curved")
    K = a.stiffness(lam=lam, mu=mu)
    U = a.upper_stiffness(lam=lam, mu=mu)
    assert abs(K - K.T).max() == 0.0                  # mirror-image lower half
    ref = sp.triu(K, format="csr")
    ref.sort_indices()
    assert np.array_equal(U.indptr, ref.indptr) and np.array_equal(U.indices, ref.indices)
    assert np.array_equal(U.data, ref.data)
    assert np.array_equal(U.indices[U.indptr[:-1]], np.arange(K.shape[0]))  # diagonal first
    # the blocks agree with the batched quadrature of the basis arrays
    if case != "curved":
        generic = ElasticityAssembler(basis, LinearElastic(E=2.0, nu=0.25))
        generic._affine = False
        Kg = generic.stiffness(lam=lam, mu=mu)
        assert abs(K - Kg).max() <= 1e-13 * abs(Kg).max()


def test_upper_pattern_with_an_unused_node():
    """A node in no element gives empty rows (and a clear error when factorised)."""
    from crackkit.fem.pattern import _Pattern
    from crackkit.errors import SolverError
    from crackkit.linalg import factorize

    mesh = skfem.MeshTri.init_symmetric().refined(1)
    basis = skfem.Basis(mesh, P2V, intorder=2)
    V = ElasticityAssembler(basis, LinearElastic()).element_blocks()
    P = _Pattern(basis.element_dofs + 2, basis.N + 2)       # node 0 unused
    K = P.matrix(P.csr_data(V))
    U = P.upper_matrix(P.upper_data(P.node_values(*P.pair_values(V), stacked=False)))
    ref = sp.triu(K, format="csr")
    assert K[:2].nnz == 0
    assert np.array_equal(U.indptr, ref.indptr) and np.array_equal(U.indices, ref.indices)
    assert np.array_equal(U.data, ref.data)
    with pytest.raises(SolverError, match="empty row"):
        factorize(U, upper=True)
