"""Vectorised small-strain plane elasticity on scikit-fem bases: stiffness, strains, stresses.

:class:`ElasticityAssembler` works on the arrays scikit-fem precomputes for a
:class:`skfem.CellBasis` (or, on straight triangles, on the affine mapping alone) and scatters
the element matrices into a CSR matrix whose sparsity pattern (:mod:`crackkit.fem.pattern`) is
computed once and cached, so re-assembling with new moduli only recomputes values. It also
evaluates strains and stresses at the quadrature points, at the nodes, and at arbitrary points
(point location in the mesh: :mod:`crackkit.fem.locate`).

Typical use::

    import skfem
    from crackkit.fem.elasticity import ElasticityAssembler
    from crackkit.fem.loads import boundary_dofs, traction_load
    from crackkit.fem.solve import solve_linear
    from crackkit.materials import LinearElastic

    mesh = skfem.MeshTri.init_tensor(np.linspace(0, 1, 41), np.linspace(0, 1, 41))
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=2)
    asm = ElasticityAssembler(basis, LinearElastic(E=1.0, nu=0.3))
    K = asm.stiffness()
    ...

DOF conventions (scikit-fem 12, ``ElementVector(ElementTriP2())``): the
global vector DOFs are interleaved, ``2 s`` is the x and ``2 s + 1`` the y
displacement of scalar P2 node ``s`` (mesh vertices first, then edge
midpoints); the DOF names are ``"u^1"`` (x) and ``"u^2"`` (y).
"""
from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import skfem

from ..errors import ParameterError
from ..linalg.storage import upper_with_diagonal
from .locate import gradient_at_points, locate
from .pattern import _is_interleaved, _Pattern

__all__ = ["ElasticityAssembler", "stiffness"]


def _modulus(key: str, value: Any, nelems: int, nqp: int) -> np.ndarray | float:
    """A scalar, a per-element ``(nelems,)`` or per-point ``(nelems, nqp)`` array."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        x = float(arr)
        if not np.isfinite(x):
            raise ParameterError(key, value, "a finite number or array")
        return x
    if arr.shape == (nelems,):
        out = arr[:, None]
    elif arr.shape == (nelems, nqp):
        out = arr
    else:
        raise ParameterError(
            key, f"array of shape {arr.shape}",
            f"a scalar, a ({nelems},) per-element or ({nelems}, {nqp}) per-point array")
    if not np.all(np.isfinite(out)):
        raise ParameterError(key, "array with non-finite entries", "finite values")
    return out


def _per_element(m: np.ndarray | float) -> np.ndarray | float:
    """(nelems, 1|nqp) -> (nelems, 1, 1) element constant, for the element blocks."""
    if np.ndim(m) == 0:
        return m
    return m[:, :, None]


class ElasticityAssembler:
    """Stiffness, strains and stresses of small-strain plane elasticity.

    Parameters
    ----------
    basis : skfem.CellBasis
        Displacement basis, normally
        ``skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTriP2()), intorder=2)``
        on a ``MeshTri1`` (the 3-point rule integrates the P2 stiffness on
        straight triangles exactly). Any 2D ``ElementVector`` basis works.
    material : object, optional
        Anything with attributes ``lam`` and ``mu`` (2D, plane-aware Lamé
        parameters such as :class:`crackkit.materials.LinearElastic`). Each
        may be a scalar, a per-element array ``(nelems,)`` (bi-material) or a
        per-quadrature-point array ``(nelems, nqp)``.
    lam, mu : float or array_like, optional
        Override the material's moduli (same shapes as above).

    Notes
    -----
    With ``G[c][e, a, q]`` the derivative ``d phi_a / d x_c`` of the scalar
    basis function ``a`` and ``w`` the quadrature weights, the element blocks
    are ``K_xx = (lam + 2 mu) M_00 + mu M_11``, ``K_yy = (lam + 2 mu) M_11 +
    mu M_00``, ``K_xy = lam M_01 + mu M_10`` and ``K_yx = K_xy^T`` with
    ``M_cd = G_c diag(w) G_d^T``. The blocks are summed into the cached CSR
    pattern with ``np.bincount`` (no sorting after the first call).

    On an affine mapping (straight triangles, ``MeshTri1``) and an H1 scalar
    element, ``G_c = sum_k invA[k, c] Ghat_k`` with the reference gradients
    ``Ghat`` and the constant inverse Jacobian ``invA`` of each element, and
    ``w = |det A| W``; so ``M_cd = |det A| sum_kl invA[k, c] invA[l, d] R_kl``
    with ``R_kl = Ghat_k diag(W) Ghat_l^T`` (four reference ``ns x ns``
    matrices of the *same* quadrature rule as the basis). The element blocks
    are then one matrix product ``(3 nelems, 4) @ (4, ns^2)`` and the
    basis' per-point arrays (``basis.basis``, ``basis.dx``) are not needed;
    the result equals the quadrature of the basis up to round-off. Other
    mappings fall back to the batched products of ``basis.basis``.
    """

    def __init__(self, basis: skfem.CellBasis, material: Any = None, *,
                 lam: Any = None, mu: Any = None):
        if not isinstance(basis, skfem.CellBasis):
            raise ParameterError("basis", type(basis).__name__, "a skfem.CellBasis")
        elem = basis.elem
        if not isinstance(elem, skfem.ElementVector) or elem.dim != 2 \
                or basis.mesh.dim() != 2:
            raise ParameterError("basis", type(elem).__name__,
                                 "a 2D skfem.ElementVector basis on a 2D mesh")
        self.basis = basis
        self.material = material
        self._lam_override = lam
        self._mu_override = mu
        self.N: int = int(basis.N)
        self.nelems: int = int(basis.nelems)
        self.ns: int = basis.Nbfun // 2
        self.nqp: int = int(np.shape(basis.W)[-1])
        ed = basis.element_dofs
        self.interleaved = _is_interleaved(ed, self.N)
        self._ed = ed
        self._pattern: _Pattern | None = None
        self._node_grad: np.ndarray | None = None
        self._G_cache: np.ndarray | None = None
        self._affine = (isinstance(basis.mapping, skfem.MappingAffine)
                        and isinstance(elem.elem, skfem.ElementH1)
                        and np.ndim(basis.X) == 2)
        self._ref: tuple | None = None

    # -- geometry ----------------------------------------------------------------
    def _affine_data(self):
        """``(invA (2, 2, ne), |det A| (ne,), Ghat (2, ns, nqp), R (2, 2, nqp, ns, ns))``
        of an affine basis; ``R[k, l, q] = W_q Ghat_k[:, q] Ghat_l[:, q]^T``."""
        if self._ref is None:
            b = self.basis
            m = b.mapping
            tind = b.tind
            invA = m.invA if tind is None or m.tind is not None else m.invA[:, :, tind]
            det = m.detA if tind is None or m.tind is not None else m.detA[tind]
            X, W = np.asarray(b.X, dtype=float), np.asarray(b.W, dtype=float)
            Gh = np.stack([np.asarray(b.elem.elem.lbasis(X, a)[1], dtype=float)
                           for a in range(self.ns)], axis=1)       # (2, ns, nqp)
            R = np.einsum("q,kaq,lbq->klqab", W, Gh, Gh)
            self._ref = (np.ascontiguousarray(invA), np.abs(det), Gh, R)
        return self._ref

    @property
    def _G(self) -> np.ndarray:
        """Scalar basis gradients at the quadrature points, (2, nelems, ns, nqp)."""
        if self._G_cache is None:
            if self._affine:
                invA, _, Gh, _ = self._affine_data()
                G = np.einsum("kce,kaq->ceaq", invA, Gh)
            else:
                b = self.basis
                # vector basis function 2 a + c carries component c of scalar
                # function a (skfem ElementVector): grad[c] of function 2 a is grad(phi_a).
                Gs = np.stack([b.basis[2 * a][0].grad[0] for a in range(self.ns)])
                G = Gs.transpose(1, 2, 0, 3)
            self._G_cache = np.ascontiguousarray(G)
        return self._G_cache

    # -- moduli ----------------------------------------------------------------
    def moduli(self, material: Any = None, *, lam: Any = None, mu: Any = None):
        """Normalised ``(lam, mu)``: floats or ``(nelems, 1|nqp)`` arrays."""
        mat = self.material if material is None else material
        lam = (self._lam_override if material is None else None) if lam is None else lam
        mu = (self._mu_override if material is None else None) if mu is None else mu
        if lam is None:
            if mat is None or not hasattr(mat, "lam"):
                raise ParameterError("material", mat, "an object with .lam and .mu, or lam=/mu=")
            lam = mat.lam
        if mu is None:
            if mat is None or not hasattr(mat, "mu"):
                raise ParameterError("material", mat, "an object with .lam and .mu, or lam=/mu=")
            mu = mat.mu
        return (_modulus("lam", lam, self.nelems, self.nqp),
                _modulus("mu", mu, self.nelems, self.nqp))

    # -- stiffness -----------------------------------------------------------------
    @property
    def pattern(self) -> _Pattern:
        """The cached sparsity pattern (built on first use)."""
        if self._pattern is None:
            self._pattern = _Pattern(self._ed, self.N)
        return self._pattern

    def element_blocks(self, material: Any = None, *, lam: Any = None,
                       mu: Any = None) -> np.ndarray:
        """Element matrices as component blocks, shaped (3, nelems, ns, ns).

        ``V[0]``, ``V[1]``, ``V[2]`` are the ``xx``, ``xy`` and ``yy`` blocks:
        ``V[1][e, a, b]`` couples the x component of scalar function ``a`` with
        the y component of ``b`` in element ``e``; the ``yx`` block is
        ``V[1][e].T``.
        """
        lam, mu = self.moduli(material, lam=lam, mu=mu)
        pointwise = np.ndim(lam) == 2 and lam.shape[1] > 1 or \
            np.ndim(mu) == 2 and mu.shape[1] > 1
        if self._affine:
            return self._affine_blocks(lam, mu, pointwise)
        G0, G1 = self._G
        dx = self.basis.dx
        V = np.empty((3, self.nelems, self.ns, self.ns))
        G0t = G0.transpose(0, 2, 1)
        G1t = G1.transpose(0, 2, 1)
        if not pointwise:
            w = dx[:, None, :]
            G0w = G0 * w
            G1w = G1 * w
            np.matmul(G0w, G0t, out=V[0])              # M00
            np.matmul(G0w, G1t, out=V[1])              # M01
            np.matmul(G1w, G1t, out=V[2])              # M11
            lam_e, mu_e = _per_element(lam), _per_element(mu)
            l2m = lam_e + 2.0 * mu_e
            m11 = mu_e * V[2]
            V[2] *= l2m
            V[2] += mu_e * V[0]                        # (lam + 2 mu) M11 + mu M00
            V[0] *= l2m
            V[0] += m11                                # (lam + 2 mu) M00 + mu M11
            m10 = mu_e * V[1].transpose(0, 2, 1)
            V[1] *= lam_e
            V[1] += m10                                # lam M01 + mu M10
            return V
        # moduli vary inside elements: fold them into the weights
        lam_q = np.broadcast_to(lam, dx.shape)
        mu_q = np.broadcast_to(mu, dx.shape)

        def gram(Ga, Gbt, wq):
            return np.matmul(Ga * wq[:, None, :], Gbt)

        wl = dx * lam_q
        wm = dx * mu_q
        w2 = wl + 2.0 * wm
        V[0] = gram(G0, G0t, w2) + gram(G1, G1t, wm)
        V[1] = gram(G0, G1t, wl) + gram(G1, G0t, wm)
        V[2] = gram(G1, G1t, w2) + gram(G0, G0t, wm)
        return V

    def _affine_coefficients(self, lam, mu, pointwise: bool):
        """``C`` (3, K, ne) and ``Rm`` (K, ns^2) with ``V[k][e] = (C[k][:, e] @ Rm)``
        reshaped to (ns, ns) for the blocks ``[xx, xy, yy]`` (see the class notes)."""
        invA, det, _, R = self._affine_data()
        ne, ns, nq = self.nelems, self.ns, self.nqp

        def P(c, d):                                  # (4, ne): invA[k, c] invA[l, d], row k l
            return (invA[:, c][:, None] * invA[:, d][None, :]).reshape(4, ne)

        P00, P11, P01 = P(0, 0), P(1, 1), P(0, 1)
        P10 = P01.reshape(2, 2, ne).transpose(1, 0, 2).reshape(4, ne)
        if pointwise:
            lq = np.broadcast_to(lam, (ne, nq)).T[:, None, :]   # (nq, 1, ne)
            mq = np.broadcast_to(mu, (ne, nq)).T[:, None, :]
            l2m = lq + 2.0 * mq
            C = np.empty((3, nq, 4, ne))
            C[0] = l2m * P00 + mq * P11
            C[1] = lq * P01 + mq * P10
            C[2] = l2m * P11 + mq * P00
            C *= det
            C = C.reshape(3, nq * 4, ne)
            Rm = R.transpose(2, 0, 1, 3, 4).reshape(nq * 4, ns * ns)   # rows (q, k, l)
        else:
            le = lam if np.ndim(lam) == 0 else lam[:, 0]
            me = mu if np.ndim(mu) == 0 else mu[:, 0]
            l2m = le + 2.0 * me
            C = np.empty((3, 4, ne))
            C[0] = l2m * P00 + me * P11
            C[1] = le * P01 + me * P10
            C[2] = l2m * P11 + me * P00
            C *= det
            Rm = R.sum(axis=2).reshape(4, ns * ns)
        return C, Rm

    def _affine_blocks(self, lam, mu, pointwise: bool) -> np.ndarray:
        """:meth:`element_blocks` on an affine mapping (see the class notes)."""
        C, Rm = self._affine_coefficients(lam, mu, pointwise)
        V = np.matmul(C.transpose(0, 2, 1), Rm)       # (3, ne, ns^2)
        return V.reshape(3, self.nelems, self.ns, self.ns)

    def _pair_values(self, material: Any, lam: Any, mu: Any):
        """Element values at the pattern's local pairs (see :meth:`_Pattern.pair_values`)."""
        pattern = self.pattern
        if not self._affine:
            return pattern.pair_values(self.element_blocks(material, lam=lam, mu=mu))
        lam, mu = self.moduli(material, lam=lam, mu=mu)
        pointwise = np.ndim(lam) == 2 and lam.shape[1] > 1 or \
            np.ndim(mu) == 2 and mu.shape[1] > 1
        C, Rm = self._affine_coefficients(lam, mu, pointwise)
        ns = self.ns
        la, lb = pattern.local_pairs
        Rab = np.ascontiguousarray(Rm[:, la * ns + lb].T)          # (npair, K)
        Rba = np.ascontiguousarray(Rm[:, (lb * ns + la)[ns:]].T)
        return Rab @ C[0], Rab @ C[1], Rba @ C[1], Rab @ C[2]

    def stiffness(self, material: Any = None, *, lam: Any = None,
                  mu: Any = None) -> sp.csr_matrix:
        """Assemble the global stiffness matrix (CSR, sorted indices).

        Parameters
        ----------
        material : object, optional
            Replaces the constructor's material for this call.
        lam, mu : float or array_like, optional
            Override the moduli for this call.

        Returns
        -------
        scipy.sparse.csr_matrix
            ``(N, N)`` symmetric stiffness; the pattern (including entries that
            happen to vanish numerically) is the same on every call.
        """
        pattern = self.pattern
        if not pattern.interleaved:
            V = self.element_blocks(material, lam=lam, mu=mu)
            return pattern.matrix(pattern.csr_data(V))
        R = pattern.node_values(*self._pair_values(material, lam, mu), overwrite=True)
        return pattern.matrix(pattern.full_data(R))

    def upper_stiffness(self, material: Any = None, *, lam: Any = None,
                        mu: Any = None) -> sp.csr_matrix:
        """The upper triangle of :meth:`stiffness` (diagonal included), CSR.

        What :func:`crackkit.linalg.factorize` with ``upper=True``
        takes (PARDISO's symmetric types read only the upper triangle). With
        interleaved DOFs it is assembled directly (about half the entries, no
        full matrix); otherwise it is taken from :meth:`stiffness`.
        """
        pattern = self.pattern
        if not pattern.interleaved:
            return upper_with_diagonal(self.stiffness(material, lam=lam, mu=mu))
        R = pattern.node_values(*self._pair_values(material, lam, mu), overwrite=True, stacked=False)
        return pattern.upper_matrix(pattern.upper_data(R))

    # -- kinematics at quadrature points --------------------------------------------
    def _check_u(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if u.shape != (self.N,):
            raise ParameterError("u", f"array of shape {u.shape}", f"shape ({self.N},)")
        return u

    def displacement_gradient(self, u: np.ndarray) -> np.ndarray:
        """``H[i, j] = d u_i / d x_j`` at the quadrature points, (2, 2, nelems, nqp)."""
        u = self._check_u(u)
        ue = u[self._ed]                       # (nb, ne)
        ux = ue[0::2].T                        # (ne, ns)
        uy = ue[1::2].T
        H = np.empty((2, 2, self.nelems, self.nqp))
        for j in range(2):
            H[0, j] = np.einsum("ea,eaq->eq", ux, self._G[j])
            H[1, j] = np.einsum("ea,eaq->eq", uy, self._G[j])
        return H

    def strain(self, u: np.ndarray) -> np.ndarray:
        """Small strain ``eps = sym(grad u)`` at quadrature points, (2, 2, nelems, nqp)."""
        H = self.displacement_gradient(u)
        return 0.5 * (H + H.transpose(1, 0, 2, 3))

    def _stress_from_strain(self, eps: np.ndarray, lam, mu) -> np.ndarray:
        tr = eps[0, 0] + eps[1, 1]
        sig = 2.0 * mu * eps
        sig[0, 0] += lam * tr
        sig[1, 1] += lam * tr
        return sig

    def stress(self, u: np.ndarray, material: Any = None) -> np.ndarray:
        """In-plane Cauchy stress at quadrature points, (2, 2, nelems, nqp)."""
        lam, mu = self.moduli(material)
        return self._stress_from_strain(self.strain(u), lam, mu)

    def quadrature_points(self) -> np.ndarray:
        """Global coordinates of the quadrature points, (2, nelems, nqp)."""
        return np.asarray(self.basis.global_coordinates())

    def strain_energy(self, u: np.ndarray, material: Any = None) -> float:
        """``0.5 * int sigma : eps dx``."""
        eps = self.strain(u)
        sig = self._stress_from_strain(eps, *self.moduli(material))
        return 0.5 * float(np.sum(np.einsum("ij...,ij...->...", sig, eps) * self.basis.dx))

    # -- recovery at nodes and arbitrary points --------------------------------------
    def _nodal_gradients(self) -> np.ndarray:
        """Gradients of the scalar functions at the element's own nodes, (2, ne, ns, ns)."""
        if self._node_grad is None:
            b = self.basis
            scalar = b.elem.elem
            X = np.asarray(scalar.doflocs, dtype=float).T  # (2, ns) reference nodes
            if X.shape[1] != self.ns:
                raise ParameterError("basis", type(scalar).__name__,
                                     "an element with one DOF per node (Lagrange)")
            Gn = np.stack([scalar.gbasis(b.mapping, X, a, tind=b.tind)[0].grad
                           for a in range(self.ns)])      # (ns_fun, 2, ne, ns_pts)
            self._node_grad = np.ascontiguousarray(Gn.transpose(1, 2, 3, 0))  # (2, ne, pt, fun)
        return self._node_grad

    def nodal_stress(self, u: np.ndarray, material: Any = None, *,
                     weighting: str = "area") -> np.ndarray:
        """Stress averaged over the elements sharing each P2 node.

        Parameters
        ----------
        u : ndarray
            Displacement DOF vector.
        material : object, optional
            Replaces the constructor's material.
        weighting : {"area", "uniform"}
            Weight every element's contribution by its area or equally.

        Returns
        -------
        ndarray
            ``(2, 2, N // 2)`` stress at the scalar P2 nodes (vertices first,
            then edge midpoints, the order of ``ElementTriP2`` on the same
            mesh). Averaging across material interfaces smears the stress
            jump; use :meth:`stress` or :meth:`stress_at` there.
        """
        if weighting not in ("area", "uniform"):
            raise ParameterError("weighting", weighting, "'area' or 'uniform'")
        if not self.interleaved:
            raise ParameterError("basis", "non-interleaved DOF numbering",
                                 "DOFs numbered 2 s + c (skfem ElementVector)")
        u = self._check_u(u)
        lam, mu = self.moduli(material)
        Gn = self._nodal_gradients()                       # (2, ne, pt, fun)
        ue = u[self._ed]
        ux, uy = ue[0::2].T, ue[1::2].T                    # (ne, fun)
        H = np.empty((2, 2, self.nelems, self.ns))
        for j in range(2):
            H[0, j] = np.einsum("ef,epf->ep", ux, Gn[j])
            H[1, j] = np.einsum("ef,epf->ep", uy, Gn[j])
        eps = 0.5 * (H + H.transpose(1, 0, 2, 3))
        # per-point moduli are not defined at the nodes: use element means
        lam_e = lam if np.ndim(lam) == 0 else lam.mean(axis=1, keepdims=True)
        mu_e = mu if np.ndim(mu) == 0 else mu.mean(axis=1, keepdims=True)
        sig = self._stress_from_strain(eps, lam_e, mu_e)   # (2, 2, ne, pt)
        nodes = (self._ed[0::2] // 2).T                    # (ne, pt) scalar nodes
        w_e = self.basis.dx.sum(axis=1) if weighting == "area" else np.ones(self.nelems)
        w = np.broadcast_to(w_e[:, None], nodes.shape).ravel()
        idx = nodes.ravel()
        n_out = self.N // 2
        wsum = np.bincount(idx, weights=w, minlength=n_out)
        out = np.empty((2, 2, n_out))
        for i in range(2):
            for j in range(2):
                out[i, j] = np.bincount(idx, weights=w * sig[i, j].ravel(), minlength=n_out)
        with np.errstate(invalid="ignore", divide="ignore"):
            out /= wsum
        return out

    def _locate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Mesh elements, basis-local element indices and reference coordinates of points (:func:`~crackkit.fem.locate.locate`)."""
        return locate(self.basis, x)

    def gradient_at(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``d u_i / d x_j`` at arbitrary points ``x`` (2, npts) -> (2, 2, npts).

        Raises
        ------
        GeometryError
            If a point is outside the mesh.
        """
        return gradient_at_points(self.basis, self._check_u(u), x)

    def strain_at(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Small strain at arbitrary points, (2, 2, npts)."""
        H = self.gradient_at(u, x)
        return 0.5 * (H + H.transpose(1, 0, 2))

    def stress_at(self, u: np.ndarray, x: np.ndarray, material: Any = None) -> np.ndarray:
        """Stress at arbitrary points (taken from the element containing each), (2, 2, npts)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        eps = self.strain_at(u, x)
        lam, mu = self.moduli(material)
        if np.ndim(lam) or np.ndim(mu):
            _, local, _ = self._locate(x)
            lam = lam if np.ndim(lam) == 0 else lam.mean(axis=1)[local]
            mu = mu if np.ndim(mu) == 0 else mu.mean(axis=1)[local]
        return self._stress_from_strain(eps, lam, mu)


def stiffness(basis: skfem.CellBasis, material: Any) -> sp.csr_matrix:
    """Elastic stiffness matrix of ``basis`` (full, CSR): ``ElasticityAssembler(basis, material).stiffness()``.

    Parameters
    ----------
    basis : skfem.CellBasis
        Vector displacement basis (see :class:`ElasticityAssembler`).
    material : object
        With attributes ``lam`` and ``mu``.

    Returns
    -------
    scipy.sparse.csr_matrix
    """
    return ElasticityAssembler(basis, material).stiffness()
