"""How much of the criterion's kink a growth step lays: the criterion's, or a secant on local symmetry.

A criterion picks the kink ``theta`` at the tip in the state it sees; an
explicit step lays the next segment along ``direction + theta``. Where the
load itself turns the crack back between two steps (a tool that follows the
tip, such as a needle whose apex sits a fraction of a millimetre behind the
cohesive tip: a segment laid at an angle to its axis is wedged unequally and
the next reading asks for the opposite kink), the kink the next reading asks
for grows with the angle just laid, ``theta_next = -k (phi - phi_*)``; for
``k > 2`` the explicit step over-corrects and the kinks alternate with a
growing amplitude (ratio ``1 - k``), for ``k > 1`` they alternate.

:class:`SecantKink` (``kink_control="secant"``) treats the criterion's kink at
the next onset as a function of the direction laid and lays the root of the
secant through the last two onsets of the same tip: with the directions
``phi_0, phi_1`` laid before the onsets that asked for ``theta_1, theta_2``
(``theta`` read in the frame of the segment it kinks), ``k = -(theta_2 -
theta_1) / (phi_1 - phi_0)`` and the kink laid is ``theta_2 / k``. The
criterion's own linear response to a kink has ``k = 1`` (``k_II`` after a
kink ``theta`` from a tip with ``K_II`` is ``K_II + theta K_I / 2``), so a
load that does not turn the crack gives back the criterion's kink; ``k`` is
kept within ``[1, k_max]`` (never more than the criterion asks for, never
against it), and the last ``k`` of the tip is kept while the directions laid
differ by less than ``min_turn`` (their difference would be the readings'
noise). The first two onsets of a tip lay the criterion's kink.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ParameterError

__all__ = ["KINK_CONTROLS", "CriterionKink", "KinkStep", "SecantKink", "make_kink_control"]

#: The kink controls: ``"criterion"`` lays the criterion's kink, ``"secant"`` :class:`SecantKink`.
KINK_CONTROLS = ("criterion", "secant")


@dataclass(frozen=True)
class KinkStep:
    """One step's kink: what the criterion asked for and what is laid.

    Attributes
    ----------
    theta : float
        The criterion's kink (rad).
    laid : float
        The kink laid (rad).
    k : float
        The response of the criterion's kink to the direction laid (1: the criterion's own).
    """

    theta: float
    laid: float
    k: float


@dataclass
class SecantKink:
    """Secant control of the kink at every tip (see the module).

    Parameters
    ----------
    k_max : float
        Largest response ``k`` (the smallest fraction ``1 / k_max`` of the criterion's kink laid).
    min_turn : float
        Smallest difference of the directions laid (rad) from which ``k`` is re-estimated.
    """

    k_max: float = 10.0
    min_turn: float = math.radians(0.1)
    _last: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if not self.k_max >= 1.0:
            raise ParameterError("k_max", self.k_max, ">= 1")
        if not self.min_turn > 0.0:
            raise ParameterError("min_turn", self.min_turn, "> 0")

    def step(self, tip: object, direction: float, theta: float) -> KinkStep:
        """The kink to lay at ``tip`` (any hashable key) whose segment points along ``direction``.

        Parameters
        ----------
        tip : hashable
            Which tip (the same key at every step of it).
        direction : float
            Direction of the tip's last segment (rad), the frame of ``theta``.
        theta : float
            The criterion's kink (rad).

        Returns
        -------
        KinkStep
        """
        k = 1.0
        prev = self._last.get(tip)
        if prev is not None:
            k = prev["k"]
            turn = _wrap(direction - prev["direction"])
            if abs(turn) >= self.min_turn:
                k = min(max(-(theta - prev["theta"]) / turn, 1.0), self.k_max)
        laid = theta / k
        self._last[tip] = {"direction": direction, "theta": theta, "k": k}
        return KinkStep(theta, laid, k)


class CriterionKink:
    """The criterion's kink, laid as it is (``kink_control="criterion"``)."""

    def step(self, tip: object, direction: float, theta: float) -> KinkStep:
        """``KinkStep(theta, theta, 1)``."""
        return KinkStep(theta, theta, 1.0)


def make_kink_control(name: str) -> SecantKink | CriterionKink:
    """The kink control named ``name`` (:data:`KINK_CONTROLS`)."""
    if name == "secant":
        return SecantKink()
    if name == "criterion":
        return CriterionKink()
    raise ParameterError("kink_control", name, f"one of {', '.join(KINK_CONTROLS)}")


def _wrap(angle: float) -> float:
    """``angle`` in ``(-pi, pi]``."""
    return math.atan2(math.sin(angle), math.cos(angle))
