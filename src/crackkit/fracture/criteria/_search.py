"""Shared machinery of the built-in kink criteria.

* :func:`source_params` validates the ``source`` / ``r_c`` keyword pair;
* :func:`contact_k` is the closed-crack rule on stress intensity factors;
* :class:`CircleField` is the stress field on the circle ``r = r_c`` around a
  tip, with the same closed-crack rule and mirrored so that its shear ahead
  of the tip is non-negative;
* :func:`extremum_from_derivative` and :func:`extremum_from_values` locate
  the *physical-branch* extremum of a function of the angle;
* :func:`field_kink` is the field branch (``source="fields"``) of MTS and MSED.

Canonical side
--------------
Every search here runs on a *canonical* problem whose mode-II part is
non-negative (``K_II >= 0``, or shear ``s_xy(r_c, 0) >= 0``); its physical
kink angle is then ``<= 0``. Criteria reduce the general case to this one by
mirroring (``theta -> -theta``) and multiply the result by the sign, which
makes the angle exactly odd in ``K_II``.

Closed-crack (contact) rule
---------------------------
LEFM fields with ``K_I < 0`` make the crack faces interpenetrate. The built-in
criteria take the faces to be in frictionless contact instead: the contact
pressure carries the compressive normal part, which has no singularity, so
``K_I`` is replaced by 0 and only the mode-II part drives the kink. On sampled
fields the same rule is applied to the symmetric (mode-I) part of the field,
obtained by the usual decomposition ``sigma_I(theta) = (sigma(theta) +
M sigma(-theta)) / 2`` (``M`` flips the sign of ``s_xy``): when the normal
stress ahead of the tip ``s_yy(r_c, 0)`` is compressive, the symmetric part is
dropped. For Williams fields this is exactly ``K_I -> 0``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ...errors import ParameterError, SolverError
from ..tip import TipState
from ...validate import choice, number

#: Accepted values of the ``source`` keyword.
SOURCES = ("k", "fields")

#: Points of the uniform angle grid on [-pi, pi] (0.25 deg spacing; odd, so 0 is on it).
N_GRID = 1441

#: Step of the central differences used to refine extrema of sampled fields.
FD_STEP = 1e-5

#: Relative size of the mode-II part below which a field counts as symmetric.
SYMMETRY_TOL = 1e-12

#: Sampled stresses below this magnitude (near the subnormal range, where they
#: carry almost no significant digits) count as no load at all.
NEGLIGIBLE_STRESS = 1e-280

#: ``|K_II| / K_I`` below which the K-mode searches use the small-mixity asymptote
#: (the extremum then lies within ~1e-30 rad of 0, beyond what the grid brackets).
TINY_MIXITY = 1e-30

Func = Callable[[np.ndarray], np.ndarray]


def source_params(source: str, r_c: float | None, *, r_c_required: bool = True
                  ) -> tuple[str, float | None]:
    """Validate ``source`` and ``r_c``.

    Parameters
    ----------
    source : {"k", "fields"}
        Where the criterion reads the tip: its stress intensity factors, or
        its sampled fields at radius ``r_c``.
    r_c : float or None
        Sampling radius (> 0); required with ``source="fields"`` when
        ``r_c_required``.

    Raises
    ------
    ParameterError
    """
    source = choice("source", source, SOURCES)
    if r_c is not None:
        r_c = number("r_c", r_c, gt=0.0)
    elif source == "fields" and r_c_required:
        raise ParameterError("r_c", r_c, "a finite number > 0 (the sampling radius; "
                             "required with source='fields')")
    return source, r_c


def contact_k(K_I: float, K_II: float) -> tuple[float, float]:
    """Closed-crack rule: ``(max(K_I, 0), K_II)`` (frictionless contact)."""
    return max(float(K_I), 0.0), float(K_II)


def canonical_k(K_I: float, K_II: float) -> tuple[float, float, float]:
    """Contact rule, normalisation and mirroring of ``(K_I, K_II)``.

    Returns
    -------
    k1, k2 : float
        ``(K_I, |K_II|) / |K|`` after the contact rule (both 0 when unloaded).
    sign : float
        ``sign(K_II)`` (0 when ``K_II == 0`` or the tip is unloaded).
    """
    K_I, K_II = contact_k(K_I, K_II)
    norm = float(np.hypot(K_I, K_II))
    if norm == 0.0:
        return 0.0, 0.0, 0.0
    return K_I / norm, abs(K_II) / norm, float(np.sign(K_II))


# -- sampled fields -------------------------------------------------------------------
@dataclass(frozen=True)
class _CanonicalSampler:
    """A tip's sampled stresses with the contact rule, mirroring and scaling applied."""

    tip: TipState
    closed: bool
    mirror: bool = False
    factor: float = 1.0

    def _raw(self, r, theta):
        r = np.broadcast_to(np.asarray(r, float), np.shape(theta))
        return self.tip.stress(r, theta)

    def stress(self, r, theta):
        theta = np.asarray(theta, float)
        if self.mirror:  # mirrored field: (sxx, syy, -sxy) at -theta
            sxx, syy, sxy = self._stress(r, -theta)
            return sxx, syy, -sxy
        return self._stress(r, theta)

    def _stress(self, r, theta):
        a = self._raw(r, theta)
        f = self.factor
        if not self.closed:
            return f * a[0], f * a[1], f * a[2]
        b = self._raw(r, -theta)  # antisymmetric (mode-II) part only
        f *= 0.5
        return f * (a[0] - b[0]), f * (a[1] - b[1]), f * (a[2] + b[2])


@dataclass(frozen=True)
class _CanonicalEnergySampler(_CanonicalSampler):
    """:class:`_CanonicalSampler` of a tip whose sampler gives its own energy density (finite strain).

    The density is mirrored with the stresses and scaled by ``factor**2``; used
    only for an open crack (the closed-crack rule splits the *stress*, which a
    nonlinear ``W(F)`` does not follow: a closed tip keeps the linearised energy
    of the antisymmetric stress).
    """

    def energy_density(self, r, theta):
        theta = np.asarray(theta, float)
        r = np.broadcast_to(np.asarray(r, float), theta.shape)
        w = self.tip.fields.energy_density(r, -theta if self.mirror else theta)
        return self.factor * self.factor * np.asarray(w, float)


def _max_abs(stresses) -> float:
    return max(float(np.max(np.abs(c))) for c in stresses)


class CircleField:
    """A tip's fields on the circle ``r = r_c``, closed-crack rule applied.

    The canonical field is mirrored when the shear ahead of the tip is
    negative and divided by :attr:`scale` (so that tiny or huge loads neither
    under- nor overflow in the energy density).

    Attributes
    ----------
    closed : bool
        Whether ``s_yy(r_c, 0) < 0`` (faces taken as in contact; the
        symmetric part of the field is dropped).
    sign : float
        Sign of the shear ahead of the tip ``s_xy(r_c, 0)`` (the local
        ``K_II``); 0 when it is below :data:`SYMMETRY_TOL` times the sampled
        stresses (a symmetric field, whose kink angle is 0).
    unloaded : bool
        Nothing left to drive the crack: the field vanishes (below
        :data:`NEGLIGIBLE_STRESS`), or the crack is closed and without shear.
    scale : float
        Stress scale divided out of the canonical field.
    view : TipState
        A tip state sampling the canonical field, whose ``polar_stress`` and
        ``sed`` the criteria use.
    """

    def __init__(self, tip: TipState, r_c: float):
        self.r_c = float(r_c)
        zero = np.zeros(1)
        theta = np.concatenate((zero, np.linspace(-np.pi, np.pi, 25)))
        raw = tip.stress(np.full(theta.shape, r_c), theta)
        raw_scale = _max_abs(raw)
        if not np.isfinite(raw_scale):
            raise ParameterError("fields", tip.fields, "a sampler of finite stresses")
        self.closed = bool(raw[1][0] < 0.0)
        probe = _CanonicalSampler(tip, self.closed).stress(r_c, theta)
        self.scale = _max_abs(probe)
        sxy0 = float(probe[2][0])
        if raw_scale == 0.0 or abs(sxy0) <= SYMMETRY_TOL * raw_scale:
            self.sign = 0.0
        else:
            self.sign = float(np.sign(sxy0))
        self.unloaded = (self.scale <= NEGLIGIBLE_STRESS or raw_scale <= NEGLIGIBLE_STRESS
                         or (self.closed and self.sign == 0.0))
        factor = 1.0 / self.scale if self.scale > 0.0 else 1.0
        own = getattr(tip.fields, "energy_density", None) is not None and not self.closed
        canonical = _CanonicalEnergySampler if own else _CanonicalSampler
        self.view = TipState(tip.K_I, tip.K_II, tip.material, J=tip.J, position=tip.position,
                             direction=tip.direction, fields=canonical(tip, self.closed, self.sign < 0, factor),
                             T=tip.T)

    def hoop(self, theta: np.ndarray) -> np.ndarray:
        """Hoop stress ``s_tt(r_c, theta)`` of the canonical field, over :attr:`scale`."""
        return self.view.polar_stress(np.full(np.shape(theta), self.r_c), theta)[1]

    def sed(self, theta: np.ndarray) -> np.ndarray:
        """Strain energy density ``w(r_c, theta)`` of the canonical field, over ``scale^2``."""
        return self.view.sed(np.full(np.shape(theta), self.r_c), theta)


# -- 1D searches on the canonical side -------------------------------------------------
def _uniform_grid(n: int = N_GRID) -> np.ndarray:
    """Grid on [-pi, pi], exactly symmetric, containing 0."""
    half = np.linspace(0.0, np.pi, (n + 1) // 2)
    return np.concatenate((-half[:0:-1], half))


def _negative_grid() -> np.ndarray:
    """Grid on (-pi, 0]: uniform, plus geometric points down to 1e-40 near 0."""
    uniform = _uniform_grid()
    uniform = uniform[(uniform < 0.0) & (uniform > -np.pi)]
    step = np.pi / (N_GRID // 2)
    geometric = -np.logspace(-40.0, np.log10(step), 240)
    return np.unique(np.concatenate((uniform, geometric, [0.0])))


_NEGATIVE_GRID = _negative_grid()


def extremum_from_derivative(df: Func, kind: str) -> float | None:
    """Physical-branch extremum of ``f`` from its derivative ``df``.

    The local maximum (``kind="max"``) or minimum (``"min"``) of ``f`` on
    ``(-pi, 0]`` nearest to 0, as the root of ``df`` where it changes sign
    the right way, bracketed on a grid that is uniform (0.25 deg) and
    geometric near 0 (down to 1e-40 rad, for extrema at tiny mixity), then
    refined with Brent's method to a relative 1e-15.

    Returns
    -------
    float or None
        The angle, or ``None`` when ``f`` has no such extremum.
    """
    sgn = 1.0 if kind == "max" else -1.0
    t = _NEGATIVE_GRID
    d = sgn * np.asarray(df(t), float)
    hits = np.nonzero((d[:-1] > 0.0) & (d[1:] <= 0.0))[0]
    if hits.size == 0:
        return None
    j = int(hits[-1])
    a, b = float(t[j]), float(t[j + 1])
    if d[j + 1] == 0.0:
        return b
    return float(brentq(lambda x: sgn * float(df(np.array([x]))[0]), a, b,
                        xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500))


#: The largest kink angle a criterion may return (rad): a crack does not kink backwards. The LEFM
#: branches all lie within it (MTS 70.5 deg; MSED ``arccos((kappa - 1) / 6)``, 90 deg at kappa = 1);
#: a field dominated by something else than the tip (a tool pressing on the faces just behind it) can
#: have its nearest extremum behind the tip, which is not a direction of growth.
MAX_KINK = 0.5 * np.pi


def _grid_candidates(t: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Indices of interior grid maxima of ``w`` at ``-MAX_KINK <= t <= 0``."""
    i = np.arange(1, t.size - 1)
    up = w[i] >= w[i - 1]
    down = w[i] >= w[i + 1]
    strict = (w[i] > w[i - 1]) | (w[i] > w[i + 1])
    i = i[up & down & strict]
    return i[(t[i] <= 0.0) & (t[i] >= -MAX_KINK - 1e-12)]


def extremum_from_values(f: Func, kind: str, *, zoom: int = 3) -> float | None:
    """Physical-branch extremum of a sampled function ``f`` (no derivative).

    Grid maxima of ``+-f`` on a uniform, symmetric 0.25 deg grid over
    ``[-pi, pi]`` (the crack faces only serve as neighbours and are never
    returned); the one at ``-MAX_KINK <= theta <= 0`` (:data:`MAX_KINK`: not behind the
    tip) nearest to 0 is refined as the root
    of the central difference of ``f`` (step :data:`FD_STEP`) with Brent's
    method, which reaches ~1e-10 rad on smooth fields (a search on values
    alone stalls at ~1e-8). When no grid extremum exists, the search zooms
    ``zoom`` times onto ``|theta| < 4 h`` (extrema hidden between grid points
    near 0).

    Returns
    -------
    float or None
        The angle, or ``None`` when ``f`` has no such extremum.
    """
    sgn = 1.0 if kind == "max" else -1.0
    t = _uniform_grid()
    for _ in range(zoom + 1):
        w = sgn * np.asarray(f(t), float)
        cand = _grid_candidates(t, w)
        if cand.size:
            i = int(cand[-1])
            return _refine(f, sgn, float(t[i - 1]), float(t[i]), float(t[i + 1]))
        half = 4.0 * (t[1] - t[0])
        t = np.linspace(-half, half, N_GRID)
    return None


def field_kink(tip: TipState, r_c: float, quantity: str, kind: str, label: str) -> tuple[CircleField, float] | None:
    """The field branch of a criterion: the physical-branch extremum of a sampled quantity at ``r = r_c``.

    Parameters
    ----------
    tip : TipState
    r_c : float
        Sampling radius.
    quantity : {"hoop", "sed"}
        The :class:`CircleField` method to search (hoop stress, strain energy density).
    kind : {"max", "min"}
    label : str
        What the criterion calls it, for the error (``"mts: the hoop stress"``).

    Returns
    -------
    (CircleField, float) or None
        The field and the extremum's angle on the canonical side (0 for a
        symmetric field; the kink angle is ``field.sign * theta``), or ``None``
        when the field is unloaded (kink 0, nothing drives the crack).

    Raises
    ------
    SolverError
        When the sampled quantity has no such extremum on the kink side.
    """
    field = CircleField(tip, r_c)
    if field.unloaded:
        return None
    theta = 0.0
    if field.sign != 0.0:
        found = extremum_from_values(getattr(field, quantity), kind)
        if found is None:
            raise SolverError(f"{label} at r_c={r_c:g} has no local "
                              f"{'maximum' if kind == 'max' else 'minimum'} on the kink side of the tip")
        theta = found
    return field, theta


def _refine(f: Func, sgn: float, a: float, m: float, b: float) -> float:
    h = min(FD_STEP, 0.25 * (b - a))

    def slope(x: float) -> float:
        v = f(np.array([x - h, x + h]))
        return sgn * float(v[1] - v[0]) / (2.0 * h)

    sa, sb = slope(a), slope(b)
    if sa > 0.0 >= sb:
        return b if sb == 0.0 else float(brentq(slope, a, b, xtol=1e-13, maxiter=200))
    res = minimize_scalar(lambda x: -sgn * float(f(np.array([x]))[0]), bounds=(a, b),
                          method="bounded", options={"xatol": 1e-12})
    return float(res.x) if res.success else m
