"""The built-in traction-separation laws.

==================  ==================================================  =========
name                law                                                  modes
==================  ==================================================  =========
``bilinear``        triangular (linear rise, linear softening), default  uncoupled
``exponential``     Xu & Needleman (1993) pure-mode curves               uncoupled
``trapezoidal``     Tvergaard & Hutchinson (1992) trapezoid              uncoupled
``bilinear-mixed``  Camanho & Davila (2002), Benzeggagh-Kenane           coupled
==================  ==================================================  =========

All of them dissipate exactly ``Gc`` (``Gc_II``) per unit area in pure
opening (sliding) to failure, unload to the origin along the damaged secant,
never heal, and resist interpenetration by a penalty. See docs/cohesive.md
for formulas and sources.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..validate import number
from .base import CohesiveLaw, Envelope, PiecewiseLinearEnvelope, UncoupledLaw, stiffness_or_onset

E = math.e

#: name of the law used when none is asked for
DEFAULT_LAW = "bilinear"


# ---------------------------------------------------------------------------------
class Bilinear(UncoupledLaw):
    """Triangular (bilinear) law, normal and shear uncoupled.

    Each mode rises linearly with stiffness ``K0`` to its strength at the onset
    opening ``delta_0 = sigma_max / K0`` and softens linearly to zero at
    ``delta_c = 2 Gc / sigma_max`` (shear: ``tau_max``, ``Gc_II``,
    ``delta_t0 = tau_max / K0_t``, ``delta_tc = 2 Gc_II / tau_max``); the area
    is ``sigma_max delta_c / 2 = Gc``. Normal and shear have separate damage
    and separate histories (see :class:`~crackkit.cohesive.base.UncoupledLaw`).

    Parameters
    ----------
    Gc, sigma_max, tau_max, Gc_II, penalty
        See :class:`~crackkit.cohesive.base.CohesiveLaw` (penalty default 1:
        compression stiffness = ``K0``).
    K0 : float, optional
        Initial normal stiffness, ``> sigma_max / delta_c``.
    delta_0 : float, optional
        Normal onset opening, ``0 < delta_0 < delta_c`` (instead of ``K0``).
        With neither, ``delta_0 = delta_c / 100``.
    K0_t : float, optional
        Initial shear stiffness; default the normal ``K0``.
    """

    name = "bilinear"

    def __init__(self, Gc: float = 1.0, sigma_max: float = 1.0, K0: float | None = None,
                 delta_0: float | None = None, tau_max: float | None = None,
                 Gc_II: float | None = None, K0_t: float | None = None, penalty: float = 1.0):
        super().__init__(Gc, sigma_max, tau_max, Gc_II, penalty)
        dc = 2.0 * self.Gc / self.sigma_max
        self.K0 = stiffness_or_onset(K0, delta_0, self.sigma_max, dc)
        dtc = 2.0 * self.Gc_II / self.tau_max
        self.K0_t = self.K0 if K0_t is None else number("K0_t", K0_t, gt=0.0)
        if not self.K0_t > self.tau_max / dtc:
            key, val = ("K0_t", K0_t) if K0_t is not None else ("K0", self.K0)
            raise ParameterError(key, val, f"a shear stiffness > tau_max / delta_tc = {self.tau_max / dtc:g} "
                                 "(the shear onset must precede the shear failure opening)")
        self.normal = PiecewiseLinearEnvelope([0.0, self.sigma_max / self.K0, dc], [0.0, self.sigma_max, 0.0])
        self.shear = PiecewiseLinearEnvelope([0.0, self.tau_max / self.K0_t, dtc], [0.0, self.tau_max, 0.0])


# ---------------------------------------------------------------------------------
class TrapezoidalEnvelope(PiecewiseLinearEnvelope):
    """Tvergaard-Hutchinson trapezoid: rise to ``l1 dc``, plateau to ``l2 dc``, fall to ``dc``."""

    def __init__(self, strength: float, G: float, lambda_1: float, lambda_2: float):
        dc = 2.0 * G / (strength * (1.0 - lambda_1 + lambda_2))
        super().__init__([0.0, lambda_1 * dc, lambda_2 * dc, dc], [0.0, strength, strength, 0.0])


class Trapezoidal(UncoupledLaw):
    """Trapezoidal law (Tvergaard & Hutchinson 1992), normal and shear uncoupled.

    The traction rises linearly to the strength at ``lambda_1 delta_c``, stays
    at it up to ``lambda_2 delta_c`` and decreases linearly to zero at
    ``delta_c``, with ``delta_c = 2 Gc / (sigma_max (1 - lambda_1 + lambda_2))``
    so that the area is ``Gc`` (shear alike with ``tau_max``, ``Gc_II``).
    Tvergaard & Hutchinson use the shape in terms of an effective opening; here
    it is applied per mode, uncoupled, like :class:`Bilinear`.

    Parameters
    ----------
    Gc, sigma_max, tau_max, Gc_II, penalty
        See :class:`~crackkit.cohesive.base.CohesiveLaw`.
    lambda_1, lambda_2 : float
        Plateau start and end as fractions of ``delta_c``,
        ``0 < lambda_1 < lambda_2 < 1``; defaults 0.15 and 0.5.
    """

    name = "trapezoidal"

    def __init__(self, Gc: float = 1.0, sigma_max: float = 1.0, lambda_1: float = 0.15,
                 lambda_2: float = 0.5, tau_max: float | None = None, Gc_II: float | None = None,
                 penalty: float = 1.0):
        super().__init__(Gc, sigma_max, tau_max, Gc_II, penalty)
        self.lambda_1 = number("lambda_1", lambda_1, gt=0.0, lt=1.0)
        self.lambda_2 = number("lambda_2", lambda_2, gt=self.lambda_1, lt=1.0)
        self.normal = TrapezoidalEnvelope(self.sigma_max, self.Gc, self.lambda_1, self.lambda_2)
        self.shear = TrapezoidalEnvelope(self.tau_max, self.Gc_II, self.lambda_1, self.lambda_2)


# ---------------------------------------------------------------------------------
class ExponentialNormalEnvelope(Envelope):
    """Xu-Needleman normal curve ``f = e s (k/d) exp(-k/d)``, ``d = G / (e s)``."""

    def __init__(self, strength: float, G: float, failure_ratio: float):
        self.s, self.G = strength, G
        self.d = G / (E * strength)
        self.K0 = E * strength / self.d
        self.delta_e = self.d  # peak traction
        self.delta_c = failure_ratio * self.d

    def traction(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return E * self.s * x * np.exp(-x)

    def slope(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.K0 * (1.0 - x) * np.exp(-x)

    def work(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.G * (1.0 - (1.0 + x) * np.exp(-x))

    def secant(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.K0 * np.exp(-x)

    def dissipated(self, k):
        x = np.asarray(k, dtype=float) / self.d  # closed form of work - k f / 2
        return self.G * (1.0 - (1.0 + x + 0.5 * x * x) * np.exp(-x))


class ExponentialShearEnvelope(Envelope):
    """Xu-Needleman shear curve ``f = sqrt(2e) s (k/d) exp(-k^2/d^2)``, ``d = G / (sqrt(e/2) s)``."""

    def __init__(self, strength: float, G: float, failure_ratio: float):
        self.s, self.G = strength, G
        self.d = G / (math.sqrt(E / 2.0) * strength)
        self.K0 = math.sqrt(2.0 * E) * strength / self.d
        self.delta_e = self.d / math.sqrt(2.0)  # peak traction
        self.delta_c = failure_ratio * self.d

    def traction(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.K0 * self.d * x * np.exp(-x * x)

    def slope(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.K0 * (1.0 - 2.0 * x * x) * np.exp(-x * x)

    def work(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.G * (1.0 - np.exp(-x * x))

    def secant(self, k):
        x = np.asarray(k, dtype=float) / self.d
        return self.K0 * np.exp(-x * x)

    def dissipated(self, k):
        x = np.asarray(k, dtype=float) / self.d  # work - k f / 2 = G (1 - (1 + x^2) e^{-x^2})
        return self.G * (1.0 - (1.0 + x * x) * np.exp(-x * x))


class Exponential(UncoupledLaw):
    """Exponential law of Xu & Needleman (1993), pure-mode curves, uncoupled.

    Normal: ``t_n = e sigma_max (delta_n / d_n) exp(-delta_n / d_n)`` with
    ``phi_n = Gc = e sigma_max d_n``; shear:
    ``t_t = sqrt(2e) tau_max (delta_t / d_t) exp(-delta_t^2 / d_t^2)`` with
    ``phi_t = Gc_II = sqrt(e/2) tau_max d_t``. These are the Xu-Needleman
    tractions along the pure-mode paths (``delta_t = 0``, resp.
    ``delta_n = 0``); the coupling factors of their potential are dropped, so
    the modes are independent, each with its own history.

    Irreversibility (a choice, not in Xu-Needleman's elastic potential): below
    the largest opening reached, the point unloads to the origin along the
    damaged secant ``f(kappa) / kappa`` and reloads along it; the damage
    ``1 - exp(-kappa / d_n)`` (normal) or ``1 - exp(-kappa^2 / d_t^2)`` (shear)
    starts with the first opening since the law has no linear part.

    The curves reach zero only asymptotically; a point counts as broken
    (:meth:`is_broken`) once ``kappa >= failure_ratio * d`` (default 20:
    then all but ``21 e^-20 = 4e-8`` of ``Gc`` is dissipated). Tractions are
    not truncated, so the area to infinity is exactly ``Gc``.

    Parameters
    ----------
    Gc, sigma_max, tau_max, Gc_II
        See :class:`~crackkit.cohesive.base.CohesiveLaw`.
    penalty : float
        Compression stiffness as a multiple of the initial normal stiffness
        ``e sigma_max / d_n``; default 10, since that initial stiffness is low
        (an opening ``d_n / e`` already carries ``sigma_max``).
    failure_ratio : float
        Broken when the largest opening exceeds this multiple of ``d``; > 1.
    """

    name = "exponential"

    def __init__(self, Gc: float = 1.0, sigma_max: float = 1.0, tau_max: float | None = None,
                 Gc_II: float | None = None, penalty: float = 10.0, failure_ratio: float = 20.0):
        super().__init__(Gc, sigma_max, tau_max, Gc_II, penalty)
        self.failure_ratio = number("failure_ratio", failure_ratio, gt=1.0)
        self.normal = ExponentialNormalEnvelope(self.sigma_max, self.Gc, self.failure_ratio)
        self.shear = ExponentialShearEnvelope(self.tau_max, self.Gc_II, self.failure_ratio)

    @property
    def delta_n(self) -> float:
        """Characteristic normal opening ``d_n = Gc / (e sigma_max)`` (peak traction)."""
        return self.normal.d

    @property
    def delta_t(self) -> float:
        """Characteristic sliding ``d_t = Gc_II / (sqrt(e/2) tau_max)``."""
        return self.shear.d


# ---------------------------------------------------------------------------------
class BilinearMixed(CohesiveLaw):
    """Mixed-mode bilinear law of Camanho & Davila (2002) with the B-K criterion.

    One damage variable ``d`` for both modes and one penalty stiffness ``K0``.
    With ``<x> = max(x, 0)``, the effective opening is
    ``lam = sqrt(<delta_n>^2 + delta_t^2)`` and the mode mixity
    ``m = delta_t^2 / lam^2 = beta^2 / (1 + beta^2)`` (``beta = delta_t / delta_n``;
    for equal stiffnesses ``m = G_II / G_T``). Onset (quadratic stress criterion)
    and failure (Benzeggagh-Kenane) effective openings are::

        lam_0 = d_n0 d_t0 / sqrt(d_t0^2 (1 - m) + d_n0^2 m),   d_n0 = sigma_max/K0, d_t0 = tau_max/K0
        lam_f = 2 G_c(m) / (K0 lam_0),   G_c(m) = Gc + (Gc_II - Gc) m^eta

    (these are Camanho & Davila's expressions in ``beta`` rewritten with ``m``).
    The trial damage is ``lam_f (lam - lam_0) / (lam (lam_f - lam_0))`` clipped
    to [0, 1], and ``d = max(d_old, trial)``: the damage never decreases, even if
    the mixity changes (Camanho & Davila's history of ``lam`` alone could heal
    under non-proportional paths). Tractions: ``t_t = (1 - d) K0 delta_t``;
    ``t_n = (1 - d) K0 delta_n`` in opening and ``penalty K0 delta_n`` in
    contact. The tangent is the exact derivative, including the dependence of
    ``lam_0`` and ``lam_f`` on the mixity (Camanho & Davila's tangent omits it).

    Dissipated energy is accumulated in the history (``energy``): on a step
    raising the damage from ``d_old`` to ``d`` at mixity ``m`` it grows by
    ``int 0.5 K0 lam(d)^2 dd = 0.5 K0 lam_0 lam_f / (lam_f - lam_0) (lam(d) - lam(d_old))``
    with ``lam(d) = lam_f lam_0 / (lam_f - d (lam_f - lam_0))``, exact for
    proportional paths whatever the step (total ``G_c(m)``).

    Parameters
    ----------
    Gc, Gc_II : float
        Mode I and II fracture energies (> 0; ``Gc_II`` default ``Gc``).
    eta : float
        Benzeggagh-Kenane exponent, > 0; default 2.
    sigma_max, tau_max : float
        Normal and shear strengths (``tau_max`` default ``sigma_max``).
    K0 : float, optional
        Penalty stiffness, large enough that ``lam_0 < lam_f`` for every mixity;
        default ``50 max(sigma_max^2 / Gc, tau_max^2 / Gc_II)`` (onset at 1 % of
        the failure opening in the weaker pure mode).
    penalty : float
        Contact stiffness factor (times ``K0``), default 1.
    """

    name = "bilinear-mixed"
    history = ("damage", "kappa", "energy")

    def __init__(self, Gc: float = 1.0, Gc_II: float | None = None, eta: float = 2.0,
                 sigma_max: float = 1.0, tau_max: float | None = None, K0: float | None = None,
                 penalty: float = 1.0):
        super().__init__(Gc, sigma_max, tau_max, Gc_II, penalty)
        self.eta = number("eta", eta, gt=0.0)
        m = np.linspace(0.0, 1.0, 2001)
        s_eff = self.sigma_max * self.tau_max / np.sqrt(self.tau_max**2 * (1 - m) + self.sigma_max**2 * m)
        K_min = float(np.max(s_eff**2 / (2.0 * self._G_bk(m))))
        if K0 is None:
            self.K0 = max(50.0 * max(self.sigma_max**2 / self.Gc, self.tau_max**2 / self.Gc_II), 2.0 * K_min)
        else:
            self.K0 = number("K0", K0, gt=K_min * (1 + 1e-9))
        self.delta_n0 = self.sigma_max / self.K0
        self.delta_t0 = self.tau_max / self.K0

    def _G_bk(self, m):
        return self.Gc + (self.Gc_II - self.Gc) * np.power(m, self.eta)

    def critical_energy(self, mixity) -> np.ndarray:
        """Benzeggagh-Kenane ``G_c(m) = Gc + (Gc_II - Gc) m^eta``, ``m = G_II / G_T``."""
        return self._G_bk(np.asarray(mixity, dtype=float))

    def evaluate(self, delta_n, delta_t, state):
        dn, dt, d_old, k_old, w_old = self._broadcast(delta_n, delta_t, state, self.history)
        K, dn0, dt0 = self.K0, self.delta_n0, self.delta_t0
        dnp = np.maximum(dn, 0.0)
        lam2 = dnp * dnp + dt * dt
        lam = np.sqrt(lam2)
        pos = lam > 0.0
        lam_s = np.where(pos, lam, 1.0)
        lam2_s = lam_s * lam_s
        m = np.where(pos, dt * dt / lam2_s, 0.0)
        Q = dt0 * dt0 * (1.0 - m) + dn0 * dn0 * m
        l0 = dn0 * dt0 / np.sqrt(Q)
        G = self._G_bk(m)
        lf = 2.0 * G / (K * l0)
        B = lf - l0  # > 0 by the constructor's check
        trial = np.where(lam > l0, lf * (lam - l0) / (lam_s * B), 0.0)
        trial = np.clip(trial, 0.0, 1.0)
        loading = trial > d_old
        d = np.maximum(d_old, trial)

        comp = dn < 0.0
        t_n = np.where(comp, self.penalty * K * dn, (1.0 - d) * K * dn)
        t_t = (1.0 - d) * K * dt

        D = np.zeros((2, 2) + dn.shape)
        D[0, 0] = np.where(comp, self.penalty * K, (1.0 - d) * K)
        D[1, 1] = (1.0 - d) * K
        active = loading & (trial < 1.0)
        if np.any(active):
            # derivative of the trial damage F(lam, m) = lf/(lf - l0) (1 - l0/lam)
            h = 1.0 - l0 / lam_s
            dF_dlam = lf * l0 / (B * lam2_s)
            dF_dl0 = h * lf / B**2 - lf / (B * lam_s)
            dF_dlf = -h * l0 / B**2
            dl0_dm = -l0 * (dn0 * dn0 - dt0 * dt0) / (2.0 * Q)
            m_s = np.where(m > 0.0, m, 1.0)
            dG_dm = np.where(m > 0.0, self.eta * (self.Gc_II - self.Gc) * np.power(m_s, self.eta - 1.0), 0.0)
            dlf_dm = 2.0 * dG_dm / (K * l0) - lf * dl0_dm / l0
            dF_dm = dF_dl0 * dl0_dm + dF_dlf * dlf_dm
            lam4 = lam2_s * lam2_s
            dd_ddn = dF_dlam * dnp / lam_s + dF_dm * (-2.0 * dt * dt * dnp / lam4)
            dd_ddt = dF_dlam * dt / lam_s + dF_dm * (2.0 * dt * dnp * dnp / lam4)
            dd_ddn = np.where(active, dd_ddn, 0.0)
            dd_ddt = np.where(active, dd_ddt, 0.0)
            rn = np.where(comp, 0.0, K * dn)  # d t_n / d d
            D[0, 0] -= rn * dd_ddn
            D[0, 1] -= rn * dd_ddt
            D[1, 0] -= K * dt * dd_ddn
            D[1, 1] -= K * dt * dd_ddt

        def lam_of(dd):
            return lf * l0 / (lf - dd * B)

        dw = np.where(loading, 0.5 * K * l0 * lf / B * (lam_of(d) - lam_of(d_old)), 0.0)
        new = {"damage": d, "kappa": np.maximum(k_old, lam), "energy": w_old + np.maximum(dw, 0.0)}
        return t_n, t_t, D, new

    def dissipated_energy(self, state):
        return np.asarray(state["energy"], dtype=float)

    def damage(self, state):
        return np.asarray(state["damage"], dtype=float)

    @property
    def initial_stiffness(self) -> float:
        return self.K0

    @property
    def onset_opening(self) -> float:
        """Pure mode-I onset opening ``sigma_max / K0``."""
        return self.delta_n0

    @property
    def onset_sliding(self) -> float:
        """Pure mode-II onset sliding ``tau_max / K0``."""
        return self.delta_t0

    @property
    def critical_opening(self) -> float:
        """Pure mode-I failure opening ``2 Gc / sigma_max``."""
        return 2.0 * self.Gc / self.sigma_max

    @property
    def critical_sliding(self) -> float:
        """Pure mode-II failure sliding ``2 Gc_II / tau_max``."""
        return 2.0 * self.Gc_II / self.tau_max


#: the laws registered by :mod:`crackkit.plugin.builtin`
BUILTIN_LAWS: tuple[type, ...] = (Bilinear, Exponential, Trapezoidal, BilinearMixed)
