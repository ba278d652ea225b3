"""Elastic constants: the validated conversion between ``(E, nu)`` and ``(mu, K)``.

The lowest module of :mod:`crackkit.materials`: every material imports it, it imports none.
"""
from __future__ import annotations

from typing import Any

from ..errors import ParameterError
from ..validate import number, poisson

__all__ = ["elastic_moduli"]


def elastic_moduli(E: Any = None, nu: Any = None, mu: Any = None, K: Any = None
                   ) -> tuple[float, float, float, float]:
    """Validated ``(E, nu, mu, K)`` from either ``(E, nu)`` or ``(mu, K)``.

    Parameters
    ----------
    E, nu : float, optional
        Young's modulus (> 0) and Poisson's ratio (-1 < nu < 0.5).
    mu, K : float, optional
        Shear and bulk modulus (both > 0).

    Returns
    -------
    tuple of float
        ``(E, nu, mu, K)`` of the small-strain limit (3D relations).

    Raises
    ------
    ParameterError
        If both sets or neither set is given, if a set is incomplete, or a
        value is out of range; the message names the key.
    """
    en = E is not None or nu is not None
    mk = mu is not None or K is not None
    if en and mk:
        key, val = ("mu", mu) if mu is not None else ("K", K)
        raise ParameterError(key, val, "give the elastic constants either as (E, nu) or as (mu, K), not both")
    if not en and not mk:
        raise ParameterError("E", None, "give the elastic constants either as (E, nu) or as (mu, K)")
    if en:
        if E is None:
            raise ParameterError("E", None, "a finite number > 0 (nu was given, so E is needed too)")
        if nu is None:
            raise ParameterError("nu", None, "a number in (-1, 0.5) (E was given, so nu is needed too)")
        E_ = number("E", E, gt=0.0)
        nu_ = poisson("nu", nu)
        return E_, nu_, E_ / (2.0 * (1.0 + nu_)), E_ / (3.0 * (1.0 - 2.0 * nu_))
    if mu is None:
        raise ParameterError("mu", None, "a finite number > 0 (K was given, so mu is needed too)")
    if K is None:
        raise ParameterError("K", None, "a finite number > 0 (mu was given, so K is needed too)")
    mu_ = number("mu", mu, gt=0.0)
    K_ = number("K", K, gt=0.0)
    E_ = 9.0 * K_ * mu_ / (3.0 * K_ + mu_)
    nu_ = (3.0 * K_ - 2.0 * mu_) / (2.0 * (3.0 * K_ + mu_))
    return E_, nu_, mu_, K_
