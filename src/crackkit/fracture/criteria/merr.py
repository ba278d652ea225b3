"""Maximum energy release rate criterion, with Hussain, Pu & Underwood's G(theta)."""
from __future__ import annotations

import numpy as np

from ...errors import SolverError
from ..tip import TipState
from ._search import TINY_MIXITY, canonical_k, contact_k, extremum_from_derivative, source_params
from .base import Criterion


def _kink_factor(t):
    """``((1 - t/pi) / (1 + t/pi))^(t/pi)``; 0 at the crack faces."""
    with np.errstate(divide="ignore"):
        return ((np.pi - t) / (np.pi + t)) ** (t / np.pi)


def hpu_kinked_K(theta, K_I, K_II):
    """SIFs ``(k_1, k_2)`` at the tip of an infinitesimal kink at ``theta``.

    Hussain, Pu & Underwood (1974), in crackkit's sign convention::

        g   = 4 / (3 + cos^2 t) * ((1 - t/pi) / (1 + t/pi))^(t / (2 pi))
        k_1 = g (K_I cos t - 3/2 K_II sin t)
        k_2 = g (K_II cos t + 1/2 K_I sin t)

    To first order in ``t`` these are ``sqrt(2 pi r)`` times Williams'
    ``s_tt`` and ``s_rt``. Vectorised.
    """
    t = np.asarray(theta, float)
    c, s = np.cos(t), np.sin(t)
    g = 4.0 / (3.0 + c * c) * np.sqrt(_kink_factor(t))
    return g * (K_I * c - 1.5 * K_II * s), g * (K_II * c + 0.5 * K_I * s)


def hpu_G(theta, K_I, K_II, E_prime: float = 1.0):
    """Energy release rate of an infinitesimal kink at ``theta`` (HPU 1974).

    .. math::
        G(\\theta) = \\frac{4}{E'}\\Big(\\frac{1}{3+\\cos^2\\theta}\\Big)^2
        \\Big(\\frac{1-\\theta/\\pi}{1+\\theta/\\pi}\\Big)^{\\theta/\\pi}
        \\big[(1+3\\cos^2\\theta)K_I^2 - 8\\sin\\theta\\cos\\theta\\,K_IK_{II}
        + (9-5\\cos^2\\theta)K_{II}^2\\big]

    HPU print ``+8 sin cos`` with the opposite orientation of the angle; in
    crackkit's convention (counter-clockwise, ``K_II > 0`` kinks to
    ``theta < 0``) the cross term is negative. ``G(0) = (K_I^2 + K_II^2)/E'``.
    Equal to ``(k_1^2 + k_2^2) / E'`` of :func:`hpu_kinked_K`. Vectorised.
    """
    t = np.asarray(theta, float)
    c, s = np.cos(t), np.sin(t)
    Q = (1.0 + 3.0 * c * c) * K_I * K_I - 8.0 * s * c * K_I * K_II + (9.0 - 5.0 * c * c) * K_II * K_II
    return 4.0 / E_prime * _kink_factor(t) * Q / (3.0 + c * c) ** 2


def _slope_sign(theta, K_I, K_II):
    """``dG/dtheta`` divided by the positive factor ``4 h / (E' (3 + cos^2)^2)``."""
    t = np.asarray(theta, float)
    c, s = np.cos(t), np.sin(t)
    Q = (1.0 + 3.0 * c * c) * K_I * K_I - 8.0 * s * c * K_I * K_II + (9.0 - 5.0 * c * c) * K_II * K_II
    dQ = (-6.0 * c * s * K_I * K_I - 8.0 * (c * c - s * s) * K_I * K_II
          + 10.0 * c * s * K_II * K_II)
    dlog = (np.log1p(-2.0 * t / (np.pi + t)) / np.pi - 2.0 * t / (np.pi**2 - t * t)
            + 4.0 * c * s / (3.0 + c * c))
    return Q * dlog + dQ


def merr_angle(K_I: float, K_II: float) -> float:
    """MERR kink angle (rad): the maximum of :func:`hpu_G` on the physical branch.

    The local maximum nearest 0 on the side opposite to ``K_II``, found as a
    sign change of ``dG/dtheta`` refined with Brent's method (~1e-14 rad).
    Pure mode II gives -75.24 deg. ``K_I < 0`` is replaced by 0 (contact).
    """
    k1, k2, sign = canonical_k(K_I, K_II)
    if sign == 0.0:
        return 0.0
    if k2 < TINY_MIXITY * k1:   # G''(0) theta = 2 K_I K_II with G''(0) = -(1/2 + 4/pi^2) K_I^2
        return sign * -2.0 / (0.5 + 4.0 / np.pi**2) * (k2 / k1)
    theta = extremum_from_derivative(lambda t: _slope_sign(t, k1, k2), "max")
    if theta is None:  # pragma: no cover - G has one interior maximum
        raise SolverError(f"merr: G(theta) has no maximum for K_I={K_I!r}, K_II={K_II!r}")
    return sign * theta + 0.0


class MaximumEnergyReleaseRate(Criterion):
    r"""Maximum energy release rate (MERR) criterion.

    The crack kinks in the direction that maximises the energy release rate
    :math:`G(\theta)` of an infinitesimal kink, and grows when
    :math:`\max G(\theta) \ge G_c`. :math:`G(\theta)` is the closed-form
    approximation of Hussain, Pu & Underwood (see :func:`hpu_G`).

    Parameters
    ----------
    Gc : float, optional
        Critical energy release rate (> 0), default 1.
    K_Ic : float, optional
        Mode-I toughness; overrides ``Gc`` through ``Gc = K_Ic^2 / E'``.
    source : {"k", "fields"}, optional
        Accepted for a uniform interface. MERR has no field form: a
        criterion that only knows K gets K from the far field, so with
        ``"fields"`` it still uses the tip's ``K_I, K_II`` (as computed from
        the far field, e.g. by an interaction integral).
    r_c : float, optional
        Validated (> 0) if given, otherwise unused.

    Notes
    -----
    Pure mode I: angle 0 and :math:`G_{eq} = K_I^2/E'`. Pure mode II:
    -75.24 deg for ``K_II > 0`` and :math:`G_{eq} = 2.546\,K_{II}^2/E'`.
    HPU's kinked-crack SIFs are an approximation, exact to first order in the
    angle; more accurate kinked-crack SIFs (e.g. Amestoy & Leblond 1992) shift
    the predicted angles somewhat at high mixity.

    Closed crack: ``K_I < 0`` is replaced by 0 (frictionless contact); with no
    shear the angle is 0 and ``G_eq = 0``.

    References
    ----------
    M. A. Hussain, S. L. Pu and J. Underwood, "Strain energy release rate for
    a crack under combined mode I and mode II", in *Fracture Analysis*,
    ASTM STP 560 (1974) 2-28.
    """

    name = "merr"

    def __init__(self, Gc: float = 1.0, K_Ic: float | None = None, *, source: str = "k",
                 r_c: float | None = None):
        super().__init__(Gc, K_Ic)
        self.source, self.r_c = source_params(source, r_c, r_c_required=False)

    def evaluate(self, tip: TipState) -> tuple[float, float]:
        """``(kink angle, max G)`` at ``tip``."""
        K_I, K_II = contact_k(tip.K_I, tip.K_II)
        theta = merr_angle(K_I, K_II)
        return theta, float(hpu_G(theta, K_I, K_II, tip.material.E_prime))

    def kink_angle(self, tip: TipState) -> float:
        """Kink angle (rad, counter-clockwise from the crack's forward direction)."""
        return self.evaluate(tip)[0]

    def equivalent_G(self, tip: TipState) -> float:
        """``max_theta G(theta)``."""
        return self.evaluate(tip)[1]

    def __repr__(self) -> str:
        return (f"MaximumEnergyReleaseRate(Gc={self.Gc:g}, K_Ic={self.K_Ic!r}, "
                f"source={self.source!r}, r_c={self.r_c!r})")
