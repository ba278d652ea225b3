"""Built-in hyperelastic materials (plane strain, ``F33 = 1``).

All three reduce, at infinitesimal strain, to isotropic linear elasticity with
the same ``E`` and ``nu`` (``mu = E / (2 (1 + nu))``, ``K = E / (3 (1 - 2 nu))``,
``lam = K - 2 mu / 3``); :meth:`linearized` returns that material.

``saint-venant-kirchhoff``
    ``W = lam/2 (tr E)^2 + mu E:E`` with the Green-Lagrange strain
    ``E = (C - I) / 2``; ``S = lam tr(E) I + 2 mu E``, ``P = F S``.
    Fine for large rotations with small strains; it softens (and loses
    ellipticity) in strong compression.
``neo-hookean``
    The compressible neo-Hookean law of Bonet & Wood (Nonlinear Continuum
    Mechanics for Finite Element Analysis, 2nd ed., 2008, eq. 6.27):
    ``W = mu/2 (I1 - 3) - mu ln J + lam/2 (ln J)^2`` with ``I1 = tr C + 1``
    in plane strain, so ``P = mu (F - F^{-T}) + lam ln(J) F^{-T}``.
``neo-hookean-incompressible``
    The nearly incompressible neo-Hookean law with the isochoric/volumetric
    split (Simo & Taylor 1991; de Souza Neto, Perić & Owen 2008, §13.5):
    ``W = mu/2 (J^{-2/3} I1 - 3) + K/2 (J - 1)^2``, ``I1 = tr C + 1``. The
    ``J^{-2/3}`` is the 3D isochoric factor (``J = det F`` since ``F33 = 1``).
    With the mixed formulation its pressure ``p = K (J - 1)`` becomes the
    independent field (see :mod:`crackkit.continuum`). This is the law meant for
    gelatine (``nu ~ 0.475`` and up).
"""
from __future__ import annotations

import numpy as np

from .base import FiniteStrainMaterial, InvariantJMaterial, IDENTITY4, add_scaled, outer2, det2

__all__ = ["SaintVenantKirchhoff", "NeoHookean", "NeoHookeanIncompressible"]


class SaintVenantKirchhoff(FiniteStrainMaterial):
    """Saint Venant-Kirchhoff material: linear ``S(E)`` with finite kinematics.

    Parameters
    ----------
    E, nu : float, optional
        Young's modulus and Poisson's ratio.
    mu, K : float, optional
        Shear and bulk modulus (give either pair).
    """

    name = "saint-venant-kirchhoff"

    def _green(self, F: np.ndarray) -> np.ndarray:
        C = np.einsum("kI...,kJ...->IJ...", F, F)
        C[0, 0] = C[0, 0] - 1.0
        C[1, 1] = C[1, 1] - 1.0
        return 0.5 * C

    def pk2(self, F: np.ndarray) -> np.ndarray:
        """``S = lam tr(E) I + 2 mu E``."""
        E = self._green(F)
        tr = E[0, 0] + E[1, 1]
        S = 2.0 * self.mu * E
        S[0, 0] = S[0, 0] + self.lam * tr
        S[1, 1] = S[1, 1] + self.lam * tr
        return S

    def pk1(self, F: np.ndarray) -> np.ndarray:
        return np.einsum("iK...,KJ...->iJ...", F, self.pk2(F))

    def tangent(self, F: np.ndarray) -> np.ndarray:
        # A_iJkL = d_ik S_JL + lam F_iJ F_kL + mu (F F^T)_ik d_JL + mu F_iL F_kJ
        # summed in this order, the Kronecker deltas adding only their nonzero blocks
        S = self.pk2(F)
        b = np.einsum("iK...,kK...->ik...", F, F)
        FF = outer2(F, F)
        A = self.lam * FF
        for i in range(2):
            A[i, :, i, :] += S
        mb = self.mu * b
        for J in range(2):
            A[:, J, :, J] += mb
        A += self.mu * FF.transpose((0, 3, 2, 1) + tuple(range(4, FF.ndim)))
        return A

    def energy_density(self, F: np.ndarray) -> np.ndarray:
        E = self._green(F)
        tr = E[0, 0] + E[1, 1]
        return 0.5 * self.lam * tr**2 + self.mu * np.einsum("ij...,ij...->...", E, E)


class NeoHookean(InvariantJMaterial):
    """Compressible neo-Hookean material (Bonet & Wood).

    ``W = mu/2 (I1 - 3) - mu ln J + lam/2 (ln J)^2``, ``I1 = F:F + 1``.

    Parameters
    ----------
    E, nu : float, optional
        Small-strain Young's modulus and Poisson's ratio.
    mu, K : float, optional
        Small-strain shear and bulk modulus (give either pair); ``lam = K - 2 mu/3``.
    """

    name = "neo-hookean"

    def f(self, J):
        lnJ = np.log(J)
        mu, lam = self.mu, self.lam
        f0 = -mu - mu * lnJ + 0.5 * lam * lnJ**2
        f1 = (-mu + lam * lnJ) / J
        f2 = (mu + lam * (1.0 - lnJ)) / J**2
        return f0, f1, f2

    def g(self, J):
        half = 0.5 * self.mu
        return half + 0.0 * J, 0.0 * J, 0.0 * J

    def volume_strain(self, J):
        """``ln J`` and its derivatives: ``K/2 (ln J)^2`` carries this law's bulk stiffness."""
        return np.log(J), 1.0 / J, -1.0 / J**2

    def pk1(self, F: np.ndarray) -> np.ndarray:
        # closed form, cheaper than the generic one: P = mu (F - F^-T) + lam ln J F^-T
        J = det2(F)
        FinvT = np.array([[F[1, 1], -F[1, 0]], [-F[0, 1], F[0, 0]]]) / J
        return self.mu * (F - FinvT) + self.lam * np.log(J) * FinvT

    def tangent(self, F: np.ndarray) -> np.ndarray:
        # A = mu I + lam F^-T(x)F^-T + (mu - lam ln J) F^-1_Li F^-1_Jk
        # (F^-T_iL F^-T_kJ is the outer product with J and L swapped)
        J = det2(F)
        FinvT = np.array([[F[1, 1], -F[1, 0]], [-F[0, 1], F[0, 0]]]) / J
        O = outer2(FinvT, FinvT)
        A = add_scaled(self.lam * O, self.mu, IDENTITY4)
        A += (self.mu - self.lam * np.log(J)) * O.transpose((0, 3, 2, 1) + tuple(range(4, O.ndim)))
        return A


class NeoHookeanIncompressible(InvariantJMaterial):
    """Nearly incompressible neo-Hookean material with a volumetric split.

    ``W = mu/2 (J^{-2/3} I1 - 3) + K/2 (J - 1)^2``, ``I1 = F:F + 1``.

    Parameters
    ----------
    E, nu : float, optional
        Small-strain Young's modulus and Poisson's ratio.
    mu, K : float, optional
        Shear and bulk modulus (give either pair).
    """

    name = "neo-hookean-incompressible"

    def f(self, J):
        mu, K = self.mu, self.K
        a = J ** (-2.0 / 3.0)
        f0 = 0.5 * mu * a - 1.5 * mu + 0.5 * K * (J - 1.0) ** 2
        f1 = -mu / 3.0 * a / J + K * (J - 1.0)
        f2 = 5.0 * mu / 9.0 * a / J**2 + K
        return f0, f1, f2

    def g(self, J):
        mu = self.mu
        a = J ** (-2.0 / 3.0)
        return 0.5 * mu * a, -mu / 3.0 * a / J, 5.0 * mu / 9.0 * a / J**2
