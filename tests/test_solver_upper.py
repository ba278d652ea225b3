"""factorize(..., upper=True) and check="auto" (crackkit.linalg)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import skfem

from crackkit.fem.elasticity import ElasticityAssembler
from crackkit.errors import ParameterError, SolverError
from crackkit.materials import LinearElastic
from crackkit.linalg import available_backends, factorize

P2V = skfem.ElementVector(skfem.ElementTriP2())
ALL = ["superlu"] + (["pardiso"] if "pardiso" in available_backends() else [])


def test_factorize_upper_matches_full():
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 2, 9), np.linspace(0, 1, 5))
    basis = skfem.Basis(mesh, P2V, intorder=2)
    a = ElasticityAssembler(basis, LinearElastic())
    fixed = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    free = np.setdiff1d(np.arange(basis.N), fixed)
    K = a.stiffness()[free][:, free].tocsr()
    U = sp.triu(K, format="csr")
    b = np.random.default_rng(1).standard_normal(K.shape[0])
    for backend in ALL:
        for check in (True, "auto", False):
            x = factorize(U, backend, upper=True, check=check).solve(b)
            assert np.linalg.norm(K @ x - b) <= 1e-10 * np.linalg.norm(b)
    with pytest.raises(ParameterError, match="upper"):
        factorize(K, upper=True)                      # entries below the diagonal
    with pytest.raises(ParameterError, match="check"):
        factorize(K, check="sometimes")


@pytest.mark.parametrize("backend", ALL)
@pytest.mark.parametrize("upper", [False, True])
def test_check_auto_still_catches_a_floating_body(backend, upper):
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 2, 9), np.linspace(0, 1, 5))
    basis = skfem.Basis(mesh, P2V, intorder=2)
    K = ElasticityAssembler(basis, LinearElastic()).stiffness()
    fixed = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all("u^1")   # y translation free
    free = np.setdiff1d(np.arange(basis.N), fixed)
    A = K[free][:, free].tocsr()
    with pytest.raises(SolverError, match="singular"):
        factorize(sp.triu(A, format="csr") if upper else A, backend, upper=upper, check="auto")
    f = factorize(A + sp.eye(A.shape[0]) * 1e-3, backend, upper=False, check="auto")
    if backend == "pardiso":
        assert f.info["perturbed_pivots"] == 0 and "probe_residual" not in f.info
