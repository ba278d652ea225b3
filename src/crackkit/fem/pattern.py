"""The sparsity pattern of a vector P1/P2 stiffness and the scatter of element blocks into it.

:class:`_Pattern` is computed once per DOF numbering (``basis.element_dofs``) and cached by
:class:`crackkit.fem.elasticity.ElasticityAssembler`, so re-assembling with new moduli only
recomputes values: the element blocks are summed per node pair with ``np.bincount`` and gathered
into the CSR ``data`` of the full matrix or of its upper triangle (what PARDISO's symmetric types
read).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import ParameterError

__all__ = ["_Pattern", "_is_interleaved"]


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
