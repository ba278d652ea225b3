"""Discretisation and vectorised assembly of (finite-strain) elasticity on scikit-fem.

The displacement lives in a scalar Lagrange space (P2 by default, P1 for
comparisons) with the vector dofs interleaved as scikit-fem's
``ElementVector`` numbers them (dof ``2 s + i`` is component ``i`` of scalar
dof ``s``), so a displacement vector of this module can be used with
``Basis(mesh, ElementVector(ElementTriP2()))`` directly. In the mixed
formulation a continuous P1 pressure (Taylor-Hood P2-P1) follows the
displacement dofs.

Kinematics and formulations
---------------------------
*small strain* (``large_deformation=False``): ``eps = sym grad u``, stress
``sigma(eps)`` and tangent ``C`` of a small-strain material (a finite-strain
material is replaced by ``material.linearized()``).

*finite strain* (``large_deformation=True``), total Lagrangian:
``F = I + Grad u`` on the reference mesh, first Piola-Kirchhoff stress
``P(F)`` and tangent ``A = dP/dF``; ``F33 = 1`` (plane strain).

*mixed u-p* (perturbed Lagrangian): with ``K`` the material's bulk modulus
and ``g`` the volume strain (``tr eps``; ``J - 1`` or the material's own
``volume_strain(J)``, e.g. ``ln J`` for Bonet-Wood) the stored energy is
replaced by

``Pi_int(u, p) = int [ W(X) - K/2 g^2 + p g - p^2 / (2 K) ] dV``.

Stationarity in ``p`` gives ``p = K g`` and gives back ``W`` exactly, so the
mixed problem is the same continuum problem for *any* material; discretely
the P1 pressure relaxes the incompressibility constraint, so the
displacement does not lock as ``nu -> 1/2``. For
``neo-hookean-incompressible`` (``W = W_iso + K/2 (J-1)^2``) the bracket is
``W_iso + p (J - 1) - p^2/(2K)``, the classical u-p form. ``p`` is the mean
stress (positive in tension).

Everything is evaluated for all elements and quadrature points at once;
there is no loop over elements. The basis gradients are the reference
gradients ``dphi`` (the same on every element) mapped by ``invDF``: tensors
are pulled back to the reference triangle per quadrature point (``invDF A
invDF^T dx``), after which the element vectors and matrices are single matrix
products with constant reference-gradient tables. The sparsity pattern and
the constant pressure block are computed once and every re-assembly is a
single ``bincount``.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable

import numpy as np
import scipy.sparse as sp
import skfem
from skfem import Basis, ElementTriP1, ElementTriP2, FacetBasis, LinearForm, asm

from ..errors import ParameterError, SolverError
from ..materials.base import D2J, add_scaled, outer2, check_material, cofactor2, det2, volumetric_modulus
from ..materials.linear_elastic import LinearElastic
from ..validate import boolean, choice, integer
from ..registry import installed_components as components
from ..materials.hyperelastic import SaintVenantKirchhoff

__all__ = ["ContinuumModel", "MIXED_NU_THRESHOLD", "resolve_material"]

#: ``formulation="auto"`` picks the mixed u-p formulation above this Poisson ratio.
MIXED_NU_THRESHOLD = 0.45

_ELEMENTS = {"P1": ElementTriP1, "P2": ElementTriP2}


def resolve_material(material: Any, large_deformation: bool) -> tuple[Any, str]:
    """The material the solver evaluates, and a note on any substitution.

    Parameters
    ----------
    material : object or str
        A material instance or a registered material name (created with its
        defaults, which most materials do not have: prefer instances).
    large_deformation : bool
        Finite-strain kinematics requested.

    Returns
    -------
    (material, note)
        With ``large_deformation=False`` a finite-strain material is replaced
        by its :meth:`linearized` small-strain law. With
        ``large_deformation=True`` a plane-strain :class:`LinearElastic` is
        promoted to Saint Venant-Kirchhoff with the same ``E``, ``nu`` (the
        finite-strain law with the same linearisation); other small-strain
        materials are refused.
    """
    if isinstance(material, str):
        material = components().materials.create(material)
    check_material(material)
    if large_deformation:
        if material.kinematics == "finite":
            return material, ""
        if isinstance(material, LinearElastic) and material.plane == "strain":
            return (SaintVenantKirchhoff(E=material.E, nu=material.nu),
                    "linear-elastic promoted to saint-venant-kirchhoff for large deformation")
        raise ParameterError("large_deformation", True,
                             f"false for the small-strain material {material.name!r} "
                             "(large deformation needs a finite-strain material, in plane strain)")
    if material.kinematics == "finite":
        return material.linearized(), f"{material.name} linearized to linear-elastic (small strain)"
    return material, ""


def _poisson_ratio(material: Any) -> float | None:
    nu = getattr(material, "nu", None)
    if nu is None:
        nu = getattr(material.linearized(), "nu", None)
    return None if nu is None else float(nu)


class ContinuumModel:
    """A 2D elastic body on a triangle mesh: unknowns, loads, assembly.

    Parameters
    ----------
    mesh : skfem.MeshTri
        Reference configuration.
    material : object or str
        A material (see :mod:`crackkit.materials.base`) or a registered name.
    element : {"P2", "P1"}
        Lagrange degree of the displacement.
    formulation : {"auto", "displacement", "mixed"}
        ``"auto"`` is mixed when the material's (small-strain) Poisson ratio
        exceeds :data:`MIXED_NU_THRESHOLD` = 0.45, the displacement is P2 and
        the material is not plane stress; otherwise displacement-based.
        ``"mixed"`` is Taylor-Hood P2-P1 and needs ``element="P2"``.
    large_deformation : bool
        Total-Lagrangian finite strain (True) or linear kinematics (False).
    intorder : int, optional
        Quadrature order; default 2 (exact for small-strain P2/P1 with
        constant moduli) or 4 for finite strain.

    Attributes
    ----------
    formulation : str
        The formulation chosen (``"displacement"`` or ``"mixed"``).
    n_u, n_p, ndofs : int
        Displacement, pressure and total number of unknowns.
    notes : list of str
        Substitutions and choices made (reported in results).
    """

    def __init__(self, mesh: skfem.MeshTri, material: Any, *, element: str = "P2",
                 formulation: str = "auto", large_deformation: bool = False,
                 intorder: int | None = None):
        self.mesh = mesh
        self.element = choice("element", element, tuple(_ELEMENTS))
        formulation = choice("formulation", formulation, ("auto", "displacement", "mixed"))
        self.large_deformation = boolean("large_deformation", large_deformation)
        self.source_material = material
        self.material, note = resolve_material(material, self.large_deformation)
        self.notes: list[str] = [note] if note else []
        self.finite = self.material.kinematics == "finite"
        plane = getattr(self.material, "plane", "strain")

        if formulation == "auto":
            nu = _poisson_ratio(self.material)
            mixed = (nu is not None and nu > MIXED_NU_THRESHOLD and plane == "strain"
                     and self.element == "P2")
            formulation = "mixed" if mixed else "displacement"
            self.notes.append(f"formulation auto -> {formulation} (nu={nu}, threshold "
                              f"{MIXED_NU_THRESHOLD}, element {self.element})")
        if formulation == "mixed" and self.element != "P2":
            raise ParameterError("element", element, "'P2' for the mixed formulation (Taylor-Hood P2-P1)")
        self.formulation = formulation
        self.mixed = formulation == "mixed"
        self.K = volumetric_modulus(self.material) if self.mixed else None

        if intorder is None:
            intorder = 4 if self.finite else 2
        self.intorder = integer("intorder", intorder, ge=1)
        self.basis = Basis(mesh, _ELEMENTS[self.element](), intorder=self.intorder)
        b = self.basis
        nb = b.Nbfun
        #: scalar basis-function gradients, (nb, 2, nel, nqp)
        self.G = np.stack([b.basis[a][0].grad for a in range(nb)])
        self.dx = b.dx
        self.nel, self.nqp = self.dx.shape
        # G[a, j] = sum_m dphi[a, m] invDF[m, j]: reference gradients (nb, 2, nqp)
        dphi = np.stack([b.elem.lbasis(b.X, a)[1] for a in range(nb)])
        self._invDF = np.ascontiguousarray(np.broadcast_to(b.mapping.invDF(b.X), (2, 2) + self.dx.shape))
        if not np.allclose(np.einsum("mjeq,amq->ajeq", self._invDF, dphi), self.G,
                           rtol=1e-12, atol=1e-12 * np.abs(self.G).max()):
            raise SolverError("the basis gradients are not the reference gradients mapped by invDF")
        self._Mdx = self._invDF * self.dx
        nq = self.nqp
        self._dphi = dphi
        self._Gr = dphi.transpose(2, 1, 0).reshape(2 * nq, nb)  # ((q, m), a)
        self._GG = np.einsum("amq,bnq->qmnab", dphi, dphi).reshape(4 * nq, nb * nb)  # ((q, m, n), (a, b))
        self.n_scalar = b.N
        self.n_u = int(2 * b.N)
        sdofs = b.element_dofs  # (nb, nel)
        udofs = (2 * sdofs[:, None, :] + np.arange(2)[None, :, None]).reshape(2 * nb, -1)
        if self.mixed:
            self.basis_p = Basis(mesh, ElementTriP1(), quadrature=b.quadrature)
            self.psi = np.stack([np.asarray(self.basis_p.basis[c][0]) for c in range(self.basis_p.Nbfun)])
            self._psih = np.stack([self.basis_p.elem.lbasis(b.X, c)[0] for c in range(self.psi.shape[0])])
            if not np.array_equal(np.broadcast_to(self._psih[:, None, :], self.psi.shape), self.psi):
                raise SolverError("the pressure basis is not the same on every element")
            self._GP = np.einsum("amq,cq->qmac", dphi, self._psih).reshape(2 * nq, -1)  # ((q, m), (a, c))
            self.n_p = int(self.basis_p.N)
            ldofs = np.concatenate([udofs, self.n_u + self.basis_p.element_dofs], axis=0)
        else:
            self.basis_p = None
            self.psi = None
            self.n_p = 0
            ldofs = udofs
        self.ndofs = int(self.n_u + self.n_p)
        self._ldofs = ldofs
        self._nb = nb
        self._build_pattern()

        self._dirichlet: list[tuple[np.ndarray, np.ndarray]] = []
        self.f_ext = np.zeros(self.ndofs)

    # -- sparsity pattern ------------------------------------------------------------
    def _build_pattern(self) -> None:
        ld = self._ldofs
        n = ld.shape[0]
        rows = np.broadcast_to(ld[:, None, :], (n, n, self.nel)).ravel()
        cols = np.broadcast_to(ld[None, :, :], (n, n, self.nel)).ravel()
        key = rows.astype(np.int64) * self.ndofs + cols
        uniq, inv = np.unique(key, return_inverse=True)
        r = uniq // self.ndofs
        self._indices = (uniq % self.ndofs).astype(np.int32)
        self._indptr = np.concatenate([[0], np.cumsum(np.bincount(r, minlength=self.ndofs))]).astype(np.int32)
        self._nnz = uniq.size
        # positions of the entries in the order assemble computes them: Kuu as
        # (i, k, e, a, b), Kup and its transpose as (i, e, a, c), then Kpp as (c, d, e)
        nb, nu = self._nb, 2 * self._nb
        inv = inv.reshape(n, n, self.nel)
        parts = [inv[:nu, :nu].reshape(nb, 2, nb, 2, self.nel).transpose(1, 3, 4, 0, 2).ravel()]
        self._Kpp = np.zeros(0)
        if self.mixed:
            npb = n - nu
            parts += [inv[:nu, nu:].reshape(nb, 2, npb, self.nel).transpose(1, 3, 0, 2).ravel(),
                      inv[nu:, :nu].reshape(npb, nb, 2, self.nel).transpose(2, 3, 1, 0).ravel(),
                      inv[nu:, nu:].ravel()]
            # the pressure block depends on the mesh only
            self._Kpp = (-np.einsum("ceq,deq,eq->cde", self.psi, self.psi, self.dx) / self.K).ravel()
        self._inv = np.concatenate(parts)

    def _matrix(self, w: np.ndarray) -> sp.csr_matrix:
        data = np.bincount(self._inv, weights=w, minlength=self._nnz)
        return sp.csr_matrix((data, self._indices.copy(), self._indptr.copy()),
                             shape=(self.ndofs, self.ndofs))

    def _vector(self, re: np.ndarray) -> np.ndarray:
        return np.bincount(self._ldofs.ravel(), weights=re.ravel(), minlength=self.ndofs)

    # -- dofs, loads, constraints ---------------------------------------------------------
    @property
    def doflocs(self) -> np.ndarray:
        """Coordinates of the scalar displacement dofs, (2, n_scalar)."""
        return self.basis.doflocs

    def dofs_where(self, where: Callable[[np.ndarray], np.ndarray],
                   components: Iterable[int] = (0, 1)) -> np.ndarray:
        """Displacement dofs at the dof locations ``x`` with ``where(x)`` true.

        Parameters
        ----------
        where : callable
            Takes coordinates shaped (2, n) and returns a boolean array (n,).
        components : iterable of int
            0 for ``u_x``, 1 for ``u_y``.
        """
        s = np.nonzero(np.asarray(where(self.doflocs), dtype=bool))[0]
        comps = [int(choice("component", c, (0, 1))) for c in components]
        return np.sort(np.concatenate([2 * s + c for c in comps])) if comps else np.zeros(0, int)

    def fix(self, dofs: Any, values: Any = 0.0) -> None:
        """Prescribe displacement dofs; ``values`` are reached at load factor 1."""
        dofs = np.asarray(dofs, dtype=np.int64).ravel()
        if dofs.size and (dofs.min() < 0 or dofs.max() >= self.n_u):
            raise ParameterError("dofs", "out of range", f"displacement dofs in [0, {self.n_u})")
        vals = np.broadcast_to(np.asarray(values, dtype=float), dofs.shape).copy()
        self._dirichlet.append((dofs, vals))

    def add_traction(self, facets: Any, traction: Any) -> np.ndarray:
        """Add a dead-load traction on boundary facets of the reference mesh.

        Parameters
        ----------
        facets : array of int or callable
            Facet indices, or a predicate on facet midpoints (2, n) passed to
            ``mesh.facets_satisfying(..., boundaries_only=True)``.
        traction : (2,) sequence or callable
            Force per unit reference length (and unit thickness), constant or
            ``traction(x) -> (2, ...)`` on facet quadrature points ``x``.

        Returns
        -------
        numpy.ndarray
            The load vector added (reached at load factor 1).
        """
        if callable(facets):
            facets = self.mesh.facets_satisfying(facets, boundaries_only=True)
        facets = np.asarray(facets, dtype=np.int64)
        if facets.size == 0:
            raise ParameterError("facets", "[]", "at least one boundary facet")
        fb = FacetBasis(self.mesh, _ELEMENTS[self.element](), facets=facets,
                        intorder=max(self.intorder, 4))
        f = np.zeros(self.ndofs)
        for i in range(2):
            def form(v, w, i=i):
                t = traction(w.x) if callable(traction) else np.asarray(traction, float)[:, None, None]
                return np.broadcast_to(t[i], w.x[0].shape) * v

            f[i:self.n_u:2] += asm(LinearForm(form), fb)
        self.f_ext += f
        return f

    def prescribed(self) -> tuple[np.ndarray, np.ndarray]:
        """All prescribed dofs and their values at load factor 1 (last one wins)."""
        if not self._dirichlet:
            return np.zeros(0, np.int64), np.zeros(0)
        dofs = np.concatenate([d for d, _ in self._dirichlet])
        vals = np.concatenate([v for _, v in self._dirichlet])
        last = {int(d): k for k, d in enumerate(dofs)}
        idx = np.fromiter(last.values(), dtype=np.int64)
        order = np.argsort(dofs[idx])
        return dofs[idx][order], vals[idx][order]

    # -- kinematics at quadrature points ----------------------------------------------------
    def grad_u(self, x: np.ndarray) -> np.ndarray:
        """Displacement gradient at the quadrature points, (2, 2, nel, nqp)."""
        nb, ne, nq = self._nb, self.nel, self.nqp
        ue = x[self._ldofs[: 2 * nb]].reshape(nb, 2 * ne)
        Hr = (ue.T @ self._dphi.reshape(nb, 2 * nq)).reshape(2, 1, ne, 2, nq)  # reference gradient
        M = self._invDF
        H = Hr[:, :, :, 0] * M[0]
        H += Hr[:, :, :, 1] * M[1]
        return H

    def pressure(self, x: np.ndarray) -> np.ndarray | None:
        """Pressure at the quadrature points (mixed), (nel, nqp)."""
        if not self.mixed:
            return None
        pe = x[self._ldofs[2 * self._nb:]]
        return pe.T @ self._psih

    def _kin(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        H = self.grad_u(x)
        if self.finite:
            X = H.copy()
            X[0, 0] += 1.0
            X[1, 1] += 1.0
            J = det2(X)
            if not np.all(J > 0.0):
                raise SolverError(f"inverted element: det F = {J.min():.3g} <= 0 at a quadrature point")
        else:
            X = 0.5 * (H + np.swapaxes(H, 0, 1))
        return H, X

    def _kinematics(self, x: np.ndarray):
        return self._kin(x)[1]

    def _volumetric(self, X: np.ndarray):
        """Volume strain ``g``, ``B = dg/dX`` (2,2,...) and ``d2g/dXdX`` (or None).

        Small strain: ``g = tr eps``. Finite strain: ``g = g(J)`` from the
        material's ``volume_strain(J) -> (g, g', g'')`` if it has one (the
        function whose ``K/2 g^2`` is its volumetric energy, e.g. ``ln J`` for
        Bonet-Wood neo-Hookean), else ``J - 1``.
        """
        if self.finite:
            J = det2(X)
            cof = cofactor2(X)
            vs = getattr(self.material, "volume_strain", None)
            if vs is None:
                return J - 1.0, cof, D2J[..., None, None]
            g0, g1, g2 = (np.broadcast_to(np.asarray(v, float), J.shape) for v in vs(J))
            D2 = add_scaled(g2 * outer2(cof, cof), g1, D2J[..., None, None])
            return g0, g1 * cof, D2
        I = np.eye(2)[:, :, None, None]
        return X[0, 0] + X[1, 1], np.broadcast_to(I, X.shape), None

    def _stress_tangent(self, x: np.ndarray, tangent: bool = True):
        H, X = self._kin(x)
        S = np.asarray(self.material.stress(X), dtype=float)
        A = None
        if tangent:
            A = np.asarray(self.material.tangent(X), dtype=float)
            A = np.broadcast_to(A.reshape(A.shape + (1,) * (6 - A.ndim)), (2, 2, 2, 2, self.nel, self.nqp))
        extra = {"H": H}
        if self.mixed:
            K = self.K
            g, B, D2 = self._volumetric(X)
            p = self.pressure(x)
            S = S + (p - K * g) * B
            if tangent:
                T = outer2(B, B)
                T *= K
                A = np.subtract(A, T, out=T)
                if D2 is not None:
                    add_scaled(A, p - K * g, D2)
            extra.update(g=g, B=B, p=p)
        return X, S, A, extra

    # -- assembly ---------------------------------------------------------------------------------
    def _pull2(self, T: np.ndarray) -> np.ndarray:
        """``sum_j invDF[m, j] T[i, j] dx`` laid out (2 nel, 2 nqp) as ((i, e), (q, m))."""
        out = np.empty((2, self.nel, self.nqp, 2))
        V = out.transpose(0, 3, 1, 2)
        Mdx = self._Mdx
        np.multiply(T[:, None, 0], Mdx[None, :, 0], out=V)
        V += T[:, None, 1] * Mdx[None, :, 1]
        return out.reshape(2 * self.nel, 2 * self.nqp)

    def _pull4(self, A: np.ndarray) -> np.ndarray:
        """``invDF A invDF^T dx`` laid out (4 nel, 4 nqp) as ((i, k, e), (q, m, n))."""
        out = np.empty((2, 2, self.nel, self.nqp, 2, 2))
        V = out.transpose(0, 4, 1, 5, 2, 3)  # (i, m, k, n, e, q)
        M, Mdx = self._invDF, self._Mdx
        for i in range(2):
            for k in range(2):
                a = A[i, :, k]  # (j, l, e, q)
                U = a[:, None, 0] * Mdx[None, :, 0]  # (j, n, e, q)
                U += a[:, None, 1] * Mdx[None, :, 1]
                W = V[i, :, k]
                np.multiply(M[:, 0, None], U[None, 0], out=W)
                W += M[:, 1, None] * U[None, 1]
        return out.reshape(4 * self.nel, 4 * self.nqp)

    def residual(self, x: np.ndarray) -> np.ndarray:
        """Internal force minus nothing: ``dPi_int/dx`` (no external load)."""
        return self.assemble(x, tangent=False)[0]

    def assemble(self, x: np.ndarray, tangent: bool = True) -> tuple[np.ndarray, sp.csr_matrix | None, dict]:
        """Internal force vector and consistent tangent at ``x``.

        Returns
        -------
        (r, K, info)
            ``r = dPi_int/dx`` (size ``ndofs``), the tangent matrix (or None)
            and reference magnitudes for convergence checks.
        """
        X, S, A, ex = self._stress_tangent(x, tangent)
        dx = self.dx
        nb, ne = self._nb, self.nel
        r_u = (self._pull2(S) @ self._Gr).reshape(2, ne, nb).transpose(2, 0, 1).reshape(2 * nb, ne)
        # magnitude of the internal forces without cancellation: the round-off floor of r
        info = {"ref_u": float(np.linalg.norm(np.bincount(
            self._ldofs[: 2 * nb].ravel(), weights=np.abs(r_u).ravel(), minlength=self.ndofs)))}
        if self.mixed:
            psiT = self._psih.T
            r_g = ((ex["g"] * dx) @ psiT).T
            r_k = ((ex["p"] * dx) @ psiT).T / self.K
            re = np.concatenate([r_u, r_g - r_k], axis=0)
            # scale of the constraint residual: the strain magnitude |Grad u|, not the
            # (nearly vanishing, for nu -> 1/2) volume change itself
            H = ex["H"]
            Hn = np.sqrt(np.einsum("ijeq,ijeq->eq", H, H))
            r_s = ((Hn * dx) @ psiT).T
            info["ref_p"] = float(np.linalg.norm(self._vector(np.concatenate([0 * r_u, r_s]))))
        else:
            re = r_u
        r = self._vector(re)
        Kmat = None
        if tangent:
            n_uu, n_pp = 4 * ne * nb * nb, self._Kpp.size
            w = np.empty(self._inv.size)
            np.matmul(self._pull4(A), self._GG, out=w[:n_uu].reshape(4 * ne, nb * nb))
            if self.mixed:
                n_up = (w.size - n_uu - n_pp) // 2
                np.matmul(self._pull2(ex["B"]), self._GP, out=w[n_uu:n_uu + n_up].reshape(2 * ne, -1))
                w[n_uu + n_up:n_uu + 2 * n_up] = w[n_uu:n_uu + n_up]
                w[w.size - n_pp:] = self._Kpp
            Kmat = self._matrix(w)
        return r, Kmat, info

    def energy(self, x: np.ndarray) -> float:
        """Stored energy ``Pi_int`` (per unit thickness) at ``x``."""
        X = self._kinematics(x)
        W = np.asarray(self.material.energy_density(X), dtype=float)
        if self.mixed:
            g, _, _ = self._volumetric(X)
            p = self.pressure(x)
            W = W - 0.5 * self.K * g**2 + p * g - p**2 / (2.0 * self.K)
        return float(np.sum(np.broadcast_to(W, self.dx.shape) * self.dx))

    # -- post-processing ------------------------------------------------------------------------
    def displacement_at(self, x: np.ndarray, points: Any) -> np.ndarray:
        """Displacement at points (2, n) of the reference mesh, shape (2, n)."""
        pts = np.asarray(points, dtype=float).reshape(2, -1)
        P = self.basis.probes(pts)
        u = x[: self.n_u]
        return np.vstack([P @ u[0::2], P @ u[1::2]])

    def __repr__(self) -> str:
        return (f"ContinuumModel({self.mesh.t.shape[1]} triangles, {self.element}, "
                f"{self.formulation}, large_deformation={self.large_deformation}, "
                f"material={self.material!r}, ndofs={self.ndofs})")
