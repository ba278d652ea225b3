"""The linear path of ``crackkit sif`` (crackkit.lefm): lazy basis, upper-triangle
assembly, in-place Dirichlet elimination, floating bodies still rejected."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import skfem

from crackkit.errors import SolverError
from crackkit.fem.basis import LazyCellBasis, displacement_basis
from crackkit.fem.conditions import dirichlet, load_vector
from crackkit.fem.elasticity import ElasticityAssembler, stiffness
from crackkit.fem.solve import solve_linear
from crackkit.fracture.lefm import solve_problem
from crackkit.materials import LinearElastic
from crackkit.problems import SENT
from crackkit.problems.base import Displacement
from crackkit.linalg import available_backends

P2V = skfem.ElementVector(skfem.ElementTriP2())
ALL = ["superlu"] + (["pardiso"] if "pardiso" in available_backends() else [])


def test_displacement_basis_is_lazy_and_primed():
    mesh = skfem.MeshTri.init_symmetric().refined(2)
    b = displacement_basis(mesh)
    assert isinstance(b, LazyCellBasis) and hasattr(mesh, "_facets")
    assert np.array_equal(b.element_dofs, skfem.Basis(mesh, P2V, intorder=2).element_dofs)


@pytest.mark.parametrize("backend", ALL)
def test_solve_linear_eliminates_in_place(backend):
    """Prescribed non-zero values, duplicates, and the condensed reference."""
    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 2, 9), np.linspace(0, 1, 5))
    basis = skfem.Basis(mesh, P2V, intorder=2)
    K = ElasticityAssembler(basis, LinearElastic(E=7.0, nu=0.3)).stiffness()
    left = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    right_x = basis.get_dofs(lambda x: np.isclose(x[0], 2.0)).all("u^1")
    fixed = np.concatenate([left, right_x, left[:3]])
    vals = np.concatenate([np.zeros(left.size), np.full(right_x.size, 0.01), np.zeros(3)])
    f = np.random.default_rng(2).standard_normal(basis.N) * 1e-3
    u, solver = solve_linear(K, f, fixed, vals, backend)
    name = solver.backend
    assert name == backend
    fx = np.unique(fixed)
    free = np.setdiff1d(np.arange(basis.N), fx)
    ref = np.zeros(basis.N)
    ref[right_x] = 0.01
    ref[free] = np.linalg.solve(K[free][:, free].toarray(), f[free] - K[free][:, fx] @ ref[fx])
    assert np.allclose(u, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert np.array_equal(u[right_x], np.full(right_x.size, 0.01))
    # K is not modified
    assert abs(K - ElasticityAssembler(basis, LinearElastic(E=7.0, nu=0.3)).stiffness()).max() == 0


class _FloatingSENT(SENT):
    """SENT held at the anchor only: it can rotate about it."""

    def boundary_conditions(self):
        return [bc for bc in super().boundary_conditions() if not (isinstance(bc, Displacement)
                                                                 and bc.where == "corner")]


@pytest.mark.parametrize("backend", ALL)
def test_solve_problem_floating_body_raises(backend):
    with pytest.raises(SolverError, match="singular"):
        solve_problem(_FloatingSENT(h=0.2, h_tip=0.02), backend=backend)


def test_solve_problem_matches_the_condensed_solve():
    p = SENT(h=0.1, h_tip=0.01)
    sol = solve_problem(p)
    K = stiffness(sol.basis, sol.material)
    f = load_vector(sol.basis, sol.cmesh, p.boundary_conditions())
    fixed, vals = dirichlet(sol.basis, sol.cmesh, p.boundary_conditions())
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    ref = np.zeros(K.shape[0])
    ref[fixed] = vals
    lu = sp.linalg.splu(K[free][:, free].tocsc())
    ref[free] = lu.solve(f[free] - K[free][:, fixed] @ vals)
    assert np.allclose(sol.u, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    assert abs(sol.sifs[0].K_I / p.reference_K()[0] - 1) < 0.02
