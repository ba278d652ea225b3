"""Tests of the vectorised P2 elasticity assembly (crackkit.assembly)."""
from __future__ import annotations

import numpy as np
import pytest
import skfem
from hypothesis import given, settings, strategies as st
from skfem.helpers import ddot, sym_grad, trace, eye
from skfem.models.elasticity import linear_elasticity

from crackkit.fem.elasticity import ElasticityAssembler
from crackkit.fem.loads import boundary_dofs, point_load, pressure_load, traction_load
from crackkit.fem.pattern import _Pattern
from crackkit.fem.solve import reactions, solve_linear
from crackkit.errors import GeometryError, ParameterError, SolverError
from crackkit.materials import LinearElastic

P2V = skfem.ElementVector(skfem.ElementTriP2())


def _named(mesh: skfem.MeshTri, L: float = 1.0, H: float = 1.0) -> skfem.MeshTri:
    return mesh.with_boundaries({
        "left": lambda x: np.isclose(x[0], 0.0),
        "right": lambda x: np.isclose(x[0], L),
        "bottom": lambda x: np.isclose(x[1], 0.0),
        "top": lambda x: np.isclose(x[1], H),
    })


def _perturbed(mesh: skfem.MeshTri, amount: float, seed: int) -> skfem.MeshTri:
    """Move interior vertices randomly (keeps the boundary straight)."""
    rng = np.random.default_rng(seed)
    p = mesh.p.copy()
    interior = np.setdiff1d(np.arange(mesh.nvertices), mesh.boundary_nodes())
    p[:, interior] += amount * rng.uniform(-1, 1, size=(2, interior.size))
    return type(mesh)(p, mesh.t)


def _meshes():
    rng = np.random.default_rng(0)
    x = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 7)]))
    y = np.sort(np.concatenate([[0.0, 2.0], rng.uniform(0, 2, 5)]))
    yield "tensor-random", skfem.MeshTri.init_tensor(x, y)
    yield "symmetric-refined", skfem.MeshTri.init_symmetric().refined(3)
    yield "perturbed", _perturbed(skfem.MeshTri.init_sqsymmetric().refined(3), 0.02, 1)
    yield "circle", skfem.MeshTri.init_circle(3)


def _basis(mesh) -> skfem.CellBasis:
    return skfem.Basis(mesh, P2V, intorder=2)


def _relerr(A, B) -> float:
    return abs(A - B).max() / abs(B).max()


@pytest.fixture(scope="module")
def square():
    mesh = _named(_perturbed(skfem.MeshTri.init_tensor(np.linspace(0, 1, 7),
                                                       np.linspace(0, 1, 7)), 0.03, 2))
    return mesh, _basis(mesh)


# ----------------------------------------------------------------------------
# stiffness
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("name,mesh", list(_meshes()), ids=[n for n, _ in _meshes()])
@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_stiffness_matches_skfem(name, mesh, plane):
    basis = _basis(mesh)
    mat = LinearElastic(E=210.0, nu=0.3, plane=plane)
    K = ElasticityAssembler(basis, mat).stiffness()
    Kref = skfem.asm(linear_elasticity(mat.lam, mat.mu), basis)
    assert K.shape == Kref.shape
    assert _relerr(K, Kref) < 1e-12
    assert abs(K - K.T).max() <= 1e-14 * abs(K).max()


@skfem.BilinearForm
def _elasticity_w(u, v, w):
    eps_u = sym_grad(u)
    sig = 2.0 * w["mu"] * eps_u + w["lam"] * eye(trace(eps_u), 2)
    return ddot(sig, sym_grad(v))


def test_per_element_and_per_point_moduli():
    mesh = skfem.MeshTri.init_sqsymmetric().refined(3)
    basis = _basis(mesh)
    xc = mesh.p[:, mesh.t].mean(axis=1)
    mu_e = np.where(xc[0] > 0.5, 80.0, 3.0)
    lam_e = 1.7 * mu_e
    a = ElasticityAssembler(basis, lam=lam_e, mu=mu_e)
    nq = basis.dx.shape[1]
    ref = skfem.asm(_elasticity_w, basis, lam=np.repeat(lam_e[:, None], nq, 1),
                    mu=np.repeat(mu_e[:, None], nq, 1))
    assert _relerr(a.stiffness(), ref) < 1e-12
    # moduli varying inside the elements
    x = np.asarray(basis.global_coordinates())
    mu_q = 1.0 + x[0] ** 2 + x[1]
    lam_q = 2.0 + np.sin(x[0])
    ref_q = skfem.asm(_elasticity_w, basis, lam=lam_q, mu=mu_q)
    assert _relerr(a.stiffness(lam=lam_q, mu=mu_q), ref_q) < 1e-12


def test_pattern_cached_and_not_corrupted_by_callers():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 6), np.linspace(0, 1, 4))
    a = ElasticityAssembler(_basis(mesh), LinearElastic())
    K1 = a.stiffness()
    pattern = a.pattern
    K1.data[:] = 0.0
    K1.eliminate_zeros()                   # modifies indices/indptr in place
    K2 = a.stiffness(lam=2.0, mu=3.0)
    assert a.pattern is pattern
    ref = skfem.asm(linear_elasticity(2.0, 3.0), a.basis)
    assert _relerr(K2, ref) < 1e-12
    K3 = a.stiffness(material=LinearElastic(E=5.0, nu=0.2))
    assert np.array_equal(K3.indices, K2.indices) and np.array_equal(K3.indptr, K2.indptr)


def test_generic_pattern_equals_interleaved():
    mesh = skfem.MeshTri.init_symmetric().refined(2)
    basis = _basis(mesh)
    a = ElasticityAssembler(basis, LinearElastic())
    V = a.element_blocks()
    K = a.stiffness()
    perm = np.random.default_rng(3).permutation(basis.N)
    P = _Pattern(perm[basis.element_dofs], basis.N)
    assert a.pattern.interleaved and not P.interleaved
    Kp = P.matrix(P.csr_data(V))
    # Kp[perm[i], perm[j]] = K[i, j]
    assert abs(Kp[perm][:, perm] - K).max() < 1e-14 * abs(K).max()


def test_rigid_body_modes_in_kernel(square):
    mesh, basis = square
    K = ElasticityAssembler(basis, LinearElastic(E=7.0, nu=0.35)).stiffness()
    x = basis.doflocs
    modes = [np.tile([1.0, 0.0], basis.N // 2), np.tile([0.0, 1.0], basis.N // 2),
             np.where(np.arange(basis.N) % 2 == 0, -x[1], x[0])]
    for r in modes:
        assert np.abs(K @ r).max() < 1e-12 * abs(K).max() * np.abs(r).max()


def test_bad_input_messages(square):
    mesh, basis = square
    with pytest.raises(ParameterError, match="mu"):
        ElasticityAssembler(basis, lam=1.0, mu=np.ones(3)).stiffness()
    with pytest.raises(ParameterError, match="material"):
        ElasticityAssembler(basis).stiffness()
    with pytest.raises(ParameterError, match="basis"):
        ElasticityAssembler(skfem.Basis(mesh, skfem.ElementTriP2()), LinearElastic())
    with pytest.raises(ParameterError, match="facets"):
        traction_load(basis, "nope", [1.0, 0.0])
    with pytest.raises(ParameterError, match="component"):
        boundary_dofs(basis, "left", 2)


# ----------------------------------------------------------------------------
# patch tests
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_patch_uniform_traction_gives_uniform_stress(square, plane):
    mesh, basis = square
    mat = LinearElastic(E=3.0, nu=0.25, plane=plane)
    a = ElasticityAssembler(basis, mat)
    K = a.stiffness()
    sx, sy = 2.0, -1.5
    f = (traction_load(basis, "right", [sx, 0.0]) + traction_load(basis, "left", [-sx, 0.0])
         + traction_load(basis, "top", [0.0, sy]) + traction_load(basis, "bottom", [0.0, -sy]))
    # statically determinate supports: a point fixed in x and y, one in y
    nd = basis.nodal_dofs
    v0 = np.flatnonzero(np.all(np.isclose(mesh.p, 0.0), axis=0))[0]
    v1 = np.flatnonzero(np.isclose(mesh.p[0], 1.0) & np.isclose(mesh.p[1], 0.0))[0]
    fixed = [nd[0, v0], nd[1, v0], nd[1, v1]]
    u, _ = solve_linear(K, f, fixed, 0.0)
    sig = a.stress(u)
    tol = 1e-11
    assert np.abs(sig[0, 0] - sx).max() < tol
    assert np.abs(sig[1, 1] - sy).max() < tol
    assert np.abs(sig[0, 1]).max() < tol and np.abs(sig[1, 0]).max() < tol
    exx, eyy, exy = mat.strain_from_stress(sx, sy, 0.0)
    eps = a.strain(u)
    assert np.abs(eps[0, 0] - exx).max() < tol and np.abs(eps[1, 1] - eyy).max() < tol
    ns = a.nodal_stress(u)
    assert np.abs(ns[0, 0] - sx).max() < tol and np.abs(ns[1, 1] - sy).max() < tol
    pts = np.array([[0.31, 0.77, 0.5], [0.52, 0.13, 0.999]])
    sa = a.stress_at(u, pts)
    assert np.abs(sa[0, 0] - sx).max() < tol and np.abs(sa[1, 1] - sy).max() < tol
    # the reactions at the supports vanish: the load is self-equilibrated
    assert np.abs(reactions(K, u, f, fixed)).max() < 1e-11


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_patch_linear_displacement_reproduced(square, plane):
    mesh, basis = square
    mat = LinearElastic(E=10.0, nu=0.3, plane=plane)
    a = ElasticityAssembler(basis, mat)
    K = a.stiffness()
    G = np.array([[1e-3, 4e-4], [-2e-4, 3e-3]])
    c = np.array([0.1, -0.2])
    x = basis.doflocs
    comp = np.arange(basis.N) % 2
    exact = c[comp] + G[comp, 0] * x[0] + G[comp, 1] * x[1]
    D = boundary_dofs(basis)
    u, _ = solve_linear(K, np.zeros(basis.N), D, exact[D])
    assert np.abs(u - exact).max() < 1e-13
    eps = a.strain(u)
    E = 0.5 * (G + G.T)
    for i in range(2):
        for j in range(2):
            assert np.abs(eps[i, j] - E[i, j]).max() < 1e-12
    sig = a.stress(u)
    ref = mat.stress(E.copy())
    assert np.abs(sig - ref[:, :, None, None]).max() < 1e-11
    H = a.gradient_at(u, np.array([[0.2, 0.9], [0.4, 0.05]]))
    assert np.abs(H - G[:, :, None]).max() < 1e-12
    assert np.isclose(a.strain_energy(u), 0.5 * u @ (K @ u), rtol=1e-10)


def test_quadratic_field_gradient_at_points(square):
    """P2 reproduces quadratics: the gradient at arbitrary points is exact."""
    mesh, basis = square
    a = ElasticityAssembler(basis, LinearElastic())
    x = basis.doflocs
    comp = np.arange(basis.N) % 2
    u = np.where(comp == 0, x[0] ** 2 + x[0] * x[1], 3 * x[1] ** 2 - x[0])
    pts = np.random.default_rng(5).uniform(0.01, 0.99, size=(2, 20))
    H = a.gradient_at(u, pts)
    assert np.allclose(H[0, 0], 2 * pts[0] + pts[1], atol=1e-12)
    assert np.allclose(H[0, 1], pts[0], atol=1e-12)
    assert np.allclose(H[1, 0], -1.0, atol=1e-12)
    assert np.allclose(H[1, 1], 6 * pts[1], atol=1e-12)
    with pytest.raises(GeometryError):
        a.stress_at(u, np.array([[1.5], [0.5]]))


# ----------------------------------------------------------------------------
# loads and DOFs
# ----------------------------------------------------------------------------
def test_traction_load_resultants(square):
    mesh, basis = square
    even = np.arange(basis.N) % 2 == 0
    f = traction_load(basis, "top", [0.5, -2.0])
    assert np.isclose(f[even].sum(), 0.5) and np.isclose(f[~even].sum(), -2.0)
    # a callable traction, integrated exactly: t_y = x^2 on the top edge
    g = traction_load(basis, "top", lambda x: np.stack([0 * x[0], x[0] ** 2]))
    assert np.isclose(g[~even].sum(), 1.0 / 3.0, rtol=1e-12)
    # moment about the origin of t_y = x^2 -> int x^3 = 1/4
    xd = basis.doflocs
    assert np.isclose((g[~even] * xd[0][~even]).sum(), 0.25, rtol=1e-12)
    # a mesh instead of a basis gives the same vector
    assert np.allclose(traction_load(mesh, "top", [0.5, -2.0]), f)
    p = pressure_load(basis, "right", 3.0)
    assert np.isclose(p[even].sum(), -3.0) and np.isclose(p[~even].sum(), 0.0, atol=1e-14)


def test_point_load_and_boundary_dofs(square):
    mesh, basis = square
    f = point_load(basis, [1.0, 1.0], [2.0, -1.0])
    v = np.flatnonzero(np.all(np.isclose(mesh.p, 1.0), axis=0))[0]
    assert f[basis.nodal_dofs[0, v]] == 2.0 and f[basis.nodal_dofs[1, v]] == -1.0
    assert np.count_nonzero(f) == 2
    with pytest.raises(GeometryError):
        point_load(basis, [0.5001, 0.3], [1.0, 0.0])
    nfac = len(mesh.boundaries["left"])
    dx = boundary_dofs(basis, "left", 0)
    dy = boundary_dofs(basis, "left", 1)
    assert dx.size == dy.size == 2 * nfac + 1
    assert np.all(dx % 2 == 0) and np.array_equal(dy, dx + 1)
    assert np.allclose(basis.doflocs[0, dx], 0.0)
    assert np.array_equal(boundary_dofs(basis, "left"), np.union1d(dx, dy))
    assert np.array_equal(boundary_dofs(basis, lambda x: np.isclose(x[0], 0.0), 0), dx)


def test_reactions_balance_applied_load(square):
    mesh, basis = square
    a = ElasticityAssembler(basis, LinearElastic(E=2.0, nu=0.3))
    K = a.stiffness()
    f = traction_load(basis, "right", [1.0, 0.25])
    D = boundary_dofs(basis, "left")
    u, solver = solve_linear(K, f, D)
    r = reactions(K, u, f, D)
    even = D % 2 == 0
    assert np.isclose(r[even].sum(), -1.0) and np.isclose(r[~even].sum(), -0.25)
    # reuse the factorisation for two more load cases at once
    F = np.stack([f, 2.0 * f], axis=1)
    U = solver.solve(F)
    assert np.allclose(U[:, 0], u, atol=1e-14 * np.abs(u).max()) and np.allclose(U[:, 1], 2 * u)


def test_missing_supports_raise_solver_error(square):
    mesh, basis = square
    K = ElasticityAssembler(basis, LinearElastic()).stiffness()
    f = traction_load(basis, "right", [1.0, 0.0])
    with pytest.raises(SolverError, match="singular"):
        solve_linear(K, f, boundary_dofs(basis, "left", 0), backend="superlu")


# ----------------------------------------------------------------------------
# property-based
# ----------------------------------------------------------------------------
_small = skfem.MeshTri.init_tensor(np.linspace(0, 2, 5), np.linspace(0, 1, 4))
_small = _named(_small, L=2.0)
_small_basis = _basis(_small)
_small_K = ElasticityAssembler(_small_basis, LinearElastic(E=5.0, nu=0.3)).stiffness()
_small_D = boundary_dofs(_small_basis, "left")


@settings(max_examples=30, deadline=None)
@given(tx=st.floats(-1e3, 1e3), ty=st.floats(-1e3, 1e3),
       scale=st.floats(-1e6, 1e6).filter(lambda s: abs(s) > 1e-6),
       backend=st.sampled_from(["superlu", "auto"]))
def test_solution_scales_linearly_with_load(tx, ty, scale, backend):
    f = traction_load(_small_basis, "right", [tx, ty])
    u, solver = solve_linear(_small_K, f, _small_D, backend=backend)
    us = solver.solve(scale * f)
    tol = 1e-12 * max(np.abs(us).max(), 1e-300)
    assert np.abs(us - scale * u).max() <= tol
    # and linearly with a prescribed displacement
    ud = solver.solve(np.zeros_like(f), fixed_values=scale)
    ud1 = solver.solve(np.zeros_like(f), fixed_values=1.0)
    assert np.abs(ud - scale * ud1).max() <= 1e-12 * abs(scale) * np.abs(ud1).max()
