"""Tests of the sparse direct solver back-ends (crackkit.linalg)."""
from __future__ import annotations

import importlib
import sys
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
import skfem
from hypothesis import given, settings, strategies as st

import crackkit.linalg as linalg
import crackkit.linalg.backends as backends
from crackkit.fem.elasticity import ElasticityAssembler
from crackkit.fem.loads import boundary_dofs
from crackkit.errors import ParameterError, SolverError
from crackkit.materials import LinearElastic
from crackkit.linalg import ENV_VAR, available_backends, factorize, resolve_backend, solve
from crackkit.linalg.pardiso import PardisoFactorization
from crackkit.linalg.storage import upper_with_diagonal

HAVE_PARDISO = "pardiso" in available_backends()
needs_pardiso = pytest.mark.skipif(not HAVE_PARDISO, reason="pypardiso/MKL not available")
ALL = ["superlu"] + (["pardiso"] if HAVE_PARDISO else [])


def _elasticity(n: int = 21, nu: float = 0.3, fix: str = "xy"):
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 2, 2 * n - 1), np.linspace(0, 1, n))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=2)
    K = ElasticityAssembler(basis, LinearElastic(E=1.0, nu=nu)).stiffness()
    left = lambda x: np.isclose(x[0], 0.0)  # noqa: E731
    if fix == "xy":
        D = boundary_dofs(basis, left)
    elif fix == "x":
        D = boundary_dofs(basis, left, 0)
    else:
        D = np.array([], dtype=int)
    free = np.setdiff1d(np.arange(basis.N), D)
    return K[free][:, free].tocsr()


@pytest.fixture(scope="module")
def system():
    A = _elasticity()
    rng = np.random.default_rng(0)
    return A, rng.standard_normal(A.shape[0]), rng.standard_normal((A.shape[0], 3))


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)


def _res(A, x, b) -> float:
    return np.linalg.norm(A @ x - b) / np.linalg.norm(b)


# ----------------------------------------------------------------------------
# back-ends agree, reuse
# ----------------------------------------------------------------------------
@needs_pardiso
def test_superlu_and_pardiso_agree(system):
    A, b, _ = system
    x_s = factorize(A, "superlu").solve(b)
    x_p = factorize(A, "pardiso").solve(b)
    x_n = factorize(A, "pardiso", symmetric=False).solve(b)
    x_u = factorize(A, "superlu", symmetric=False).solve(b)
    scale = np.abs(x_s).max()
    for x in (x_p, x_n, x_u):
        assert np.abs(x - x_s).max() <= 1e-10 * scale
    assert _res(A, x_s, b) < 1e-12


@pytest.mark.parametrize("backend", ALL)
def test_reuse_for_more_right_hand_sides(system, backend, monkeypatch):
    A, b, B = system
    fact = factorize(A, backend)
    assert fact.backend == backend
    info = fact.info
    assert info["backend"] == backend and info["n"] == A.shape[0] and info["nnz"] == A.nnz
    assert info["factor_seconds"] > 0 and info["cond_estimate"] < 1e12
    if backend == "pardiso":
        phases = []
        orig = PardisoFactorization._call

        def spy(self, phase, *args):
            phases.append(phase)
            return orig(self, phase, *args)

        monkeypatch.setattr(PardisoFactorization, "_call", spy)
    x1 = fact.solve(b)
    X = fact.solve(B)
    x2 = fact(2.0 * b)
    assert X.shape == B.shape and x1.shape == b.shape
    assert _res(A, x1, b) < 1e-12 and _res(A, X, B) < 1e-12
    assert np.abs(x2 - 2.0 * x1).max() <= 1e-13 * np.abs(x1).max()
    for k in range(B.shape[1]):
        assert np.abs(X[:, k] - fact.solve(B[:, k])).max() <= 1e-12 * np.abs(X[:, k]).max()
    if backend == "pardiso":
        assert set(phases) == {33}               # solve phase only: no refactorisation


@needs_pardiso
def test_two_pardiso_factorizations_do_not_clobber_each_other():
    A1 = _elasticity(11)
    A2 = (_elasticity(11, nu=0.45) * 3.0).tocsr()
    b = np.ones(A1.shape[0])
    ref1 = factorize(A1, "superlu").solve(b)
    ref2 = factorize(A2, "superlu").solve(b)

    def close(x, ref):
        return np.abs(x - ref).max() <= 1e-10 * np.abs(ref).max()

    f1 = factorize(A1, "pardiso")
    f2 = factorize(A2, "pardiso")
    g = factorize(A1, "pardiso", symmetric=False)
    for _ in range(2):
        assert close(f1.solve(b), ref1)
        assert close(f2.solve(b), ref2)
        assert close(g.solve(b), ref1)
    f2.close()
    assert close(f1.solve(b), ref1)
    with pytest.raises(SolverError, match="closed"):
        f2.solve(b)


def test_convenience_solve_and_dense_input():
    A = np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]])
    b = np.array([1.0, 2.0, 3.0])
    for backend in ALL + ["auto"]:
        x = solve(A, b, backend=backend)
        assert np.allclose(A @ x, b, atol=1e-14)
    N = np.array([[2.0, 1.0], [0.0, 3.0]])           # not symmetric
    for backend in ALL:
        assert np.allclose(N @ solve(N, [1.0, 1.0], backend, symmetric=False), 1.0)


# ----------------------------------------------------------------------------
# selection
# ----------------------------------------------------------------------------
def test_backend_selection(monkeypatch):
    assert "superlu" in available_backends()
    assert resolve_backend("auto") == available_backends()[0]
    assert resolve_backend(None) == available_backends()[0]
    assert resolve_backend(" SuperLU ") == "superlu"
    if HAVE_PARDISO:
        assert resolve_backend("auto") == "pardiso"
    monkeypatch.setenv(ENV_VAR, "superlu")
    assert resolve_backend("auto") == "superlu"
    assert factorize(sp.eye(3) * 2.0).backend == "superlu"
    if HAVE_PARDISO:
        assert resolve_backend("pardiso") == "pardiso"   # an explicit argument wins


def test_unknown_backend_message(monkeypatch):
    with pytest.raises(ParameterError) as err:
        factorize(sp.eye(3), backend="mumps")
    e = err.value
    assert e.key == "solver" and e.value == "mumps"
    msg = str(e)
    for name in ("solver", "mumps", "auto", "superlu", "pardiso"):
        assert name in msg
    monkeypatch.setenv(ENV_VAR, "umfpack")
    with pytest.raises(ParameterError, match="CRACKKIT_SOLVER") as err:
        factorize(sp.eye(3))
    assert err.value.key == "solver" and err.value.value == "umfpack"


def test_pardiso_requested_but_missing(monkeypatch):
    monkeypatch.setattr(backends, "mkl_pardiso", lambda: None)
    assert available_backends() == ["superlu"]
    assert resolve_backend("auto") == "superlu"
    with pytest.raises(ParameterError, match="pardiso"):
        resolve_backend("pardiso")


# ----------------------------------------------------------------------------
# failures
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("fix", ["none", "x"])
def test_floating_elastic_body_is_singular(backend, fix):
    A = _elasticity(9, fix=fix)
    with pytest.raises(SolverError, match="singular") as err:
        factorize(A, backend)
    assert "Dirichlet" in str(err.value)


@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("symmetric", [True, False])
def test_small_singular_matrices(backend, symmetric):
    exact = sp.csr_matrix(np.array([[1.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    with pytest.raises(SolverError, match="singular"):
        factorize(exact, backend, symmetric=symmetric)
    empty_row = sp.csr_matrix(np.array([[1.0, 0.0], [0.0, 0.0]]))
    with pytest.raises(SolverError, match="empty row"):
        factorize(empty_row, backend, symmetric=symmetric)
    with pytest.raises(SolverError, match="non-finite"):
        factorize(sp.csr_matrix(np.array([[1.0, np.nan], [np.nan, 1.0]])), backend)


@needs_pardiso
def test_nonsymmetric_matrix_flagged_for_symmetric_pardiso():
    rng = np.random.default_rng(1)
    A = (sp.random(60, 60, density=0.1, random_state=2) + 10 * sp.eye(60)).tocsr()
    with pytest.raises(SolverError, match="symmetric=False"):
        factorize(A, "pardiso", symmetric=True)
    b = rng.standard_normal(60)
    assert _res(A, factorize(A, "pardiso", symmetric=False).solve(b), b) < 1e-12


def test_bad_shapes():
    with pytest.raises(ParameterError, match="square"):
        factorize(sp.csr_matrix(np.ones((2, 3))))
    f = factorize(sp.eye(4).tocsr() * 2.0, "superlu")
    with pytest.raises(ParameterError, match="b"):
        f.solve(np.ones(5))


@pytest.mark.parametrize("backend", ALL)
def test_missing_diagonal_entries_and_indefinite(backend):
    """A symmetric indefinite matrix with structurally zero diagonal entries."""
    A = sp.csr_matrix(np.array([[0.0, 2.0, 0.0], [2.0, 0.0, 1.0], [0.0, 1.0, 3.0]]))
    A.eliminate_zeros()
    b = np.array([1.0, -2.0, 0.5])
    f = factorize(A, backend)
    assert np.allclose(A @ f.solve(b), b, atol=1e-13)
    swap = sp.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    swap.eliminate_zeros()
    f = factorize(swap, backend)
    assert np.allclose(f.solve([2.0, 3.0]), [3.0, 2.0], atol=1e-14)


# ----------------------------------------------------------------------------
# property-based
# ----------------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(5, 60),
       scale=st.floats(-1e8, 1e8).filter(lambda s: abs(s) > 1e-8))
def test_random_spd_systems_backends_agree_and_scale(seed, n, scale):
    rng = np.random.default_rng(seed)
    R = sp.random(n, n, density=0.15, random_state=rng)
    A = (R @ R.T + sp.eye(n)).tocsr()
    b = rng.standard_normal(n)
    xs = []
    for backend in ALL:
        f = factorize(A, backend)
        x = f.solve(b)
        assert np.abs(f.solve(scale * b) - scale * x).max() <= 1e-12 * abs(scale) * np.abs(x).max()
        xs.append(x)
    for x in xs[1:]:
        assert np.abs(x - xs[0]).max() <= 1e-10 * np.abs(xs[0]).max()


def _mixed(n: int, kappa: float | None, fixed: bool):
    """Taylor-Hood (P2-P1) displacement-pressure saddle-point matrix."""
    from skfem.models.elasticity import linear_elasticity
    from skfem.models.general import divergence
    from skfem.models.poisson import mass

    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, n), np.linspace(0, 1, n))
    bu = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=4)
    bp = skfem.Basis(mesh, skfem.ElementTriP1(), intorder=4)
    K = skfem.asm(linear_elasticity(0.0, 1.0), bu)
    B = -skfem.asm(divergence, bu, bp)
    C = sp.csr_matrix((bp.N, bp.N)) if kappa is None else -skfem.asm(mass, bp) / kappa
    free = np.arange(bu.N)
    if fixed:
        free = np.setdiff1d(free, bu.get_dofs(lambda x: np.isclose(x[0], 0.0)).all())
    return sp.bmat([[K[free][:, free], B[:, free].T], [B[:, free], C]]).tocsr()


@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("kappa", [1e3, 1e9, None], ids=["k1e3", "k1e9", "incompressible"])
def test_saddle_point_systems_are_not_flagged(backend, kappa):
    """Symmetric indefinite mixed systems (badly scaled ones too) factorise fine,
    and lose their supports -> singular."""
    A = _mixed(13, kappa, fixed=True)
    b = np.random.default_rng(4).standard_normal(A.shape[0])
    f = factorize(A, backend)
    x = f.solve(b)
    assert np.linalg.norm(A @ x - b) <= 1e-8 * (abs(A).max() * np.linalg.norm(x))
    assert f.info["probe_residual"] < 1e-3
    with pytest.raises(SolverError, match="singular"):
        factorize(_mixed(13, kappa, fixed=False), backend)


@pytest.mark.parametrize("backend", ALL)
def test_ill_conditioned_but_regular_not_flagged(backend):
    """A bi-material with a 1e6 stiffness contrast (cond ~ 1e11) is accepted."""
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 21), np.linspace(0, 1, 21))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=2)
    xc = mesh.p[:, mesh.t].mean(axis=1)
    mu = np.where(xc[0] > 0.5, 1.0, 1e-6)
    K = ElasticityAssembler(basis, lam=1.5 * mu, mu=mu).stiffness()
    free = np.setdiff1d(np.arange(basis.N),
                        boundary_dofs(basis, lambda x: np.isclose(x[0], 0.0)))
    f = factorize(K[free][:, free], backend)
    assert 1e8 < f.info["cond_estimate"] < 1e14


# ----------------------------------------------------------------------------
# the old path
# ----------------------------------------------------------------------------
def test_old_module_path_warns_and_gives_the_same_objects():
    """``crackkit.solvers.linear`` (moved to ``crackkit.linalg``) warns and re-exports."""
    saved = sys.modules.pop("crackkit.solvers.linear", None)
    try:
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            old = importlib.import_module("crackkit.solvers.linear")
        assert any(issubclass(w.category, DeprecationWarning) and "crackkit.linalg" in str(w.message)
                   for w in rec)
        for name in linalg.__all__:
            assert getattr(old, name) is getattr(linalg, name)
        assert old._upper_with_diagonal is upper_with_diagonal
        assert old._PardisoFactorization is PardisoFactorization
    finally:
        if saved is not None:
            sys.modules["crackkit.solvers.linear"] = saved
