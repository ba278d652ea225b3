"""What a traction-separation (cohesive) law is, and helpers to write one.

A cohesive law is any class with a string ``name`` whose constructor takes
keyword parameters (at least ``Gc`` and ``sigma_max``) and whose instances
provide

``initial_state(shape) -> dict[str, ndarray]``
    the history of virgin material at points of array shape ``shape``;
``evaluate(delta_n, delta_t, state) -> (t_n, t_t, D, new_state)``
    tractions, consistent tangent ``D[i, j] = d t_i / d delta_j`` (shape
    ``(2, 2) + shape``, index 0 normal, 1 tangential) and the updated
    history. ``state`` is never modified: the interface keeps the converged
    state and only :meth:`CohesiveInterface.commit` replaces it, so a failed
    Newton iteration cannot corrupt it;
``dissipated_energy(state)``
    energy dissipated so far per unit area (array of the point shape);
``damage(state)``
    a damage measure in [0, 1] (1: no traction is transmitted in tension);
``is_broken(state)``
    boolean, fully damaged.

State contract
--------------
Every history array is zero for virgin material and **non-decreasing** in
time (maximum openings, damage, dissipated energy). This is what allows
:func:`crackkit.cohesive.interface.transfer_state` to carry the history over
to a rebuilt mesh by interpolation and to combine histories by maximum.

Everything is vectorised: openings and state arrays broadcast together and
may have any shape (the interface passes ``(nseg, nqp)``).

The classes here are conveniences: :class:`CohesiveLaw` holds the common
parameters; :class:`UncoupledLaw` builds a law whose normal and shear
behaviours are independent, each described by an :class:`Envelope` (a
pure-mode monotonic loading curve) with its own history and unloading to the
origin along the damaged secant.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import inspect

from ..errors import ParameterError
from ..validate import number

State = dict[str, np.ndarray]

#: Methods every cohesive law must provide (checked by :func:`check_law`).
REQUIRED_METHODS = ("initial_state", "evaluate", "dissipated_energy", "damage", "is_broken")


def check_law(law: Any) -> None:
    """Raise :class:`TypeError` if ``law`` (class or instance) lacks part of the interface."""
    missing = [m for m in REQUIRED_METHODS if not callable(getattr(law, m, None))]
    name = getattr(law, "name", None)
    if not isinstance(name, str) or not name:
        missing.insert(0, "name")
    if missing:
        raise TypeError(f"{law!r} is not a cohesive law: it lacks {', '.join(missing)}")


def _as_array(x: Any) -> np.ndarray:
    return np.asarray(x, dtype=float)


class CohesiveLaw:
    """Common parameters of traction-separation laws.

    Parameters
    ----------
    Gc : float
        Mode-I fracture energy (energy per unit area dissipated in pure
        opening to failure), > 0.
    sigma_max : float
        Normal cohesive strength, > 0.
    tau_max : float, optional
        Shear cohesive strength, > 0; default ``sigma_max``.
    Gc_II : float, optional
        Mode-II fracture energy, > 0; default ``Gc``.
    penalty : float
        Interpenetration (``delta_n < 0``) is resisted by a linear penalty
        ``t_n = penalty * K0_n * delta_n`` whose stiffness is this factor times
        the law's initial normal stiffness, independent of damage. > 0.
    """

    name = "base"
    #: names of the history arrays of :meth:`initial_state`
    history: tuple[str, ...] = ()

    def __init__(self, Gc: float = 1.0, sigma_max: float = 1.0, tau_max: float | None = None,
                 Gc_II: float | None = None, penalty: float = 1.0):
        self.Gc = number("Gc", Gc, gt=0.0)
        self.sigma_max = number("sigma_max", sigma_max, gt=0.0)
        self.tau_max = self.sigma_max if tau_max is None else number("tau_max", tau_max, gt=0.0)
        self.Gc_II = self.Gc if Gc_II is None else number("Gc_II", Gc_II, gt=0.0)
        self.penalty = number("penalty", penalty, gt=0.0)

    # -- state -----------------------------------------------------------------
    def initial_state(self, shape: int | tuple[int, ...] = ()) -> State:
        """History of virgin material: zero arrays named by :attr:`history`."""
        return {k: np.zeros(shape) for k in self.history}

    @staticmethod
    def _broadcast(delta_n: Any, delta_t: Any, state: Mapping[str, Any], keys: tuple[str, ...]):
        arrays = [_as_array(delta_n), _as_array(delta_t)] + [_as_array(state[k]) for k in keys]
        return np.broadcast_arrays(*arrays)

    # -- response --------------------------------------------------------------
    def evaluate(self, delta_n: Any, delta_t: Any, state: Mapping[str, np.ndarray]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, State]:  # pragma: no cover
        """Tractions, consistent tangent and updated history (see module doc)."""
        raise NotImplementedError

    def traction(self, delta_n: Any, delta_t: Any, state: Mapping[str, np.ndarray]
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Only the tractions ``(t_n, t_t)`` of :meth:`evaluate`."""
        t_n, t_t, _, _ = self.evaluate(delta_n, delta_t, state)
        return t_n, t_t

    def dissipated_energy(self, state: Mapping[str, np.ndarray]) -> np.ndarray:  # pragma: no cover
        """Energy dissipated so far per unit area."""
        raise NotImplementedError

    def damage(self, state: Mapping[str, np.ndarray]) -> np.ndarray:  # pragma: no cover
        """Damage in [0, 1]."""
        raise NotImplementedError

    def is_broken(self, state: Mapping[str, np.ndarray]) -> np.ndarray:
        """Fully damaged points (default ``damage(state) >= 1``)."""
        return np.asarray(self.damage(state)) >= 1.0

    # -- characteristic values (overridden by the laws) ---------------------------
    @property
    def initial_stiffness(self) -> float:  # pragma: no cover
        """Initial normal stiffness ``K0_n`` (traction per opening)."""
        raise NotImplementedError

    @property
    def initial_stiffness_t(self) -> float:
        """Initial shear stiffness ``K0_t`` (default: the normal one)."""
        return self.initial_stiffness

    def __repr__(self) -> str:
        params = inspect.signature(type(self)).parameters
        keys = [k for k in params if isinstance(getattr(self, k, None), (int, float, str))]
        args = ", ".join(f"{k}={getattr(self, k)!r}" for k in keys)
        return f"{type(self).__name__}({args})"


# ---------------------------------------------------------------------------------
# Pure-mode envelopes
# ---------------------------------------------------------------------------------
class Envelope:
    """A pure-mode monotonic loading curve ``f(k)`` for openings ``k >= 0``.

    Subclasses provide vectorised :meth:`traction`, :meth:`slope`,
    :meth:`work` (``int_0^k f``) and :meth:`secant` (``f(k) / k``, finite at
    ``k = 0``), and the attributes

    ``K0``
        initial slope ``f'(0)``;
    ``delta_e``
        end of the undamaged linear part (0 if damage starts at once);
    ``delta_c``
        opening at which the point counts as broken (where ``f`` reaches 0,
        or a documented cut-off for asymptotic laws);
    ``G``
        total area ``int_0^inf f`` (the fracture energy of this mode).
    """

    K0: float
    delta_e: float
    delta_c: float
    G: float

    def traction(self, k: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def slope(self, k: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def work(self, k: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def secant(self, k: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def dissipated(self, k: np.ndarray) -> np.ndarray:
        """Energy dissipated after loading to ``k`` and unloading along the secant.

        ``work(k) - k f(k) / 2``: the area between the loading curve and the
        secant to the origin.
        """
        k = _as_array(k)
        return np.maximum(self.work(k) - 0.5 * k * k * self.secant(k), 0.0)


class PiecewiseLinearEnvelope(Envelope):
    """Envelope through the points ``(x_i, f_i)`` starting at (0, 0), zero beyond the last.

    Parameters
    ----------
    x, f : sequence of float
        Break points with ``x[0] = 0 < x[1] < ...``, ``f[0] = 0``, ``f[-1] = 0``,
        ``f[i] > 0`` in between. The first segment is the undamaged part
        (``K0 = f[1] / x[1]``); the law must not rise faster than linearly
        after it (``f[i] / x[i]`` non-increasing), so that the damaged secant
        is below the loading curve.
    """

    def __init__(self, x, f):
        x = np.asarray(x, dtype=float)
        f = np.asarray(f, dtype=float)
        if x.ndim != 1 or x.shape != f.shape or x.size < 3 or x[0] != 0 or f[0] != 0 or f[-1] != 0:
            raise ValueError("piecewise-linear envelope needs 1-D x, f from (0, 0) to (x_c, 0)")
        if np.any(np.diff(x) <= 0) or np.any(f[1:-1] <= 0):
            raise ValueError("piecewise-linear envelope needs increasing x and positive inner f")
        sec = f[1:] / x[1:]
        if np.any(np.diff(sec) > 1e-12 * sec[0]):
            raise ValueError("piecewise-linear envelope must have a non-increasing secant f(x)/x")
        self.x = x
        self.f = f
        self.K0 = float(f[1] / x[1])
        self.delta_e = float(x[1])
        self.delta_c = float(x[-1])
        self._slopes = np.diff(f) / np.diff(x)
        self._cum = np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(x))])
        self.G = float(self._cum[-1])

    def _segment(self, k: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self.x, k, side="right") - 1, 0, self.x.size - 2)

    def traction(self, k):
        k = _as_array(k)
        return np.interp(k, self.x, self.f, right=0.0)

    def slope(self, k):
        k = _as_array(k)
        s = self._slopes[self._segment(k)]
        return np.where(k >= self.delta_c, 0.0, s)

    def work(self, k):
        k = _as_array(k)
        i = self._segment(k)
        kk = np.minimum(k, self.delta_c)
        w = self._cum[i] + 0.5 * (self.f[i] + np.interp(kk, self.x, self.f)) * (kk - self.x[i])
        return np.where(k >= self.delta_c, self.G, w)

    def secant(self, k):
        k = _as_array(k)
        safe = np.where(k > self.delta_e, k, 1.0)
        return np.where(k > self.delta_e, self.traction(k) / safe, self.K0)


# ---------------------------------------------------------------------------------
# Uncoupled laws
# ---------------------------------------------------------------------------------
class UncoupledLaw(CohesiveLaw):
    """Normal and shear behaviour independent, each with its own damage.

    Subclasses set ``self.normal`` and ``self.shear`` (:class:`Envelope`).
    History: ``kappa_n`` (largest positive normal opening) and ``kappa_t``
    (largest ``|delta_t|``). For ``0 <= delta_n``::

        t_n = S_n(kappa_n) * delta_n,   S(k) = f(k) / k  (damaged secant)

    so unloading goes linearly to the origin and reloading follows the same
    line back to the envelope; in compression ``t_n = penalty K0_n delta_n``.
    In shear ``t_t = S_t(kappa_t) * delta_t`` (odd in ``delta_t``). The
    tangent is the envelope slope ``f'`` on the loading branch
    (``|delta| > kappa``) and the secant otherwise. The damage of each mode is
    ``1 - S(kappa) / K0``; :meth:`damage` is the larger of the two and a point
    is broken when either mode has failed (its whole fracture energy
    dissipated).
    """

    history = ("kappa_n", "kappa_t")
    normal: Envelope
    shear: Envelope

    def evaluate(self, delta_n, delta_t, state):
        dn, dt, kn_old, kt_old = self._broadcast(delta_n, delta_t, state, self.history)
        nrm, shr = self.normal, self.shear
        dnp = np.maximum(dn, 0.0)
        kn = np.maximum(kn_old, dnp)
        Sn = nrm.secant(kn)
        comp = dn < 0.0
        Kp = self.penalty * nrm.K0
        t_n = np.where(comp, Kp * dn, Sn * dn)
        Dnn = np.where(comp, Kp, np.where(dnp > kn_old, nrm.slope(dnp), Sn))

        adt = np.abs(dt)
        kt = np.maximum(kt_old, adt)
        St = shr.secant(kt)
        t_t = St * dt
        Dtt = np.where(adt > kt_old, shr.slope(adt), St)

        D = np.zeros((2, 2) + dn.shape)
        D[0, 0] = Dnn
        D[1, 1] = Dtt
        return t_n, t_t, D, {"kappa_n": kn, "kappa_t": kt}

    def dissipated_energy(self, state):
        return self.normal.dissipated(state["kappa_n"]) + self.shear.dissipated(state["kappa_t"])

    def damage_n(self, state) -> np.ndarray:
        """Damage of the normal mode, ``1 - S_n / K0_n``."""
        return np.clip(1.0 - self.normal.secant(_as_array(state["kappa_n"])) / self.normal.K0, 0.0, 1.0)

    def damage_t(self, state) -> np.ndarray:
        """Damage of the shear mode, ``1 - S_t / K0_t``."""
        return np.clip(1.0 - self.shear.secant(_as_array(state["kappa_t"])) / self.shear.K0, 0.0, 1.0)

    def damage(self, state):
        return np.maximum(self.damage_n(state), self.damage_t(state))

    def is_broken(self, state):
        return (_as_array(state["kappa_n"]) >= self.normal.delta_c) | \
            (_as_array(state["kappa_t"]) >= self.shear.delta_c)

    @property
    def initial_stiffness(self) -> float:
        return self.normal.K0

    @property
    def initial_stiffness_t(self) -> float:
        return self.shear.K0

    @property
    def onset_opening(self) -> float:
        """Normal opening where the normal envelope stops being linear (or peaks)."""
        return self.normal.delta_e

    @property
    def onset_sliding(self) -> float:
        """Sliding where the shear envelope stops being linear (or peaks)."""
        return self.shear.delta_e

    @property
    def critical_opening(self) -> float:
        """Normal opening at which the normal mode is broken."""
        return self.normal.delta_c

    @property
    def critical_sliding(self) -> float:
        """Sliding at which the shear mode is broken."""
        return self.shear.delta_c


def stiffness_or_onset(K0: float | None, delta_0: float | None, strength: float, delta_c: float,
                       *, K_name: str = "K0", d_name: str = "delta_0", default_ratio: float = 0.01) -> float:
    """Initial stiffness from either ``K0`` or the onset opening ``delta_0``.

    With neither, ``delta_0 = default_ratio * delta_c``. The onset opening must
    be below ``delta_c`` (otherwise the law would have no softening branch).

    Raises
    ------
    ParameterError
        If both are given, or the resulting onset is not below ``delta_c``.
    """
    if K0 is not None and delta_0 is not None:
        raise ParameterError(d_name, delta_0, f"None when {K_name} is given (give {K_name} or {d_name}, not both)")
    if K0 is not None:
        K = number(K_name, K0, gt=strength / delta_c)
    elif delta_0 is not None:
        d0 = number(d_name, delta_0, gt=0.0, lt=delta_c)
        K = strength / d0
    else:
        K = strength / (default_ratio * delta_c)
    if not math.isfinite(K):  # pragma: no cover - guarded above
        raise ParameterError(K_name, K0, "a finite stiffness")
    return K
