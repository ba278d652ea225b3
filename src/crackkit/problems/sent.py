"""Single edge notched tension (SENT) specimen."""
from __future__ import annotations

import math

from ..errors import ParameterError
from ..geometry import CrackPath, Domain
from .base import Displacement, Param, Problem, Traction
from .mirror import MirrorMixin
from .measures import mean_boundary_displacement as mean


class SENT(MirrorMixin, Problem):
    """Single edge notched tension: a ``W`` x ``H`` strip with an edge crack of length ``a``.

    The crack runs from the left edge at mid-height; the remote stress
    ``sigma`` pulls both ends. Rigid motion is removed at the mid-point of the
    right edge (both components) and at its top corner (x only), which carry
    no reaction since the load is self-equilibrated. ``mirror=true`` builds
    the mirror image (crack from the right edge).

    Reference: Tada, Paris & Irwin, *The Stress Analysis of Cracks Handbook*,
    3rd ed. (2000), p. 52: ``K_I = sigma sqrt(pi a) F(a/W)`` with
    ``F = sqrt(2W/(pi a) tan(pi a/2W)) [0.752 + 2.02 a/W + 0.37 (1 - sin(pi a/2W))^3] / cos(pi a/2W)``
    (0.5% for any a/W, H/W >= 2 with free ends).
    """

    name = "sent"
    description = "single edge notched tension strip"
    source = "Tada, Paris & Irwin (2000), The Stress Analysis of Cracks Handbook, 2.11"
    parameters = {
        "W": Param(1.0, "width", gt=0.0),
        "H": Param(4.0, "total height", gt=0.0),
        "a": Param(0.3, "crack length", gt=0.0),
        "sigma": Param(1.0, "remote stress on both ends"),
        **Problem.elastic_parameters(),
        **Problem.mesh_parameters(0.08, 0.004),
        "mirror": Param(False, "build the mirror image (crack from the right edge)"),
    }

    def check(self) -> None:
        if not self.a < self.W:
            raise ParameterError("a", self.a, f"a crack length < W = {self.W:g}")

    def base_domain(self) -> Domain:
        W, H = self.W, self.H
        return Domain.rectangle(0.0, -H / 2, W, H / 2, names=("bottom", "right", "top", "left"),
                                points={"anchor": (W, 0.0), "corner": (W, H / 2)})

    def base_cracks(self) -> list[CrackPath]:
        return [CrackPath.straight((0.0, 0.0), (self.a, 0.0))]

    def boundary_conditions(self) -> list:
        s = self.sigma
        return [Traction("top", (0.0, s)), Traction("bottom", (0.0, -s)),
                Displacement("anchor", 0.0, 0.0), Displacement("corner", ux=0.0)]

    def load_measure(self, sol) -> tuple[float, float]:
        """End force ``sigma W`` (per unit thickness) and the elongation between the ends."""
        return self.sigma * self.W, mean(sol, "top") - mean(sol, "bottom")

    def reference_validity(self) -> str:
        """Why :meth:`reference_K` does not hold for these parameters (empty if it does).

        Tada's formula is stated to 0.5% for any ``a/W`` with ``H/W >= 2`` and
        free (uniformly loaded) ends. Near ``a/W = 1`` it tends to the
        deep-crack limit ``K_I = 3.975 M / b^1.5`` of the ligament ``b = W -
        a`` under the moment ``M = sigma W a / 2`` (0.22% below it at
        ``a/W = 0.999``), so it holds there too; only ``H/W < 2`` is outside.
        """
        if self.H < 2.0 * self.W:
            return f"Tada's SENT formula needs H/W >= 2 (H/W = {self.H / self.W:.3g})"
        return ""

    def reference_K(self) -> tuple[float, float]:
        """Tada's K_I (and K_II = 0) for this geometry."""
        a, W = self.a, self.W
        x = math.pi * a / (2 * W)
        F = math.sqrt(math.tan(x) / x) * (0.752 + 2.02 * a / W + 0.37 * (1 - math.sin(x)) ** 3) / math.cos(x)
        return self.sigma * math.sqrt(math.pi * a) * F, 0.0
