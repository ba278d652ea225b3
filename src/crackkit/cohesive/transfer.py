"""Carrying a cohesive solution over to a rebuilt mesh.

Two things move when the mesh is rebuilt around a longer path:

* the **displacement** (and the pressure of a mixed body, :func:`interpolate_scalar`),
  interpolated from the old P1/P2 field at every new node. The crack faces are the difficulty: a node of the new mesh on a
  crack face must take the value of *its own side* of the old mesh. Each new
  node is therefore looked up from inside one of its own elements (a probe a
  little way from the node towards that element's centroid): the old element
  found for the probe is on the same side, and the old polynomial of that
  element is then evaluated at the node's exact position (so a node that
  coincides with an old node takes its old value exactly). Nodes of the new
  cohesive segment lie in what was intact material, where the old field is
  continuous;
* the **cohesive history**, interpolated along each crack by arc length
  (:func:`crackkit.cohesive.interface.transfer_state` via
  :meth:`CohesiveInterface.transfer_state_from`), projected on the *new*
  path, which contains the old one whichever end grew. New segments are
  virgin, and since the history variables never decrease and are combined
  by maximum, damage never decreases.
"""
from __future__ import annotations

from typing import Any

import numpy as np
import skfem
from scipy.spatial import cKDTree

__all__ = ["locate", "interpolate_displacement", "interpolate_scalar", "transfer_history"]

#: Barycentric coordinates down to ``-INSIDE_TOL`` count as inside a triangle (round-off on its edges).
INSIDE_TOL = 1e-10


def _barycentric(tri: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Barycentric coordinates (3, n) of points ``x`` (2, n) in triangles ``tri`` (2, 3, n)."""
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    l1 = ((x[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (x[1] - a[1])) / det
    l2 = ((b[0] - a[0]) * (x[1] - a[1]) - (x[0] - a[0]) * (b[1] - a[1])) / det
    return np.array([1.0 - l1 - l2, l1, l2])


def locate(mesh: skfem.MeshTri1, x: np.ndarray, k: int = 12) -> np.ndarray:
    """Element of ``mesh`` containing each point of ``x`` (2, n): the most-inside of the nearest by centroid.

    The ``k`` elements of nearest centroid are tried first; a point that none of them contains
    (a slim element next to small ones: its centroid can be farther than a dozen others, and the
    least-outside candidate may then lie across a crack) is tried against four times as many,
    up to every element. Points outside the mesh get the element they are least outside of.
    """
    x = np.asarray(x, dtype=float)
    cen = mesh.p[:, mesh.t].mean(axis=1)
    tree = cKDTree(cen.T)
    found = np.empty(x.shape[1], dtype=np.int64)
    todo = np.arange(x.shape[1])
    while todo.size:
        kk = min(k, cen.shape[1])
        _, cand = tree.query(x[:, todo].T, k=kk)
        cand = cand.reshape(todo.size, kk)
        score = np.empty(cand.shape)
        for j in range(kk):  # loop over candidates, vectorised over points
            lam = _barycentric(mesh.p[:, mesh.t[:, cand[:, j]]], x[:, todo])
            score[:, j] = lam.min(axis=0)
        best = np.argmax(score, axis=1)
        found[todo] = cand[np.arange(todo.size), best]
        if kk >= cen.shape[1]:
            break
        todo = todo[score[np.arange(todo.size), best] < -INSIDE_TOL]
        k = 4 * kk
    return found


def _scalar(basis: skfem.Basis) -> tuple[Any, np.ndarray]:
    """The scalar element of a vector basis and the element-to-scalar-node map (nloc, nelems)."""
    inner = getattr(basis.elem, "elem", None)
    ed = np.asarray(basis.element_dofs)
    if inner is None or ed.shape[0] % 2:
        raise ValueError("expected an ElementVector of a scalar Lagrange element")
    sd = ed[0::2]
    if not (np.all(sd % 2 == 0) and np.array_equal(ed[1::2], sd + 1)):
        raise ValueError("expected interleaved vector DOFs (2 s, 2 s + 1)")
    return inner, sd // 2


def _interpolate_nodes(old_elem: Any, old_sd: np.ndarray, old_mesh: Any, new_sd: np.ndarray, new_mesh: Any,
                       new_locs: np.ndarray, fields: np.ndarray, probe: float) -> tuple[np.ndarray, np.ndarray]:
    """Old nodal ``fields`` (nf, n_old) evaluated at the new nodes, each looked up from its own side.

    ``old_sd``/``new_sd``: element-to-node maps (nloc, nelems) of the scalar element; ``new_locs``
    (2, n_new) the new nodes' positions. Returns ``(nodes, values (nf, len(nodes)))``.
    """
    flat = new_sd.ravel()
    _, first = np.unique(flat, return_index=True)
    ne = new_sd.shape[1]
    e_new = first % ne
    nodes = flat[first]
    loc = new_locs[:, nodes]
    cen = new_mesh.p[:, new_mesh.t[:, e_new]].mean(axis=1)
    x_probe = loc + probe * (cen - loc)
    e_old = locate(old_mesh, x_probe)
    lam = _barycentric(old_mesh.p[:, old_mesh.t[:, e_old]], loc)
    X = lam[1:]  # reference coordinates of the node in the old element
    vals = np.zeros((fields.shape[0], nodes.size))
    for i in range(old_sd.shape[0]):  # local basis functions (6 for P2): vectorised over the nodes
        phi = np.asarray(old_elem.lbasis(X, i)[0]).ravel()
        vals += phi * fields[:, old_sd[i, e_old]]
    return nodes, vals


def interpolate_displacement(old_basis: skfem.Basis, u_old: np.ndarray, new_basis: skfem.Basis,
                             probe: float = 1e-4) -> np.ndarray:
    """The old vector field at the nodes of the new basis, each node looked up from its own side.

    Parameters
    ----------
    old_basis, new_basis : skfem.Basis
        ``ElementVector`` P1 or P2 bases on the old and the new mesh (straight triangles).
    u_old : ndarray
        Old DOF vector.
    probe : float
        Relative distance of the probe point from the node towards the centroid
        of the node's element.

    Returns
    -------
    ndarray
        New DOF vector.
    """
    u_old = np.asarray(u_old, dtype=float)
    old_elem, old_sd = _scalar(old_basis)
    _, new_sd = _scalar(new_basis)
    nodes, vals = _interpolate_nodes(old_elem, old_sd, old_basis.mesh, new_sd, new_basis.mesh,
                                     np.asarray(new_basis.doflocs)[:, 0::2], np.vstack([u_old[0::2], u_old[1::2]]),
                                     probe)
    u_new = np.zeros(new_basis.N)
    u_new[2 * nodes] = vals[0]
    u_new[2 * nodes + 1] = vals[1]
    return u_new


def interpolate_scalar(old_basis: skfem.Basis, p_old: np.ndarray, new_basis: skfem.Basis,
                       probe: float = 1e-4) -> np.ndarray:
    """The old scalar field (the pressure of a mixed body, say) at the nodes of the new basis, side by side.

    The counterpart of :func:`interpolate_displacement` for a scalar Lagrange basis (P1 or P2):
    each new node is looked up from inside one of its own elements, so the two faces of a crack
    keep their own values (the pressure jumps across an open crack).

    Parameters
    ----------
    old_basis, new_basis : skfem.Basis
        Scalar P1 or P2 bases on the old and the new mesh (straight triangles).
    p_old : ndarray
        Old DOF vector.
    probe : float
        As in :func:`interpolate_displacement`.

    Returns
    -------
    ndarray
        New DOF vector.
    """
    p_old = np.asarray(p_old, dtype=float)
    nodes, vals = _interpolate_nodes(old_basis.elem, np.asarray(old_basis.element_dofs), old_basis.mesh,
                                     np.asarray(new_basis.element_dofs), new_basis.mesh,
                                     np.asarray(new_basis.doflocs), p_old[None, :], probe)
    p_new = np.zeros(new_basis.N)
    p_new[nodes] = vals[0]
    return p_new


def transfer_history(old_model: Any, new_model: Any, method: str = "linear") -> tuple:
    """Cohesive histories of ``new_model``'s interfaces carried over from ``old_model``'s.

    Crack ``i`` of the new model takes the history of crack ``i`` of the old
    one by arc length along the new path (see the module documentation);
    cracks without an old interface start virgin. The result is not
    committed.
    """
    out = []
    for i, ci in enumerate(new_model.interfaces):
        if ci is None:
            out.append({})
            continue
        old = old_model.interfaces[i] if i < len(old_model.interfaces) else None
        if old is None:
            out.append(ci.law.initial_state((ci.nseg, ci.nqp)))
            continue
        path = new_model.cmesh.cracks[i].points.T
        out.append(ci.transfer_state_from(old, method=method, path=path))
    return tuple(out)
