"""Finite-element fields for output and for criteria that read the tip's neighbourhood.

Vertex fields (area-weighted averages of the adjacent elements: :func:`nodal_stress`,
:func:`nodal_gradient`) and their samplers around a tip, in the tip frame:
:class:`FESampler` (a small-strain stress) and :class:`FiniteStrainSampler` (the
deformation gradient of a finite-strain solution: Cauchy stress and the energy
density ``W(F)`` of its material).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import skfem

from ..materials.base import cofactor2, det2, volumetric_modulus


def volume_strain(material: Any, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mixed form's volume strain ``g(J)`` and ``g'(J)`` at ``F`` (``J - 1`` and 1 by default)."""
    vs = getattr(material, "volume_strain", None)
    J = det2(F)
    if vs is None:
        return J - 1.0, np.ones_like(J)
    g0, g1, _ = vs(J)
    return np.broadcast_to(g0, J.shape), np.broadcast_to(g1, J.shape)


def cauchy_stress(material: Any, F: np.ndarray, pressure: np.ndarray | None = None,
                  K: float | None = None) -> np.ndarray:
    """Cauchy stress ``P F^T / J`` (2, 2, ...) of ``material`` at ``F`` (2, 2, ...).

    A mixed u-p body (``pressure`` given, bulk modulus ``K``) adds ``(p - K g) g'(J) cof F`` to ``P``.
    """
    P = np.asarray(material.pk1(F), float)
    if pressure is not None:
        g, g1 = volume_strain(material, F)
        P = P + (np.asarray(pressure, float) - K * g) * g1 * cofactor2(F)
    return np.einsum("iJ...,kJ...->ik...", P, F) / det2(F)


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
    return _vertex_average(basis, np.array([sig[0, 0], sig[1, 1], sig[0, 1]]))


def _vertex_average(basis: skfem.Basis, values: np.ndarray) -> np.ndarray:
    """Vertex values (k, n) of quadrature-point fields (k, nel, nqp): area-weighted element means."""
    mesh = basis.mesh
    dx = basis.dx
    area = dx.sum(axis=1)
    mean = (values * dx).sum(axis=-1) / area
    n = mesh.p.shape[1]
    t = mesh.t
    w = np.bincount(t.ravel(), weights=np.tile(area, 3), minlength=n)
    out = np.empty((values.shape[0], n))
    for k in range(values.shape[0]):
        out[k] = np.bincount(t.ravel(), weights=np.tile(area * mean[k], 3), minlength=n) / np.maximum(w, 1e-300)
    return out


def nodal_gradient(basis: skfem.Basis, u: np.ndarray) -> np.ndarray:
    """Vertex displacement gradients ``Grad u`` (2, 2, n), area-weighted averages of the adjacent elements.

    On the reference mesh (total Lagrangian: ``F = I + Grad u``); crack faces
    keep their sides apart, as in :func:`nodal_stress`.
    """
    g = basis.interpolate(u).grad
    return _vertex_average(basis, g.reshape(4, *g.shape[2:])).reshape(2, 2, -1)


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
        return self._to_tip_frame(*self._sample(self.nodal, r, theta))

    def _to_tip_frame(self, sxx, syy, sxy):
        c, s = math.cos(self.direction), math.sin(self.direction)
        lxx = c * c * sxx + s * s * syy + 2 * c * s * sxy
        lyy = s * s * sxx + c * c * syy - 2 * c * s * sxy
        lxy = (syy - sxx) * c * s + sxy * (c * c - s * s)
        return lxx, lyy, lxy

    def _sample(self, nodal: np.ndarray, r, theta) -> np.ndarray:
        """Vertex values ``nodal`` (k, n) interpolated linearly at the polar points, (k, *shape); NaN outside."""
        r = np.asarray(r, float)
        theta = np.asarray(theta, float)
        shape = np.broadcast(r, theta).shape
        r, theta = np.broadcast_to(r, shape).ravel(), np.broadcast_to(theta, shape).ravel()
        phi = self.direction + theta
        x = self.position[0] + r * np.cos(phi)
        y = self.position[1] + r * np.sin(phi)
        out = np.full((nodal.shape[0], x.size), np.nan)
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
        vals = nodal[:, self.mesh.t[:, el[ok]]]  # (k, 3, m)
        out[:, ok] = np.einsum("kvm,vm->km", vals, lam)
        return out.reshape((nodal.shape[0],) + shape)


class FiniteStrainSampler(FESampler):
    """Samples a finite-strain solution around a tip: Cauchy stress and energy density ``W(F)``.

    Total Lagrangian: the points ``(r, theta)`` are taken on the *reference*
    configuration, in the reference tip frame; the vertex displacement gradients
    (:func:`nodal_gradient`) are interpolated linearly there, ``F = I + Grad u``,
    and the body's material evaluated at that ``F``:

    ``energy_density(r, theta)``
        ``W(F)`` per unit reference volume; with a mixed u-p solution (vertex
        pressures ``pressure`` and the split-off modulus ``K``) the mixed density
        ``W(F) - K/2 g^2 + p g - p^2 / (2 K)`` of
        :class:`crackkit.continuum.ContinuumModel`, which is ``W(F)`` where
        ``p = K g(J)``.
    ``stress(r, theta)``
        The **Cauchy** stress ``sigma = P F^T / J`` (with the mixed correction
        ``(p - K g) g'(J) cof F`` in ``P``), its components in the reference tip
        frame (rotated by the crack's reference direction, not by the local
        rotation of the material).
    ``gradient(r, theta)``
        ``Grad u`` (2, 2, *shape), global components.

    Parameters
    ----------
    mesh : skfem.MeshTri1
        Reference mesh.
    grad : ndarray, (2, 2, n)
        Vertex displacement gradients.
    material : FiniteStrainMaterial
        ``energy_density(F)``, ``pk1(F)`` (and ``volume_strain(J)`` for the mixed form).
    position, direction
        The tip and the crack's forward direction (reference configuration).
    pressure : ndarray, (n,), optional
        Vertex pressures of a mixed u-p solution.
    K : float, optional
        The modulus the mixed formulation splits off (required with ``pressure``).

    Points outside the body give NaN.
    """

    def __init__(self, mesh: skfem.MeshTri1, grad: np.ndarray, material: Any, position, direction: float, *,
                 pressure: np.ndarray | None = None, K: float | None = None):
        grad = np.asarray(grad, float)
        nodal = grad.reshape(4, -1)
        if pressure is not None:
            if K is None:
                raise ValueError("K (the split-off bulk modulus) is required with the pressure")
            nodal = np.vstack([nodal, np.asarray(pressure, float)[None]])
        super().__init__(mesh, nodal, position, direction)
        self.material = material
        self.K = None if K is None else float(K)
        self.mixed = pressure is not None

    def _state(self, r, theta):
        v = self._sample(self.nodal, r, theta)
        F = v[:4].reshape((2, 2) + v.shape[1:]).copy()
        H = F.copy()
        F[0, 0] += 1.0
        F[1, 1] += 1.0
        p = v[4] if self.mixed else None
        return H, F, p

    def _volume(self, F: np.ndarray):
        return volume_strain(self.material, F)

    def gradient(self, r, theta) -> np.ndarray:
        """``Grad u`` (2, 2, *shape) at the polar points, global components."""
        return self._state(r, theta)[0]

    def energy_density(self, r, theta) -> np.ndarray:
        """``W(F)`` (mixed: the u-p density) at the polar points, per unit reference volume."""
        _, F, p = self._state(r, theta)
        W = np.asarray(self.material.energy_density(F), float)
        if self.mixed:
            g, _ = self._volume(F)
            W = W - 0.5 * self.K * g**2 + p * g - p**2 / (2.0 * self.K)
        return W

    def cauchy(self, r, theta) -> np.ndarray:
        """Cauchy stress (2, 2, *shape) at the polar points, global components."""
        _, F, p = self._state(r, theta)
        return cauchy_stress(self.material, F, p if self.mixed else None, self.K)

    def stress(self, r, theta):
        s = self.cauchy(r, theta)
        return self._to_tip_frame(s[0, 0], s[1, 1], s[0, 1])
