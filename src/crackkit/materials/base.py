"""What a material is: the interface the continuum solvers call, and helpers to write one.

A material is a class with a ``name`` that the material registry knows, built
from keyword parameters. It is evaluated **vectorised over all quadrature
points at once**: every kinematic argument is an array shaped ``(2, 2, ...)``
(in scikit-fem's layout ``(2, 2, nel, nqp)``), and results keep the trailing
axes. The 2D problems are plane strain (the out-of-plane stretch is 1) unless
a small-strain material says ``plane = "stress"``.

Every material declares

``name`` : str
    Registry name (``"neo-hookean"``).
``kinematics`` : ``"small"`` or ``"finite"``
    What its constitutive functions take: the small strain ``eps`` (symmetric
    part of the displacement gradient) or the deformation gradient ``F``.
``history`` : tuple of str
    Names of internal (history) variables; empty for elastic materials.

and provides, with ``X`` the kinematic variable (``eps`` or ``F``):

``stress(X)`` -> ``(2, 2, ...)``
    The stress work-conjugate to ``X``: Cauchy stress for small strain, the
    first Piola-Kirchhoff stress ``P = dW/dF`` for finite strain.
``tangent(X)`` -> ``(2, 2, 2, 2, ...)`` (or a constant ``(2, 2, 2, 2)``)
    The consistent tangent ``d stress / d X``: the elasticity tensor
    ``C_ijkl`` or ``A_iJkL = dP_iJ / dF_kL``.
``energy_density(X)`` -> ``(...)``
    Strain energy per unit reference volume.
``linearized()`` -> :class:`~crackkit.materials.linear_elastic.LinearElastic`
    The small-strain material this one reduces to (the stress intensity
    factors and the fracture criteria work with it).
``bulk`` : float
    The bulk modulus ``K`` of the small-strain limit. The mixed
    displacement-pressure formulation of :mod:`crackkit.continuum` uses it to
    split off the volumetric part (see :func:`volumetric_modulus`).
``volume_strain(J)`` (optional, finite strain) -> ``(g, g', g'')``
    The function of ``J`` whose ``K/2 g^2`` is the law's volumetric energy;
    default ``J - 1``.

Finite-strain materials also give ``pk1(F)`` (the same as ``stress``) and
``cauchy(F)``. Deriving from :class:`FiniteStrainMaterial` gives the moduli
handling ((E, nu) or (mu, K)), ``linearized``, ``cauchy`` and the validation;
deriving from :class:`InvariantJMaterial` reduces a law of the form
``W = f(J) + g(J) F:F`` (all the neo-Hookean and Mooney-Rivlin laws in plane
strain) to six scalar functions.
"""
from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import ParameterError, RegistrationError
from .linear_elastic import LinearElastic
from .moduli import elastic_moduli

__all__ = [
    "Material",
    "FiniteStrainMaterial",
    "InvariantJMaterial",
    "elastic_moduli",
    "check_material",
    "volumetric_modulus",
    "det2",
    "outer2",
    "add_scaled",
    "cofactor2",
    "inverse_transpose2",
    "D2J",
    "IDENTITY4",
]


@runtime_checkable
class Material(Protocol):
    """Structural type of a material (see the module docstring)."""

    name: str
    kinematics: str
    history: tuple[str, ...]

    def stress(self, X: np.ndarray) -> np.ndarray: ...

    def tangent(self, X: np.ndarray) -> np.ndarray: ...

    def energy_density(self, X: np.ndarray) -> np.ndarray: ...

    def linearized(self) -> LinearElastic: ...


# -- 2x2 kinematics, vectorised over trailing axes ------------------------------
_EPS2 = np.array([[0.0, 1.0], [-1.0, 0.0]])

#: Second derivative of ``J = det F`` (2D): ``d^2 J / dF_iJ dF_kL = e_ik e_JL``.
D2J: np.ndarray = np.einsum("ik,JL->iJkL", _EPS2, _EPS2)

#: ``delta_ik delta_JL``: the derivative of ``F`` with respect to itself.
IDENTITY4: np.ndarray = np.einsum("ik,JL->iJkL", np.eye(2), np.eye(2))


def det2(F: np.ndarray) -> np.ndarray:
    """Determinant of a stack of 2x2 matrices shaped ``(2, 2, ...)``."""
    return F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]


def cofactor2(F: np.ndarray) -> np.ndarray:
    """Cofactor ``dJ/dF = J F^{-T}`` of a stack of 2x2 matrices."""
    return np.array([[F[1, 1], -F[1, 0]], [-F[0, 1], F[0, 0]]])


def inverse_transpose2(F: np.ndarray) -> np.ndarray:
    """``F^{-T}`` of a stack of 2x2 matrices."""
    return cofactor2(F) / det2(F)


def outer2(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A_ij B_kl`` of two stacks of 2x2 matrices (a broadcast product, no einsum)."""
    return A[:, :, None, None] * B[None, None]


def add_scaled(T: np.ndarray, c: np.ndarray | float, D: np.ndarray) -> np.ndarray:
    """``T += c D`` in place; a constant ``D`` (trailing axes of length 1) adds only its nonzeros.

    Adding the zero entries of ``c D`` would leave ``T`` unchanged, so the
    result is the same as the dense update.
    """
    if all(n == 1 for n in D.shape[4:]):
        D4 = D.reshape(D.shape[:4])
        for idx in zip(*np.nonzero(D4)):
            T[idx] += c * D4[idx]
    else:
        T += c * D
    return T


def _broadcast_scalar(a: np.ndarray | float, like: np.ndarray) -> np.ndarray:
    return np.broadcast_to(a, like.shape[2:])


# -- parameters -----------------------------------------------------------------
def volumetric_modulus(material: Any) -> float:
    """The modulus ``K`` the mixed formulation splits off.

    ``material.volumetric_modulus`` if the material defines it, else its bulk
    modulus ``material.bulk``.
    """
    K = getattr(material, "volumetric_modulus", None)
    if K is None:
        K = getattr(material, "bulk", None)
    if K is None:
        raise ParameterError("formulation", "mixed",
                             f"a material with a bulk modulus ('bulk'); {type(material).__name__} has none")
    return float(K)


def check_material(material: Any) -> Any:
    """Check that ``material`` implements the interface; return it.

    Raises
    ------
    RegistrationError
        Naming what is missing.
    """
    missing = [a for a in ("name", "kinematics", "stress", "tangent", "energy_density")
               if not hasattr(material, a)]
    if missing:
        raise RegistrationError(
            f"material {material!r} lacks {', '.join(missing)}: see crackkit.materials.base")
    if material.kinematics not in ("small", "finite"):
        raise RegistrationError(
            f"material {material.name!r} declares kinematics={material.kinematics!r}; "
            "it must be 'small' or 'finite'")
    if tuple(getattr(material, "history", ())):
        raise RegistrationError(
            f"material {material.name!r} has history variables {tuple(material.history)}; "
            "the continuum solver handles elastic (history-free) materials only")
    return material


# -- base classes -----------------------------------------------------------------
class FiniteStrainMaterial:
    """Base class of hyperelastic finite-strain materials in plane strain.

    Subclasses set ``name`` and implement :meth:`pk1`, :meth:`tangent` and
    :meth:`energy_density` of ``F`` shaped ``(2, 2, ...)`` (``F33 = 1``).

    Parameters
    ----------
    E, nu : float, optional
        Small-strain Young's modulus and Poisson's ratio.
    mu, K : float, optional
        Small-strain shear and bulk modulus. Give exactly one of the pairs.
    """

    name = "finite-strain"
    kinematics = "finite"
    history: tuple[str, ...] = ()
    plane = "strain"

    def __init__(self, E: float | None = None, nu: float | None = None, *,
                 mu: float | None = None, K: float | None = None):
        self.E, self.nu, self.mu, self.K = elastic_moduli(E, nu, mu, K)

    # -- constants of the small-strain limit -------------------------------------
    @property
    def lam(self) -> float:
        """First Lamé parameter ``K - 2 mu / 3``."""
        return self.K - 2.0 * self.mu / 3.0

    @property
    def bulk(self) -> float:
        """Bulk modulus ``K``."""
        return self.K

    @property
    def E_prime(self) -> float:
        """Plane-strain effective modulus ``E / (1 - nu^2)``."""
        return self.E / (1.0 - self.nu**2)

    @property
    def kappa(self) -> float:
        """Kolosov's constant ``3 - 4 nu`` (plane strain)."""
        return 3.0 - 4.0 * self.nu

    def linearized(self) -> LinearElastic:
        """The plane-strain linear elastic material with the same ``E``, ``nu``."""
        return LinearElastic(E=self.E, nu=self.nu, plane="strain")

    # -- constitutive law ------------------------------------------------------------
    def pk1(self, F: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """First Piola-Kirchhoff stress ``P = dW/dF``, in-plane part."""
        raise NotImplementedError

    def tangent(self, F: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """``A_iJkL = dP_iJ / dF_kL``, shaped ``(2, 2, 2, 2, ...)``."""
        raise NotImplementedError

    def energy_density(self, F: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        """Strain energy per unit reference volume ``W(F)``."""
        raise NotImplementedError

    def volume_strain(self, J: np.ndarray) -> tuple[np.ndarray, Any, Any]:
        """Volume strain ``g(J)`` and its first two derivatives; default ``J - 1``.

        The mixed formulation splits off ``K/2 g(J)^2``; a law whose bulk
        stiffness is carried by another function of ``J`` (``ln J`` for the
        Bonet-Wood neo-Hookean law) overrides this so that the remainder
        ``W - K/2 g^2`` stays of order ``mu`` for all ``J``.
        """
        return J - 1.0, 1.0, 0.0

    def stress(self, F: np.ndarray) -> np.ndarray:
        """The stress conjugate to ``F``: :meth:`pk1`."""
        return self.pk1(F)

    def cauchy(self, F: np.ndarray) -> np.ndarray:
        """In-plane Cauchy stress ``sigma = P F^T / J``."""
        return np.einsum("iJ...,kJ...->ik...", self.pk1(F), F) / det2(F)

    def pk2(self, F: np.ndarray) -> np.ndarray:
        """Second Piola-Kirchhoff stress ``S = F^{-1} P``."""
        Finv = np.swapaxes(inverse_transpose2(F), 0, 1)
        return np.einsum("Ii...,iJ...->IJ...", Finv, self.pk1(F))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(mu={self.mu:g}, K={self.K:g})"


class InvariantJMaterial(FiniteStrainMaterial):
    """Hyperelastic laws ``W(F) = f(J) + g(J) F:F`` in plane strain.

    With ``F33 = 1``, ``I1 = tr C = F:F + 1`` and ``I2 = J^2 + F:F``, so every
    isotropic law in ``(J, I1, I2)`` linear in ``I1`` and ``I2`` has this form.
    Subclasses implement :meth:`f` and :meth:`g`, each returning the value and
    the first two derivatives with respect to ``J``. Then, with
    ``cof = dJ/dF`` and ``s = F:F``,

    ``P = (f' + g' s) cof + 2 g F`` and
    ``A = (f'' + g'' s) cof(x)cof + (f' + g' s) d2J + 2 g' (cof(x)F + F(x)cof) + 2 g I``.
    """

    def f(self, J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def g(self, J: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover
        raise NotImplementedError

    def energy_density(self, F: np.ndarray) -> np.ndarray:
        J = det2(F)
        s = np.einsum("ij...,ij...->...", F, F)
        return self.f(J)[0] + self.g(J)[0] * s

    def pk1(self, F: np.ndarray) -> np.ndarray:
        J = det2(F)
        s = np.einsum("ij...,ij...->...", F, F)
        _, f1, _ = self.f(J)
        g0, g1, _ = self.g(J)
        return (f1 + g1 * s) * cofactor2(F) + 2.0 * g0 * F

    def tangent(self, F: np.ndarray) -> np.ndarray:
        J = det2(F)
        s = np.einsum("ij...,ij...->...", F, F)
        _, f1, f2 = self.f(J)
        g0, g1, g2 = self.g(J)
        cof = cofactor2(F)
        # the sum in the order of the formula; the constant D2J and I4 add their nonzeros only
        A = outer2(cof, cof)
        A *= f2 + g2 * s
        add_scaled(A, f1 + g1 * s, D2J)
        T = outer2(cof, F)
        T += outer2(F, cof)
        T *= 2.0 * g1
        A += T
        return add_scaled(A, 2.0 * g0, IDENTITY4)
