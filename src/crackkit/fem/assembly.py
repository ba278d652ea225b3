"""Vectorised P2 plane elasticity on scikit-fem bases.

The stiffness kernel works on the arrays scikit-fem precomputes for a
:class:`skfem.CellBasis` (gradients ``basis.basis[i][0].grad``, weights
``basis.dx``, connectivity ``basis.element_dofs``) and scatters the element
matrices into a CSR matrix whose sparsity pattern is computed once and cached,
so re-assembling with new moduli only recomputes values.

Typical use::

    import skfem
    from .assembly import ElasticityAssembler, boundary_dofs, solve_linear
    from ..materials import LinearElastic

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

from typing import Any, Callable

import numpy as np
import scipy.sparse as sp
import skfem

from ..errors import GeometryError, ParameterError
from ..solvers.linear import Factorization, factorize
from ..solvers.linear import _upper_with_diagonal as _upper_triangle

__all__ = [
    "ElasticityAssembler",
    "LazyCellBasis",
    "prime_facets",
    "traction_load",
    "pressure_load",
    "point_load",
    "boundary_dofs",
    "solve_linear",
    "CondensedSolver",
    "reactions",
]

_COMPONENT_NAMES = ("u^1", "u^2")


# ----------------------------------------------------------------------------
# sparsity pattern
# ----------------------------------------------------------------------------
def _is_interleaved(element_dofs: np.ndarray, N: int) -> bool:
    """True if the DOFs are numbered ``2 s + c`` (scalar node s, component c)."""
    dx = element_dofs[0::2]
    return bool(N % 2 == 0 and np.all(dx % 2 == 0)
                and np.array_equal(element_dofs[1::2], dx + 1))


class _Pattern:
    """Cached CSR pattern and COO->CSR scatter for a given ``element_dofs``.

    The element values are expected as an array ``V`` of shape
    ``(3, nelems, ns, ns)`` holding the component blocks ``[xx, xy, yy]`` of
    the (symmetric) element matrices, ``ns`` scalar basis functions per
    element; the ``yx`` block is the per-element transpose of ``xy``.
    :meth:`csr_data` returns the CSR ``data`` array of the full matrix,
    :meth:`upper_data` that of its upper triangle (:meth:`upper_matrix`).

    Two layouts are supported. *Interleaved* DOFs (``2 s + c``; what
    scikit-fem's ``ElementVector`` produces): the pattern is built on the
    scalar-node graph, and only on its upper half -- the node pairs
    ``(s, t <= s)`` reached by the ``ns (ns + 1) / 2`` element-local pairs
    ``a <= b`` (:attr:`local_pairs`, the diagonal ones first). Per pair
    ``(s, t)`` the four blocks ``xx, xy, yx, yy`` are summed with
    ``np.bincount`` (:meth:`node_values`); an element pair whose global nodes
    come in the opposite order contributes its ``xy`` value to ``yx`` and vice
    versa. The upper triangle of the DOF matrix and the full matrix (whose
    lower half is the mirror image, so it is symmetric to the last bit) are
    gathers of these values; their index arrays are built on first use. The
    *generic* fallback sorts the DOF-level COO keys of the full matrix.
    """

    def __init__(self, element_dofs: np.ndarray, N: int):
        ed = np.asarray(element_dofs)
        nb, ne = ed.shape
        if nb % 2:
            raise ParameterError("basis", f"{nb} basis functions",
                                 "a 2D vector basis (an even number of basis functions)")
        self.N = int(N)
        self.nelems = ne
        self.ns = nb // 2
        dx = ed[0::2]
        dy = ed[1::2]
        self.interleaved = _is_interleaved(ed, self.N)
        self._full = None        # (indices, indptr, gather) of the full matrix
        self._upper = None       # (indices, indptr, gather) of the upper triangle
        if self.interleaved:
            self._build_interleaved(dx // 2)
        else:
            self._build_generic(dx, dy)

    @staticmethod
    def _idx_dtype(n: int):
        return np.int32 if n < np.iinfo(np.int32).max else np.int64

    def _transposed_entries(self, idx: np.ndarray) -> np.ndarray:
        """Index of entry (e, b, a) for entries (e, a, b) of an (ne, ns, ns) array."""
        ns2 = self.ns * self.ns
        e, rem = np.divmod(idx, ns2)
        a, b = np.divmod(rem, self.ns)
        return e * ns2 + b * self.ns + a

    @property
    def local_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """Element-local pairs ``(a, b)``, ``a <= b``: the ``ns`` diagonal ones, then ``a < b``."""
        ns = self.ns
        a, b = np.triu_indices(ns, 1)
        d = np.arange(ns)
        return np.concatenate([d, a]), np.concatenate([d, b])

    def _build_interleaved(self, s: np.ndarray) -> None:
        N = self.N
        Ns = N // 2
        ns, ne = self.ns, self.nelems
        la, lb = self.local_pairs
        npair = la.size
        s = np.asarray(s)
        S1 = s[la[ns:]]                                # (nstrict, ne) node of a
        S2 = s[lb[ns:]]                                #                node of b
        swap = S1 > S2                                 # global order opposite to the local one
        M = npair * ne
        it = self._idx_dtype(max(8 * M, N))
        lo = np.empty((npair, ne), dtype=it)           # row node of the upper pair
        hi = np.empty((npair, ne), dtype=it)           # column node
        lo[:ns] = s
        hi[:ns] = s
        np.minimum(S1, S2, out=lo[ns:])
        np.maximum(S1, S2, out=hi[ns:])
        del S1, S2
        lo, hi = lo.ravel(), hi.ravel()
        # group the local pairs by node pair: a counting sort by row (scipy's
        # COO -> CSR, columns made unique by numbering the entries) and a sort
        # of the columns within each row (csr sort_indices); several times
        # faster than an argsort of int64 keys
        A = sp.csr_matrix((np.ones(M, dtype=np.int8), (lo, np.arange(M, dtype=it))), shape=(Ns, M))
        order = A.indices                              # entries grouped by row, stably
        rptr = A.indptr
        del A
        C = sp.csr_matrix((order, hi[order], rptr), shape=(Ns, Ns))
        C.has_sorted_indices = False
        C.sort_indices()                               # by column within each row
        order, col = C.data, C.indices
        rptr = C.indptr
        del C, lo, hi
        flag = np.empty(M, dtype=bool)
        flag[0] = True
        np.not_equal(col[1:], col[:-1], out=flag[1:])
        flag[rptr[:-1][rptr[:-1] < M]] = True          # a new row starts a new pair
        grp = np.empty(M, dtype=it)                    # upper pair of every local pair, (npair, ne)
        gs = np.cumsum(flag, dtype=it)
        gs -= 1
        grp[order] = gs
        nu = int(gs[-1]) + 1 if M else 0               # upper node pairs (t >= s)
        del order
        ucol = col[flag]
        # pairs per row, from the pair numbers at the starts of the non-empty rows
        nonempty = np.diff(rptr) > 0
        cnt = np.zeros(Ns, dtype=it)
        cnt[nonempty] = np.diff(np.append(gs[rptr[:-1][nonempty]], nu))
        urow = np.repeat(np.arange(Ns, dtype=it), cnt)
        del col, flag, gs
        self._grp = grp
        self._grp_strict = grp[ns * ne:]
        self._swap = swap
        self._urow = urow
        self._ucol = ucol
        self._nu = nu
        self._it = it
        self.nnz = 4 * (2 * nu - Ns)                   # full matrix: node graph x 4

    def _upper_arrays(self):
        """Upper-triangle (diagonal included) CSR ``indices``, ``indptr`` and the
        positions ``(b0, b1, pyx, strict)`` of the blocks of every upper pair in
        ``data`` (see :meth:`upper_data`)."""
        if self._upper is None:
            it, nu, N = self._it, self._nu, self.N
            Ns = N // 2
            r, c = self._urow, self._ucol
            u = np.bincount(r, minlength=Ns).astype(it)    # (s, s) is a pair of every used node
            uptr = np.zeros(Ns + 1, dtype=it)
            np.cumsum(u, out=uptr[1:])
            # row 2 s: xx, xy of every t >= s (2 u_s entries); row 2 s + 1: yy of
            # (s, s), then yx, yy of every t > s (2 u_s - 1 entries)
            lens = np.empty(N, dtype=it)
            lens[0::2] = 2 * u
            lens[1::2] = np.maximum(2 * u - 1, 0)         # (a node in no element: empty rows)
            indptr = np.zeros(N + 1, dtype=it)
            np.cumsum(lens, out=indptr[1:])
            g = np.arange(nu, dtype=it)
            j = g - uptr[r]                                # rank of t among t >= s; 0 for (s, s)
            b0 = indptr[2 * r] + 2 * j
            b1 = indptr[2 * r + 1] + 2 * j
            nnz = int(indptr[-1])
            indices = np.empty(nnz, dtype=it)
            c2 = 2 * c
            indices[b0] = c2                                 # xx
            c2 += 1
            indices[b0 + 1] = c2                             # xy
            indices[b1] = c2                                 # yy
            strict = np.flatnonzero(j > 0).astype(it)
            pyx = b1[strict] - 1
            indices[pyx] = 2 * c[strict]                     # yx
            # data[b0], data[b0 + 1], data[b1] = xx, xy, yy; data[pyx] = yx[strict]
            self._upper = (indices, indptr, (b0, b1, pyx, strict))
        return self._upper

    def _full_arrays(self):
        """Full-matrix CSR ``indices``, ``indptr`` and ``gather``."""
        if self._full is None:
            it, nu, N = self._it, self._nu, self.N
            Ns = N // 2
            r, c = self._urow, self._ucol
            strict = np.flatnonzero(r != c).astype(it)
            # node graph = upper pairs + mirror images of the strict ones
            rows = np.concatenate([r, c[strict]])
            cols = np.concatenate([c, r[strict]])
            src = np.concatenate([np.arange(nu, dtype=it), strict])
            mirrored = np.concatenate([np.zeros(nu, bool), np.ones(strict.size, bool)])
            order = np.argsort(rows.astype(np.int64) * Ns + cols, kind="stable")
            rows, cols, src, mirrored = rows[order], cols[order], src[order], mirrored[order]
            nn = rows.size
            deg = np.bincount(rows, minlength=Ns).astype(it)
            nptr = np.zeros(Ns + 1, dtype=it)
            np.cumsum(deg, out=nptr[1:])
            # DOF row 2 s + c holds the columns 2 t + c' for t in nbrs(s) (sorted):
            # entry (2 s + c, 2 t + c') with t the j-th node-graph entry sits at
            # 4 nptr[s] + 2 c deg[s] + 2 (j - nptr[s]) + c'.
            indptr = np.zeros(N + 1, dtype=it)
            np.cumsum(np.repeat(2 * deg, 2), out=indptr[1:])
            j = np.arange(nn, dtype=it)
            base = 2 * nptr[rows] + 2 * j
            d2 = 2 * deg[rows]
            col = 2 * cols
            indices = np.empty(4 * nn, dtype=it)
            gather = np.empty(4 * nn, dtype=it)
            # blocks xx, xy, yx, yy of (s, t); for a mirrored pair, (t, s)'s xx, yx, xy, yy
            for k, off, km in ((0, 0, 0), (1, 1, 2), (2, d2, 1), (3, d2 + 1, 3)):
                pos = base + off
                indices[pos] = col + (k & 1)
                gather[pos] = src + np.where(mirrored, km, k) * nu
            self._full = (indices, indptr, gather)
        return self._full

    @property
    def indices(self) -> np.ndarray:
        return self._full_arrays()[0] if self.interleaved else self._indices

    @property
    def indptr(self) -> np.ndarray:
        return self._full_arrays()[1] if self.interleaved else self._indptr

    def _build_generic(self, dx: np.ndarray, dy: np.ndarray) -> None:
        ne, ns, N = self.nelems, self.ns, self.N
        dx = dx.T.astype(np.int64)
        dy = dy.T.astype(np.int64)
        M0 = ne * ns * ns

        def keys(R, C):
            return (R[:, :, None] * N + C[:, None, :]).ravel()

        idx = np.arange(M0, dtype=np.int64)
        key = np.concatenate([keys(dx, dx), keys(dx, dy), keys(dy, dy),
                              keys(dy, dx)])
        # sources in V.ravel(): xx, xy, yy, and yx taken from the transposed xy
        src = np.concatenate([idx, M0 + idx, 2 * M0 + idx,
                              M0 + self._transposed_entries(idx)])
        order = np.argsort(key, kind="stable")
        sk = key[order]
        flag = np.empty(sk.size, dtype=bool)
        flag[0] = True
        np.not_equal(sk[1:], sk[:-1], out=flag[1:])
        starts = np.flatnonzero(flag)
        uk = sk[starts]
        nnz = uk.size
        it = self._idx_dtype(max(nnz, N, key.size))
        rows = uk // N
        self._indices = (uk - rows * N).astype(it)
        indptr = np.zeros(N + 1, dtype=np.int64)
        np.cumsum(np.bincount(rows, minlength=N), out=indptr[1:])
        self._indptr = indptr.astype(it)
        pptr = np.empty(nnz + 1, dtype=it)
        pptr[:-1] = starts
        pptr[-1] = key.size
        self._P = sp.csr_matrix((np.ones(key.size), src[order].astype(it), pptr),
                                shape=(nnz, 3 * M0))
        self.nnz = nnz

    # -- values --------------------------------------------------------------
    def pair_values(self, V: np.ndarray):
        """``(xx, xy, ba, yy)`` at :attr:`local_pairs` from blocks ``V`` (3, ne, ns, ns):
        ``xx[p, e] = V[0][e, a, b]``, ``xy = V[1][e, a, b]``, ``yy = V[2][e, a, b]``
        for pair ``p = (a, b)``, and ``ba[p - ns, e] = V[1][e, b, a]`` for the
        pairs ``a < b``."""
        ns = self.ns
        la, lb = self.local_pairs
        ab = la * ns + lb
        ba = (lb * ns + la)[ns:]
        flat = V.reshape(3, V.shape[1], ns * ns)
        return (flat[0][:, ab].T, flat[1][:, ab].T, flat[1][:, ba].T, flat[2][:, ab].T)

    def node_values(self, xx: np.ndarray, xy: np.ndarray, ba: np.ndarray,
                    yy: np.ndarray, *, overwrite: bool = False, stacked: bool = True):
        """Interleaved layout: the blocks ``[xx, xy, yx, yy]`` per upper node pair, (4, nu).

        The arguments are the element values at :attr:`local_pairs`, shaped
        (npair, ne) (``ba``: (npair - ns, ne)), see :meth:`pair_values`.
        ``yx`` of a diagonal pair ``(s, s)`` is its ``xy``. ``overwrite``: ``xy``
        may be modified in place. ``stacked=False`` returns the four arrays
        (``yx`` then holds 0 at the diagonal pairs).
        """
        ns, nu = self.ns, self._nu
        xy = np.array(xy, dtype=float, order="C", copy=None if overwrite else True)
        lo, hi = xy[ns:], np.ascontiguousarray(ba, dtype=float)
        # the pairs whose nodes come in the opposite global order: xy <-> yx
        yx = np.where(self._swap, lo, hi)
        np.copyto(lo, hi, where=self._swap)
        del hi
        out = [np.bincount(self._grp, weights=np.ravel(xx), minlength=nu),
               np.bincount(self._grp, weights=xy.ravel(), minlength=nu),
               np.bincount(self._grp_strict, weights=yx.ravel(), minlength=nu),
               np.bincount(self._grp, weights=np.ravel(yy), minlength=nu)]
        if not stacked:
            return out
        R = np.stack(out)
        diag = self._urow == self._ucol
        R[2][diag] = R[1][diag]
        return R

    def csr_data(self, V: np.ndarray) -> np.ndarray:
        """CSR ``data`` for element blocks ``V`` shaped (3, nelems, ns, ns)."""
        if not self.interleaved:
            return self._P @ V.ravel()
        return self.node_values(*self.pair_values(V)).ravel()[self._full_arrays()[2]]

    def matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """A CSR matrix with this pattern (index arrays copied, so callers may
        modify the matrix in place without corrupting the cache)."""
        A = sp.csr_matrix((data, self.indices.copy(), self.indptr.copy()),
                          shape=(self.N, self.N))
        A.has_sorted_indices = True
        return A

    def upper_data(self, R) -> np.ndarray:
        """Interleaved layout: CSR ``data`` of the upper triangle from
        :meth:`node_values` (stacked or not)."""
        indices, _, (b0, b1, pyx, strict) = self._upper_arrays()
        xx, xy, yx, yy = R
        data = np.empty(indices.size)
        data[b0] = xx
        data[b0 + 1] = xy
        data[b1] = yy
        data[pyx] = yx[strict]
        return data

    def full_data(self, R: np.ndarray) -> np.ndarray:
        """Interleaved layout: CSR ``data`` of the full matrix from :meth:`node_values` ``R``."""
        return R.ravel()[self._full_arrays()[2]]

    def upper_matrix(self, data: np.ndarray) -> sp.csr_matrix:
        """The upper triangle (every diagonal entry stored) with this pattern's
        upper part (interleaved layout; index arrays copied)."""
        indices, indptr, _ = self._upper_arrays()
        U = sp.csr_matrix((data, indices.copy(), indptr.copy()), shape=(self.N, self.N))
        U.has_sorted_indices = True
        U.has_canonical_format = True
        return U


# ----------------------------------------------------------------------------
# moduli
# ----------------------------------------------------------------------------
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


# ----------------------------------------------------------------------------
# bases
# ----------------------------------------------------------------------------
def prime_facets(mesh: skfem.Mesh) -> None:
    """Compute ``mesh.facets``, ``mesh.t2f`` and ``mesh.f2t`` of a triangle mesh with 1D sorts.

    scikit-fem builds them with ``np.unique(..., axis=1)`` (a sort of
    structured rows, ~0.1 s at 50k triangles); sorting the integer keys
    ``a * nverts + b`` of the sorted vertex pairs gives the same arrays (the
    same lexicographic order, dtypes and layout) several times faster. Meshes
    that already have facets, and other mesh types, are left alone.
    """
    if not isinstance(mesh, skfem.MeshTri1) or hasattr(mesh, "_facets"):
        return
    t = mesh.t
    refs = mesh.elem.refdom.facets
    idx = np.hstack([t[i] for i in refs])               # (2, 3 nt), as skfem
    lo = np.minimum(idx[0], idx[1])
    hi = np.maximum(idx[0], idx[1])
    nv = max(int(mesh.p.shape[1]), int(hi.max()) + 1 if hi.size else 1)
    key = lo.astype(np.int64) * nv + hi
    uk, inv = np.unique(key, return_inverse=True)
    facets = np.empty((2, uk.size), dtype=t.dtype)
    facets[0] = uk // nv
    facets[1] = uk - facets[0].astype(np.int64) * nv
    t2f = inv.reshape(len(refs), t.shape[1])
    mesh._facets = facets
    mesh._t2f = t2f
    if not hasattr(mesh, "_f2t"):
        # skfem's build_inverse: the first and the last element (in the order of
        # t2f.ravel()) holding each facet, -1 for a boundary facet
        e = t2f.ravel()
        tix = np.tile(np.arange(t.shape[1]), t2f.shape[0])
        order = np.argsort(e, kind="stable")
        se = e[order]
        new = np.empty(se.size, dtype=bool)
        new[0] = True
        np.not_equal(se[1:], se[:-1], out=new[1:])
        first = np.flatnonzero(new)
        last = np.r_[first[1:], se.size] - 1
        f2t = np.zeros((2, uk.size), dtype=np.int32)
        f2t[0, se[first]] = tix[order[first]]
        f2t[1, se[last]] = tix[order[last]]
        f2t[1, f2t[0] == f2t[1]] = -1
        mesh._f2t = f2t


class LazyCellBasis(skfem.CellBasis):
    """A :class:`skfem.CellBasis` whose per-point arrays are computed on first use.

    ``skfem.CellBasis`` evaluates every basis function at every quadrature
    point of every element when it is built (``basis.basis``; for the vector
    P2 element on 50k triangles about 85 MB and a good part of the set-up
    time), and ``basis.dx`` and ``basis.doflocs``. Most of crackkit's linear
    path never reads them (:class:`ElasticityAssembler` works from the
    mapping on straight triangles), so this subclass builds the DOF numbering,
    mapping and quadrature as ``CellBasis`` does and defers ``basis``, ``dx``
    and ``doflocs`` until an attribute is read. The values are those
    ``skfem.CellBasis(mesh, elem, intorder=intorder)`` computes.
    """

    def __init__(self, mesh: skfem.Mesh, elem: skfem.Element, intorder: int | None = None):
        skfem.assembly.basis.AbstractBasis.__init__(
            self, mesh, elem, None, intorder, None, mesh.refdom, None, True)
        self.tind = None
        self.nelems = mesh.nelements

    def _lazy(self, name: str, make: Callable[[], Any]):
        d = self.__dict__
        if name not in d:
            d[name] = make()
        return d[name]

    @property
    def basis(self):
        return self._lazy("_lazy_basis", lambda: [
            self.elem.gbasis(self.mapping, self.X, j, tind=self.tind) for j in range(self.Nbfun)])

    @basis.setter
    def basis(self, value):
        self.__dict__["_lazy_basis"] = value

    @property
    def dx(self):
        return self._lazy("_lazy_dx", lambda: (
            np.abs(self.mapping.detDF(self.X, tind=self.tind))
            * np.broadcast_to(self.W, (self.nelems, self.W.shape[-1]))))

    @dx.setter
    def dx(self, value):
        self.__dict__["_lazy_dx"] = value

    def _make_doflocs(self) -> np.ndarray:
        doflocs = self.mapping.F(self.elem.doflocs.T)
        out = np.zeros((doflocs.shape[0], self.N))
        for itr in range(doflocs.shape[0]):
            for jtr in range(self.dofs.element_dofs.shape[0]):
                out[itr, self.dofs.element_dofs[jtr]] = doflocs[itr, :, jtr]
        return out

    @property
    def doflocs(self):
        return self._lazy("_lazy_doflocs", self._make_doflocs)

    @doflocs.setter
    def doflocs(self, value):
        self.__dict__["_lazy_doflocs"] = value


# ----------------------------------------------------------------------------
# assembler
# ----------------------------------------------------------------------------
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

        What :func:`crackkit.solvers.linear.factorize` with ``upper=True``
        takes (PARDISO's symmetric types read only the upper triangle). With
        interleaved DOFs it is assembled directly (about half the entries, no
        full matrix); otherwise it is taken from :meth:`stiffness`.
        """
        pattern = self.pattern
        if not pattern.interleaved:
            return _upper_triangle(self.stiffness(material, lam=lam, mu=mu))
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
        """Mesh elements, basis-local element indices and reference coordinates of points."""
        b = self.basis
        mesh = b.mesh
        try:
            cells = mesh.element_finder(mapping=b.mapping)(x[0], x[1])
        except ValueError as exc:
            raise GeometryError(f"a point is outside the mesh: {exc}") from None
        cells = np.asarray(cells)
        if b.tind is not None:
            lookup = -np.ones(mesh.nelements, dtype=np.int64)
            lookup[b.tind] = np.arange(b.nelems)
            local = lookup[cells]
            if np.any(local < 0):
                raise GeometryError("a point lies in an element outside the basis")
        else:
            local = cells
        X = b.mapping.invF(x[:, :, None], tind=cells)        # (2, npts, 1)
        return cells, local, X

    def gradient_at(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """``d u_i / d x_j`` at arbitrary points ``x`` (2, npts) -> (2, 2, npts).

        Raises
        ------
        GeometryError
            If a point is outside the mesh.
        """
        u = self._check_u(u)
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if x.shape[0] != 2:
            raise ParameterError("x", f"array of shape {x.shape}", "shape (2, npts)")
        cells, local, X = self._locate(x)
        b = self.basis
        ed = b.dofs.element_dofs[:, cells]                   # (nb, npts)
        H = np.zeros((2, 2, x.shape[1]))
        for i in range(b.Nbfun):
            g = b.elem.gbasis(b.mapping, X, i, tind=cells)[0].grad  # (2, 2, npts, 1)
            H += u[ed[i]] * g[..., 0]
        return H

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


# ----------------------------------------------------------------------------
# loads
# ----------------------------------------------------------------------------
def _mesh_and_element(basis_or_mesh: Any):
    if isinstance(basis_or_mesh, skfem.assembly.basis.AbstractBasis):
        return basis_or_mesh.mesh, basis_or_mesh.elem
    if isinstance(basis_or_mesh, skfem.Mesh):
        return basis_or_mesh, skfem.ElementVector(skfem.ElementTriP2())
    raise ParameterError("basis", type(basis_or_mesh).__name__, "a skfem basis or mesh")


def _facets(mesh: skfem.Mesh, facets: Any) -> np.ndarray:
    if isinstance(facets, str):
        known = sorted(mesh.boundaries or {})
        if facets not in known:
            raise ParameterError("facets", facets,
                                 "a boundary name of the mesh: " + (", ".join(known) or "(none)"))
    try:
        f = mesh.normalize_facets(facets)
    except (KeyError, TypeError) as exc:
        raise ParameterError("facets", facets,
                             "facet indices, a boundary name or a callable on facet midpoints"
                             ) from exc
    return np.asarray(f, dtype=np.int64)


def _facet_basis(basis_or_mesh: Any, facets: Any, intorder: int) -> skfem.FacetBasis:
    mesh, elem = _mesh_and_element(basis_or_mesh)
    return skfem.FacetBasis(mesh, elem, facets=_facets(mesh, facets), intorder=intorder)


def traction_load(basis_or_mesh: Any, facets: Any,
                  traction: np.ndarray | Callable[[np.ndarray], Any], *,
                  intorder: int | None = None) -> np.ndarray:
    """Load vector ``f_i = int_facets t . phi_i ds`` of a traction.

    Parameters
    ----------
    basis_or_mesh : skfem.CellBasis or skfem.Mesh
        The displacement basis (its element is used) or a mesh (then
        ``ElementVector(ElementTriP2())`` is assumed).
    facets : array_like, str or callable
        Facet indices, a name in ``mesh.boundaries`` or a callable on facet
        midpoints (see ``skfem.Mesh.normalize_facets``).
    traction : array_like (2,) or callable
        A constant traction vector, or ``traction(x)`` taking global points
        ``x`` shaped ``(2, nfacets, nqp)`` and returning an array broadcastable
        to ``(2, nfacets, nqp)``.
    intorder : int, optional
        Quadrature order on the facets. Default: the element degree (exact
        for a constant traction on straight facets) for a constant traction,
        element degree + 4 for a callable one.

    Returns
    -------
    ndarray
        ``(N,)`` load vector.
    """
    mesh, elem = _mesh_and_element(basis_or_mesh)
    deg = int(getattr(elem, "maxdeg", 2))
    if callable(traction):
        fun = traction
        order = deg + 4 if intorder is None else int(intorder)
    else:
        t = np.asarray(traction, dtype=float)
        if t.shape != (2,) or not np.all(np.isfinite(t)):
            raise ParameterError("traction", traction, "a finite 2-vector or a callable")
        fun = None
        order = deg if intorder is None else int(intorder)
    fb = _facet_basis(basis_or_mesh, facets, order)
    if fb.nelems == 0:
        return np.zeros(fb.N)

    @skfem.LinearForm
    def form(v, w):
        if fun is None:
            tv = t[:, None, None] * np.ones_like(w.x)
        else:
            tv = np.broadcast_to(np.asarray(fun(w.x), dtype=float), w.x.shape)
        return tv[0] * v[0] + tv[1] * v[1]

    return skfem.asm(form, fb)


def pressure_load(basis_or_mesh: Any, facets: Any,
                  pressure: float | Callable[[np.ndarray], Any], *,
                  intorder: int | None = None) -> np.ndarray:
    """Load vector of a normal pressure ``t = -p n`` on facets.

    ``n`` is the facet normal scikit-fem reports for the facet basis (the
    outward normal on the boundary). ``pressure`` is a number or a callable of
    ``x`` (2, nfacets, nqp). See :func:`traction_load` for the arguments.
    """
    mesh, elem = _mesh_and_element(basis_or_mesh)
    deg = int(getattr(elem, "maxdeg", 2))
    if callable(pressure):
        fun = pressure
        order = deg + 4 if intorder is None else int(intorder)
    else:
        p0 = float(np.asarray(pressure, dtype=float))
        fun = None
        order = deg if intorder is None else int(intorder)
    fb = _facet_basis(basis_or_mesh, facets, order)
    if fb.nelems == 0:
        return np.zeros(fb.N)

    @skfem.LinearForm
    def form(v, w):
        p = p0 if fun is None else np.asarray(fun(w.x), dtype=float)
        n = w.n
        return -p * (n[0] * v[0] + n[1] * v[1])

    return skfem.asm(form, fb)


def point_load(basis: skfem.CellBasis, x: Any, force: Any, *,
               tol: float | None = None) -> np.ndarray:
    """Load vector of concentrated forces at mesh vertices.

    Parameters
    ----------
    basis : skfem.CellBasis
        Interleaved 2D vector Lagrange basis.
    x : array_like
        Point(s), shape (2,) or (2, npts); each must coincide with a mesh
        vertex (a P2 vertex shape function is 1 there and the others vanish).
    force : array_like
        Force(s), shape (2,) or (2, npts).
    tol : float, optional
        Allowed distance to the vertex; default ``1e-9`` times the mesh size.

    Returns
    -------
    ndarray
        ``(N,)`` load vector.
    """
    mesh = basis.mesh
    x = np.asarray(x, dtype=float).reshape(2, -1)
    F = np.broadcast_to(np.asarray(force, dtype=float).reshape(2, -1), x.shape)
    d2 = ((mesh.p[:, :, None] - x[:, None, :]) ** 2).sum(axis=0)  # (nverts, npts)
    v = np.argmin(d2, axis=0)
    size = float(np.ptp(mesh.p, axis=1).max())
    tol = 1e-9 * size if tol is None else float(tol)
    if np.any(np.sqrt(d2[v, np.arange(x.shape[1])]) > tol):
        raise GeometryError("point_load: a point is not at a mesh vertex")
    f = np.zeros(basis.N)
    nd = basis.nodal_dofs                               # (2, nverts) for P2 vector
    np.add.at(f, nd[0, v], F[0])
    np.add.at(f, nd[1, v], F[1])
    return f


# ----------------------------------------------------------------------------
# DOFs, Dirichlet conditions, reactions
# ----------------------------------------------------------------------------
def boundary_dofs(basis: skfem.CellBasis, facets: Any = None,
                  component: int | None = None) -> np.ndarray:
    """DOFs on facets, optionally of one displacement component.

    Parameters
    ----------
    basis : skfem.CellBasis
        Vector basis.
    facets : array_like, str or callable, optional
        Facet indices, a name in ``mesh.boundaries``, a callable on facet
        midpoints, or ``None`` for the whole boundary.
    component : {0, 1, None}
        0 for x (``"u^1"``), 1 for y (``"u^2"``), ``None`` for both.

    Returns
    -------
    ndarray
        Sorted unique DOF indices (vertex and edge DOFs).
    """
    if component not in (None, 0, 1):
        raise ParameterError("component", component, "0 (x), 1 (y) or None")
    f = basis.mesh.boundary_facets() if facets is None else _facets(basis.mesh, facets)
    dofs = basis.get_dofs(f)
    if component is None:
        return np.unique(dofs.flatten())
    return np.unique(dofs.all(_COMPONENT_NAMES[component]))


def _index_array(key: str, idx: Any, N: int) -> np.ndarray:
    a = np.asarray(idx if idx is not None else [], dtype=np.int64).ravel()
    if a.size and (a.min() < 0 or a.max() >= N):
        raise ParameterError(key, f"indices in [{a.min()}, {a.max()}]", f"indices in [0, {N})")
    return a


class CondensedSolver:
    """Factorised system with Dirichlet DOFs eliminated, reusable for new loads.

    Attributes
    ----------
    free, fixed : ndarray
        Free and prescribed DOF indices.
    factorization : Factorization
        Factorisation of ``K[free][:, free]``.
    """

    def __init__(self, K: sp.spmatrix, fixed: np.ndarray, backend: str | None,
                 symmetric: bool = True):
        K = sp.csr_matrix(K)
        self.N = K.shape[0]
        self.fixed = np.unique(fixed)
        mask = np.ones(self.N, dtype=bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)
        rows = K[self.free]
        K_II = rows[:, self.free]
        self._K_ID = rows[:, self.fixed]
        del rows
        self.factorization: Factorization = factorize(K_II.tocsr(), backend=backend,
                                                      symmetric=symmetric)

    @property
    def backend(self) -> str:
        return self.factorization.backend

    @property
    def info(self) -> dict:
        return self.factorization.info

    def solve(self, f: np.ndarray, fixed_values: Any = 0.0) -> np.ndarray:
        """Full displacement(s) for load(s) ``f`` (N,) or (N, k) and prescribed values.

        ``fixed_values`` is a scalar, ``(nfixed,)`` array (matching the sorted
        ``fixed`` DOFs) or ``(nfixed, k)``.
        """
        f = np.asarray(f, dtype=float)
        if f.shape[0] != self.N or f.ndim not in (1, 2):
            raise ParameterError("f", f"array of shape {f.shape}",
                                 f"shape ({self.N},) or ({self.N}, k)")
        shape_D = (self.fixed.size,) + f.shape[1:]
        uD = np.asarray(fixed_values, dtype=float)
        if uD.ndim == 0:
            uD = np.full(shape_D, float(uD))
        elif uD.shape == (self.fixed.size,) and f.ndim == 2:
            uD = np.repeat(uD[:, None], f.shape[1], axis=1)
        elif uD.shape != shape_D:
            raise ParameterError("fixed_values", f"array of shape {uD.shape}",
                                 f"a scalar or shape {shape_D} (sorted unique fixed DOFs)")
        rhs = f[self.free] - (self._K_ID @ uD if self.fixed.size else 0.0)
        u = np.empty(f.shape)
        u[self.free] = self.factorization.solve(rhs)
        u[self.fixed] = uD
        return u


def solve_linear(K: sp.spmatrix, f: np.ndarray, fixed_dofs: Any = None,
                 fixed_values: Any = 0.0, backend: str | None = "auto", *,
                 symmetric: bool = True) -> tuple[np.ndarray, CondensedSolver]:
    """Solve ``K u = f`` with prescribed DOFs ``u[fixed_dofs] = fixed_values``.

    Parameters
    ----------
    K : sparse matrix
        ``(N, N)`` system matrix.
    f : ndarray
        ``(N,)`` or ``(N, k)`` load(s); the entries at fixed DOFs are ignored.
    fixed_dofs : array_like of int, optional
        Prescribed DOFs (duplicates allowed; they are sorted and made unique).
    fixed_values : float or array_like
        A scalar, or one value per entry of ``fixed_dofs`` (in the given
        order; for duplicates the last value wins).
    backend : str, optional
        Solver back-end (see :func:`crackkit.solvers.linear.factorize`).
    symmetric : bool
        Whether ``K`` is symmetric.

    Returns
    -------
    u : ndarray
        Full solution, same shape as ``f``.
    solver : CondensedSolver
        Holds the factorisation; ``solver.solve(f2, fixed_values2)`` reuses it.

    Raises
    ------
    SolverError
        If the condensed matrix is singular (e.g. insufficient supports).
    """
    N = K.shape[0]
    fixed = _index_array("fixed_dofs", fixed_dofs, N)
    f = np.asarray(f, dtype=float)
    if np.ndim(fixed_values) == 0:
        vals: Any = float(fixed_values)
    else:
        v = np.asarray(fixed_values, dtype=float)
        if v.shape[0] != fixed.size:
            raise ParameterError("fixed_values", f"array of shape {v.shape}",
                                 f"a scalar or {fixed.size} values (one per fixed DOF)")
        full = np.zeros((N,) + v.shape[1:])
        full[fixed] = v
        vals = full[np.unique(fixed)]
    solver = CondensedSolver(K, fixed, backend, symmetric=symmetric)
    return solver.solve(f, vals), solver


def reactions(K: sp.spmatrix, u: np.ndarray, f: np.ndarray | None = None,
              dofs: Any = None) -> np.ndarray:
    """Reaction forces ``r = K u - f`` at ``dofs`` (all DOFs if ``None``).

    Summing the result over the x (y) DOFs of a support gives its resultant.
    """
    r = K @ np.asarray(u, dtype=float)
    if f is not None:
        r = r - np.asarray(f, dtype=float)
    if dofs is None:
        return r
    return r[_index_array("dofs", dofs, K.shape[0])]
