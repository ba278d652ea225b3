"""Isotropic linear elasticity in plane strain or plane stress."""
from __future__ import annotations

import numpy as np

from ..validate import choice, number, poisson
from .moduli import elastic_moduli


class LinearElastic:
    """Isotropic, small-strain linear elastic material in 2D.

    Parameters
    ----------
    E : float
        Young's modulus (user's units), > 0.
    nu : float
        Poisson's ratio, -1 < nu < 0.5.
    plane : {"strain", "stress"}
        Plane strain or plane stress.

    Notes
    -----
    Kolosov's constant is ``kappa = 3 - 4 nu`` (plane strain) or
    ``(3 - nu) / (1 + nu)`` (plane stress); the effective modulus is
    ``E' = E / (1 - nu^2)`` (plane strain) or ``E`` (plane stress), so that
    ``G = (K_I^2 + K_II^2) / E'``.
    """

    name = "linear-elastic"
    kinematics = "small"
    history: tuple[str, ...] = ()

    def __init__(self, E: float = 1.0, nu: float = 0.3, plane: str = "strain"):
        self.E = number("E", E, gt=0.0)
        self.nu = poisson("nu", nu)
        self.plane = choice("plane", plane, ("strain", "stress"))

    # -- elastic constants -----------------------------------------------------
    @property
    def mu(self) -> float:
        """Shear modulus."""
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lam(self) -> float:
        """First Lamé parameter of the 2D law (plane-stress corrected)."""
        E, nu = self.E, self.nu
        lam = E * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))
        if self.plane == "stress":
            lam = 2.0 * lam * self.mu / (lam + 2.0 * self.mu)
        return lam

    @property
    def bulk(self) -> float:
        """3D bulk modulus K = E / (3 (1 - 2 nu))."""
        return self.E / (3.0 * (1.0 - 2.0 * self.nu))

    @property
    def kappa(self) -> float:
        """Kolosov's constant."""
        nu = self.nu
        return 3.0 - 4.0 * nu if self.plane == "strain" else (3.0 - nu) / (1.0 + nu)

    @property
    def E_prime(self) -> float:
        """Effective modulus in ``G = K^2 / E'``."""
        return self.E / (1.0 - self.nu**2) if self.plane == "strain" else self.E

    @property
    def volumetric_modulus(self) -> float:
        """Modulus of the volumetric split used by the mixed u-p formulation.

        The 3D bulk modulus ``K`` in plane strain (where ``tr eps`` is the
        volume change); ``lam + mu`` (the 2D bulk modulus of the reduced law)
        in plane stress.
        """
        return self.bulk if self.plane == "strain" else self.lam + self.mu

    @classmethod
    def from_moduli(cls, mu: float, K: float, plane: str = "strain") -> "LinearElastic":
        """Build from the shear modulus ``mu`` and the 3D bulk modulus ``K``."""
        E, nu, _, _ = elastic_moduli(mu=mu, K=K)
        return cls(E=E, nu=nu, plane=plane)

    def linearized(self) -> "LinearElastic":
        """The small-strain elastic material this one reduces to (itself)."""
        return self

    # -- constitutive law, vectorised over trailing axes -------------------------
    def stress(self, eps: np.ndarray) -> np.ndarray:
        """Cauchy stress ``sigma = lam tr(eps) I + 2 mu eps``; ``eps`` shaped (2, 2, ...)."""
        tr = eps[0, 0] + eps[1, 1]
        sig = 2.0 * self.mu * eps
        sig[0, 0] = sig[0, 0] + self.lam * tr
        sig[1, 1] = sig[1, 1] + self.lam * tr
        return sig

    def tangent(self, eps: np.ndarray | None = None) -> np.ndarray:
        """Elasticity tensor C_ijkl (2, 2, 2, 2), constant."""
        I = np.eye(2)
        return (self.lam * np.einsum("ij,kl->ijkl", I, I)
                + self.mu * (np.einsum("ik,jl->ijkl", I, I) + np.einsum("il,jk->ijkl", I, I)))

    def energy_density(self, eps: np.ndarray) -> np.ndarray:
        """Strain energy density ``0.5 sigma : eps`` (the out-of-plane part vanishes)."""
        return 0.5 * np.einsum("ij...,ij...->...", self.stress(eps), eps)

    def strain_from_stress(self, sxx, syy, sxy):
        """In-plane strains (exx, eyy, exy) from in-plane stresses."""
        E, nu = self.E, self.nu
        if self.plane == "strain":
            exx = ((1 - nu**2) * sxx - nu * (1 + nu) * syy) / E
            eyy = ((1 - nu**2) * syy - nu * (1 + nu) * sxx) / E
        else:
            exx = (sxx - nu * syy) / E
            eyy = (syy - nu * sxx) / E
        exy = sxy / (2.0 * self.mu)
        return exx, eyy, exy

    def __repr__(self) -> str:
        return f"LinearElastic(E={self.E:g}, nu={self.nu:g}, plane={self.plane!r})"
