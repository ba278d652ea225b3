"""Refactorisation reusing the symbolic analysis (Factorization.refactor) and its use in NewtonSolver."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import skfem

from crackkit.fem.elasticity import ElasticityAssembler
from crackkit.fem.loads import boundary_dofs
from crackkit.cohesive import Bilinear
from crackkit.errors import SolverError
from crackkit.materials import LinearElastic
from crackkit.linalg import ENV_VAR, available_backends, factorize
from crackkit.linalg.pardiso import PardisoFactorization
from crackkit.solvers.nonlinear import NewtonSolver
from test_nonlinear_solver import PeelingChain as _Chain  # the peeling chain model
from test_nonlinear_solver import series_force  # the closed form of the softening spring

HAVE_PARDISO = "pardiso" in available_backends()
needs_pardiso = pytest.mark.skipif(not HAVE_PARDISO, reason="pypardiso/MKL not available")
ALL = ["superlu"] + (["pardiso"] if HAVE_PARDISO else [])


@pytest.fixture(autouse=True)
def _no_env(monkeypatch):
    monkeypatch.delenv(ENV_VAR, raising=False)


def _same_pattern(A: sp.csr_matrix, data: np.ndarray) -> sp.csr_matrix:
    """``A``'s pattern (explicit zeros kept) with new values."""
    return sp.csr_matrix((np.asarray(data, dtype=float), A.indices.copy(), A.indptr.copy()), shape=A.shape)


def _spd(n: int = 40, seed: int = 0) -> sp.csr_matrix:
    """A 2D Laplacian plus a random diagonal shift: SPD, FE-like pattern."""
    m = int(np.sqrt(n))
    T = sp.diags([-np.ones(m - 1), 2 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    L = (sp.kron(sp.eye(m), T) + sp.kron(T, sp.eye(m))).tocsr()
    d = np.random.default_rng(seed).uniform(0.1, 1.0, L.shape[0])
    A = (L + sp.diags(d)).tocsr()
    A.sort_indices()
    return A


def _indefinite(seed: int = 0) -> sp.csr_matrix:
    """A symmetric saddle-point matrix [[K, B^T], [B, -C]]: indefinite, regular."""
    K = _spd(36, seed)
    rng = np.random.default_rng(seed + 1)
    B = sp.random(8, K.shape[0], density=0.3, random_state=seed + 2, data_rvs=rng.standard_normal)
    C = sp.diags(rng.uniform(0.01, 0.1, 8))
    A = sp.bmat([[K, B.T], [B, -C]]).tocsr()
    A.sort_indices()
    return A


def _sym_values(A: sp.csr_matrix, seed: int) -> np.ndarray:
    """New values on ``A``'s (symmetric) pattern, keeping the matrix symmetric and of the same kind."""
    rng = np.random.default_rng(seed)
    S = sp.csr_matrix((rng.uniform(0.5, 1.5, A.nnz), A.indices, A.indptr), shape=A.shape)
    S = (S + S.T) * 0.5                       # symmetric multipliers on the symmetric pattern
    S = S.tocsr()
    S.sort_indices()
    assert np.array_equal(S.indices, A.indices)
    return A.data * S.data


def _elastic_with_springs(springs: float) -> sp.csr_matrix:
    """P1 plane elasticity on a square with grounding springs on the left edge's DOFs (the springs
    are stored even when zero, so ``springs=0`` is the floating body on the same pattern)."""
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 7), np.linspace(0, 1, 7))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP1()))
    K = ElasticityAssembler(basis, LinearElastic(E=1.0, nu=0.3)).stiffness().tocsr()
    D = boundary_dofs(basis, lambda x: np.isclose(x[0], 0.0))
    pen = np.zeros(basis.N)
    pen[D] = 1.0
    P = sp.csr_matrix((pen, (np.arange(basis.N), np.arange(basis.N))), shape=K.shape)
    A = (K + P).tocsr()                      # pattern with every diagonal entry
    A.sort_indices()
    return _same_pattern(A, A.data - P[A.nonzero()].A1 * (1.0 - springs))


# ----------------------------------------------------------------------------
# same pattern: same answer as a fresh factorisation
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("kind", ["spd", "indefinite"])
@pytest.mark.parametrize("upper", [False, True])
def test_refactor_matches_a_fresh_factorisation(backend, kind, upper):
    A = _spd() if kind == "spd" else _indefinite()
    rng = np.random.default_rng(5)
    b = rng.standard_normal((A.shape[0], 2))
    prep = (lambda M: sp.triu(M, format="csr")) if upper else (lambda M: M)
    fac = factorize(prep(A), backend, upper=upper)
    assert fac.info["analyses"] == 1 and fac.info["refactorizations"] == 0
    for seed in (1, 2, 3):
        A2 = _same_pattern(A, _sym_values(A, seed))
        assert fac.refactor(prep(A2)) is fac
        x = fac.solve(b)
        x_ref = factorize(prep(A2), backend, upper=upper).solve(b)
        np.testing.assert_allclose(x, x_ref, rtol=1e-10, atol=1e-12 * np.abs(x_ref).max())
        assert np.linalg.norm(A2 @ x - b) <= 1e-10 * np.linalg.norm(b)
    assert fac.info["analysis_reused"] is (backend == "pardiso")
    if backend == "pardiso":
        assert fac.info["refactorizations"] == 3 and fac.info["analyses"] == 1
        assert fac.info["inertia"][1] == (0 if kind == "spd" else 8)
    else:                                                  # splu takes no precomputed permutation
        assert fac.info["analyses"] == 4
    fac.close()


@needs_pardiso
def test_nonsymmetric_pardiso_reuses_its_analysis():
    """mtype 11 keeps the matching and scaling of its analysis for new values of the pattern: still exact."""
    A = _spd()
    rng = np.random.default_rng(2)
    N = _same_pattern(A, A.data * rng.uniform(0.5, 1.5, A.nnz))   # not symmetric
    b = rng.standard_normal(A.shape[0])
    fac = factorize(A, "pardiso", symmetric=False)
    fac.refactor(N)
    assert fac.info["analysis_reused"] and fac.info["analyses"] == 1 and fac.info["refactorizations"] == 1
    assert np.linalg.norm(N @ fac.solve(b) - b) <= 1e-10 * np.linalg.norm(b)


def _tridiagonal(n: int, diagonal: float) -> sp.csr_matrix:
    """``tridiag(1, diagonal, -1)`` with its diagonal stored even when zero (the same pattern either way)."""
    A = sp.diags([np.ones(n - 1), np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csr")
    A.data[A.indices == np.repeat(np.arange(n), np.diff(A.indptr))] = diagonal
    return A


@needs_pardiso
def test_nonsymmetric_pardiso_analyses_again_when_the_kept_matching_fails():
    """A kept matching that perturbs pivots of the new values is replaced by a fresh analysis.

    The matrix analysed first has a dominant diagonal (matching: the identity); the next has a zero
    diagonal (skew-symmetric, regular and well conditioned for even n, solvable only with pivots off
    the diagonal), which the kept
    matching leaves on zero pivots.
    """
    n = 200
    A, Z = _tridiagonal(n, 4.0), _tridiagonal(n, 0.0)
    b = np.random.default_rng(3).standard_normal(n)
    assert factorize(Z, "pardiso", symmetric=False).info["perturbed_pivots"] == 0   # its own analysis
    fac = factorize(A, "pardiso", symmetric=False)
    fac.refactor(Z)
    assert fac.info["stale_matchings"] == 1 and fac.info["analyses"] == 2 and not fac.info["analysis_reused"]
    assert fac.info["perturbed_pivots"] == 0
    assert np.linalg.norm(Z @ fac.solve(b) - b) <= 1e-10 * np.linalg.norm(b)


# ----------------------------------------------------------------------------
# changed pattern
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ALL)
def test_a_changed_pattern_is_detected_and_solved(backend):
    A = _spd()
    n = A.shape[0]
    b = np.random.default_rng(3).standard_normal(n)
    fac = factorize(A, backend)
    # one more coupling (same shape, same nnz count per row elsewhere)
    E = sp.csr_matrix(([0.3, 0.3], ([0, n - 1], [n - 1, 0])), shape=A.shape)
    A2 = (A + E).tocsr()
    fac.refactor(A2)
    assert not fac.info["analysis_reused"]
    assert np.linalg.norm(A2 @ fac.solve(b) - b) <= 1e-10 * np.linalg.norm(b)
    # back to the first pattern, then reuse again
    fac.refactor(A)
    fac.refactor(_same_pattern(A, 2.0 * A.data))
    assert fac.info["analysis_reused"] is (backend == "pardiso")
    np.testing.assert_allclose(fac.solve(b), factorize(A, backend).solve(b) / 2.0, rtol=1e-10)
    # another size altogether
    B = _spd(64, seed=4)
    fac.refactor(B)
    assert fac.n == 64 and fac.shape == (64, 64) and not fac.info["analysis_reused"]
    c = np.ones(64)
    assert np.linalg.norm(B @ fac.solve(c) - c) <= 1e-10 * 8.0
    fac.close()


@needs_pardiso
def test_indices_changed_in_place_are_detected():
    """The pattern is compared by value: arrays modified in place do not fool the reuse."""
    A = sp.csr_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 4.0, 0.0], [0.0, 0.0, 4.0]]))
    fac = factorize(A, "pardiso")
    A2 = sp.csr_matrix(np.array([[4.0, 0.0, 1.0], [0.0, 4.0, 0.0], [1.0, 0.0, 4.0]]))
    A.indptr[:] = A2.indptr                        # same nnz, other rows and columns
    A.indices[:] = A2.indices
    A.data[:] = A2.data
    fac.refactor(A)
    assert not fac.info["analysis_reused"]
    np.testing.assert_allclose(A2 @ fac.solve(np.ones(3)), np.ones(3), rtol=1e-12)


# ----------------------------------------------------------------------------
# singular matrices after a refactorisation
# ----------------------------------------------------------------------------
@pytest.mark.parametrize("backend", ALL)
def test_singular_matrix_after_refactor_raises(backend):
    fac = factorize(_elastic_with_springs(1.0), backend)
    fac.refactor(_elastic_with_springs(0.5))               # regular, same pattern
    with pytest.raises(SolverError, match="singular"):
        fac.refactor(_elastic_with_springs(0.0))           # a floating body: rigid-body modes
    with pytest.raises(SolverError, match="closed"):       # a failed refactorisation closes it
        fac.solve(np.ones(fac.n))
    # and it can be used again (full analysis)
    A = _elastic_with_springs(2.0)
    fac.refactor(A)
    assert not fac.info["analysis_reused"]
    b = np.ones(fac.n)
    assert np.linalg.norm(A @ fac.solve(b) - b) <= 1e-9 * np.linalg.norm(b)
    fac.close()


@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("check", [True, "auto"])
def test_exactly_singular_and_non_finite_after_refactor(backend, check):
    A = sp.csr_matrix(np.array([[2.0, 1.0, 0.0], [1.0, 2.0, 0.0], [0.0, 0.0, 1.0]]))
    fac = factorize(A, backend, check=check)
    with pytest.raises(SolverError, match="singular"):
        fac.refactor(_same_pattern(A, [1.0, 1.0, 1.0, 1.0, 1.0]))
    fac.refactor(A)
    with pytest.raises(SolverError, match="non-finite"):
        fac.refactor(_same_pattern(A, [1.0, np.nan, np.nan, 1.0, 1.0]))
    with pytest.raises(SolverError, match="closed"):
        fac.solve(np.ones(3))


@pytest.mark.parametrize("backend", ALL)
def test_probe_policy_on_refactorisations(backend):
    """check=True: the first factorisation of a pattern is probed; PARDISO refactorisations only when
    pivots were perturbed (SuperLU, without such diagnostics, always); probe=True/False overrides."""
    A = _spd()
    fac = factorize(A, backend)
    assert fac.info["probed"] and "probe_residual" in fac.info
    fac.refactor(_same_pattern(A, 3.0 * A.data))
    assert fac.info["probed"] is (backend == "superlu")
    fac.refactor(_same_pattern(A, 2.0 * A.data), probe=True)
    assert fac.info["probed"]
    fac.refactor(_same_pattern(A, 2.0 * A.data), probe=False)
    assert not fac.info["probed"]
    none = factorize(A, backend, check=False)
    none.refactor(_same_pattern(A, 2.0 * A.data))
    assert not none.info["probed"]


@needs_pardiso
def test_pardiso_memory_released_exactly_once(monkeypatch):
    phases: list[int] = []
    real = PardisoFactorization._call

    def spy(self, phase, b, x, nrhs):
        phases.append(phase)
        return real(self, phase, b, x, nrhs)

    monkeypatch.setattr(PardisoFactorization, "_call", spy)
    A = _spd()
    fac = factorize(A, "pardiso", check=False)
    for s in (2.0, 3.0, 4.0):
        fac.refactor(_same_pattern(A, s * A.data))
    assert phases == [12, 22, 22, 22]
    fac.refactor(_spd(64))                                 # new pattern: old handle released once
    assert phases[4:] == [-1, 12]
    fac.close()
    fac.close()
    del fac
    assert phases.count(-1) == 2
    # a failed refactorisation releases once too, and close() afterwards does nothing
    phases.clear()
    B = sp.csr_matrix(np.array([[2.0, 1.0], [1.0, 2.0]]))
    g = factorize(B, "pardiso")
    with pytest.raises(SolverError):
        g.refactor(_same_pattern(B, [1.0, 1.0, 1.0, 1.0]))
    g.close()
    del g
    assert phases.count(-1) == 1


# ----------------------------------------------------------------------------
# Newton solver: same results with and without reuse
# ----------------------------------------------------------------------------
class PeelingChain(_Chain):
    """The chain of test_nonlinear_solver.py with a tangent assembled in one fixed pattern."""

    def residual_and_tangent(self, u, state, tangent=True):
        t, _, D, new = self.law.evaluate(u[1:], np.zeros(self.N), state)
        r = self.L @ u
        r[1:] += t
        if not tangent:
            return r, None, new
        data = self.L.data.copy()
        diag = self.L.indptr[:-1] + np.r_[0, np.ones(self.N, dtype=int)]   # diagonal positions
        data[diag[1:]] += D[0, 0]
        K = sp.csr_matrix((data, self.L.indices, self.L.indptr), shape=self.L.shape)
        return r, K, new


class SeriesSpring:
    """DOF 0 prescribed, DOF 1 joined to it by ``k_e`` and to the ground by a softening spring."""

    ndofs = 2

    def __init__(self, law, k_e):
        self.law, self.k_e = law, k_e

    def initial_state(self):
        return self.law.initial_state(())

    def residual_and_tangent(self, u, state, tangent=True):
        t, _, D, new = self.law.evaluate(np.array(u[1]), np.array(0.0), state)
        ke = self.k_e
        r = np.array([ke * (u[0] - u[1]), ke * (u[1] - u[0]) + float(t)])
        K = sp.csr_matrix(np.array([[ke, -ke], [-ke, ke + float(D[0, 0])]])) if tangent else None
        return r, K, new




@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("line_search", ["energy", "none"])
def test_newton_results_unchanged_by_reuse(backend, line_search):
    law = Bilinear(Gc=1.0, sigma_max=1.0, delta_0=0.02)
    runs = {}
    for reuse in (False, True):
        m = PeelingChain(law, 40, 1.0)
        s = NewtonSolver(m, [0], [6.0], backend=backend, line_search=line_search, initial_increment=0.05,
                         max_increment=0.05, reuse_analysis=reuse, max_iter=40)
        lams, us = [], []
        out = s.run(np.zeros(m.ndofs), m.initial_state(), 1.0,
                    on_converged=lambda st: (lams.append(st.lam1), us.append(st.u.copy())))
        assert out.lam == pytest.approx(1.0)
        assert s._fac is None                               # released at the end of the run
        runs[reuse] = (np.array(lams), np.array(us), dict(s.stats), [st.iterations for st in out.steps])
    (l0, u0, st0, it0), (l1, u1, st1, it1) = runs[False], runs[True]
    np.testing.assert_array_equal(l0, l1)
    assert it0 == it1
    scale = np.abs(u0).max()
    np.testing.assert_allclose(u1, u0, rtol=0, atol=1e-11 * scale)
    assert st0["factorizations"] == st1["factorizations"] > len(l0)     # several iterations per increment
    assert st0["refactorizations"] == 0 and st0["analyses"] == st0["factorizations"]
    if backend == "pardiso":
        assert st1["analyses"] == 1 and st1["refactorizations"] == st1["factorizations"] - 1
    else:
        assert st1["analyses"] == st1["factorizations"]


@pytest.mark.parametrize("backend", ALL)
def test_newton_with_reuse_matches_the_closed_form(backend):
    law = Bilinear(Gc=1.0, sigma_max=2.0, delta_0=0.05)
    ke, U_end = 10.0, 1.3
    m = SeriesSpring(law, ke)
    s = NewtonSolver(m, [0], [U_end], backend=backend, initial_increment=0.02, max_increment=0.02,
                     rtol=1e-10)
    assert s.options.reuse_analysis
    F, U = [0.0], [0.0]
    s.run(np.zeros(2), m.initial_state(), 1.0,
          on_converged=lambda st: (F.append(float(st.reactions[0])), U.append(st.lam1 * U_end)))
    np.testing.assert_allclose(F, series_force(law, ke, U), rtol=1e-9, atol=1e-9)
    if backend == "pardiso":
        assert s.stats["analyses"] == 1


class Grounded:
    """Three DOFs in a chain, DOF 0 prescribed; the spring 0-1 is cut for ``u[0] > 0.5``, which leaves the
    free DOFs floating: the tangent becomes singular on the same pattern (the zero is stored)."""

    ndofs = 3

    def residual_and_tangent(self, u, state, tangent=True):
        s = 1.0 if u[0] <= 0.5 else 0.0
        b = 2.0
        K = np.array([[1.0 + s, -s, 0.0], [-s, s + b, -b], [0.0, -b, b]])
        indptr = np.array([0, 3, 6, 9])
        indices = np.tile(np.arange(3), 3)
        return K @ u, sp.csr_matrix((K.ravel(), indices, indptr), shape=(3, 3)), state


@pytest.mark.parametrize("backend", ALL)
def test_newton_reports_a_singular_tangent_after_refactorisations(backend):
    m = Grounded()
    s = NewtonSolver(m, [0], [1.0], backend=backend)
    ok = s.solve(np.zeros(3), None, 0.0, 0.4)
    assert ok.converged
    ok = s.solve(ok.u, None, 0.4, 0.5)                      # reuses the kept factorisation
    assert ok.converged
    if backend == "pardiso":
        assert s.stats["refactorizations"] >= 1
    bad = s.solve(ok.u, None, 0.5, 0.9)
    assert not bad.converged and bad.reason == "singular-matrix"
    assert s._fac is None                                   # nothing kept after a failure
    again = s.solve(ok.u, None, 0.5, 0.45)                  # back on the regular branch
    assert again.converged
    np.testing.assert_allclose(again.u, [0.45, 0.45, 0.45])
    s.close()
    assert s._fac is None


class Alternating(PeelingChain):
    """The chain, with a stored zero coupling the free DOFs 1 and N in every other tangent: the
    pattern changes from one factorisation to the next, the matrix does not."""

    calls = 0

    def residual_and_tangent(self, u, state, tangent=True):
        r, K, new = super().residual_and_tangent(u, state, tangent)
        if K is not None:
            Alternating.calls += 1
            if Alternating.calls % 2:
                Z = sp.csr_matrix(([1.0, 1.0], ([1, self.N], [self.N, 1])), shape=K.shape)
                K = (K + Z).tocsr()
                K.data[(K.indices == self.N) & (np.repeat(np.arange(K.shape[0]), np.diff(K.indptr)) == 1)] = 0.0
                K.data[(K.indices == 1) & (np.repeat(np.arange(K.shape[0]), np.diff(K.indptr)) == self.N)] = 0.0
        return r, K, new


@pytest.mark.parametrize("backend", ALL)
def test_a_changing_pattern_is_absorbed_by_the_pattern_union(backend):
    """The tangent's pattern alternates; embedded in the union of the patterns seen (KeptFactorization's
    PatternUnion) it keeps one pattern: PARDISO analyses once, the solution is the fresh one's."""
    law = Bilinear(Gc=1.0, sigma_max=1.0, delta_0=0.02)
    out = {}
    for reuse, cls in ((False, PeelingChain), (True, Alternating)):
        m = cls(law, 20, 1.0)
        s = NewtonSolver(m, [0], [3.0], backend=backend, line_search="none", max_iter=40, reuse_analysis=reuse)
        st = s.solve(np.zeros(m.ndofs), m.initial_state(), 0.0, 1.0)
        assert st.converged
        out[reuse] = (st.u, dict(s.stats))
    np.testing.assert_allclose(out[True][0], out[False][0], rtol=0, atol=1e-12 * np.abs(out[False][0]).max())
    stats = out[True][1]
    assert stats["factorizations"] >= 3
    if backend == "pardiso":
        assert stats["analyses"] == 1 and stats["refactorizations"] == stats["factorizations"] - 1
    else:                                                  # splu takes no precomputed permutation
        assert stats["analyses"] == stats["factorizations"]
