"""Finite-element fields for output and for criteria that read the tip's neighbourhood."""
from __future__ import annotations

import math

import numpy as np
import skfem

from ..materials.base import volumetric_modulus


def nodal_stress(basis: skfem.Basis, u: np.ndarray, material, pressure: np.ndarray | None = None) -> np.ndarray:
    """Vertex stresses (sxx, syy, sxy), area-weighted averages of the adjacent elements.

    Crack faces keep their sides apart because their nodes are duplicated.
    With ``pressure`` (vertex values of a mixed u-p solution) the volumetric
    part comes from it, ``sigma(eps) + (p - K tr eps) I``, as in the SIFs.
    """
    mesh = basis.mesh
    g = basis.interpolate(u).grad
    eps = 0.5 * (g + np.swapaxes(g, 0, 1))
    sig = material.stress(eps)
    if pressure is not None:
        pq = skfem.Basis(mesh, skfem.ElementTriP1(), quadrature=basis.quadrature).interpolate(pressure)
        corr = np.asarray(pq) - volumetric_modulus(material) * (eps[0, 0] + eps[1, 1])
        sig = sig.copy()
        sig[0, 0] = sig[0, 0] + corr
        sig[1, 1] = sig[1, 1] + corr
    dx = basis.dx
    area = dx.sum(axis=1)
    mean = np.array([(sig[0, 0] * dx).sum(1), (sig[1, 1] * dx).sum(1), (sig[0, 1] * dx).sum(1)]) / area
    n = mesh.p.shape[1]
    t = mesh.t
    w = np.bincount(t.ravel(), weights=np.tile(area, 3), minlength=n)
    out = np.empty((3, n))
    for k in range(3):
        out[k] = np.bincount(t.ravel(), weights=np.tile(area * mean[k], 3), minlength=n) / np.maximum(w, 1e-300)
    return out


def vertex_displacement(basis: skfem.Basis, u: np.ndarray) -> np.ndarray:
    """Displacement at the mesh vertices, (2, n)."""
    return u[basis.nodal_dofs]


class FESampler:
    """Samples a finite-element stress field around a tip, in the tip frame.

    Parameters
    ----------
    mesh : skfem.MeshTri1
    stress : ndarray, (3, n)
        Vertex stresses (sxx, syy, sxy), global frame.
    position : array_like
        Tip position.
    direction : float
        Forward direction of the crack (rad).

    Points outside the body give NaN.
    """

    def __init__(self, mesh: skfem.MeshTri1, stress: np.ndarray, position, direction: float):
        self.mesh = mesh
        self.nodal = stress
        self.position = np.asarray(position, float)
        self.direction = float(direction)
        self._finder = mesh.element_finder()

    def stress(self, r, theta):
        r = np.asarray(r, float)
        theta = np.asarray(theta, float)
        shape = np.broadcast(r, theta).shape
        r, theta = np.broadcast_to(r, shape).ravel(), np.broadcast_to(theta, shape).ravel()
        phi = self.direction + theta
        x = self.position[0] + r * np.cos(phi)
        y = self.position[1] + r * np.sin(phi)
        out = np.full((3, x.size), np.nan)
        try:
            el = self._finder(x, y)
            ok = np.ones(x.size, bool)
        except ValueError:
            el = np.zeros(x.size, int)
            ok = np.zeros(x.size, bool)
            for i in range(x.size):  # slow path only when some points fall outside
                try:
                    el[i] = self._finder(x[i:i + 1], y[i:i + 1])[0]
                    ok[i] = True
                except ValueError:
                    pass
        p = self.mesh.p[:, self.mesh.t[:, el[ok]]]  # (2, 3, m)
        a, b, c = p[:, 0], p[:, 1], p[:, 2]
        det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
        l1 = ((x[ok] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (y[ok] - a[1])) / det
        l2 = ((b[0] - a[0]) * (y[ok] - a[1]) - (x[ok] - a[0]) * (b[1] - a[1])) / det
        lam = np.array([1 - l1 - l2, l1, l2])
        vals = self.nodal[:, self.mesh.t[:, el[ok]]]  # (3, 3, m)
        out[:, ok] = np.einsum("kvm,vm->km", vals, lam)
        sxx, syy, sxy = out
        c, s = math.cos(self.direction), math.sin(self.direction)
        lxx = c * c * sxx + s * s * syy + 2 * c * s * sxy
        lyy = s * s * sxx + c * c * syy - 2 * c * s * sxy
        lxy = (syy - sxx) * c * s + sxy * (c * c - s * s)
        return lxx.reshape(shape), lyy.reshape(shape), lxy.reshape(shape)
