"""Plate with a central, possibly inclined, straight crack under uniaxial tension."""
from __future__ import annotations

import math

from ..errors import ParameterError
from ..geometry import CrackPath, Domain
from .base import Displacement, Param, Problem, Traction
from .mirror import MirrorMixin
from .measures import mean_boundary_displacement as mean


class CenterCrack(MirrorMixin, Problem):
    """A ``W`` x ``H`` plate with a central crack of half-length ``a`` at ``beta_deg`` from x.

    Uniaxial remote stress ``sigma`` along y on the top and bottom edges;
    rigid motion is removed at the bottom corners (no reactions arise).

    References: for beta = 0, Koiter/Tada's width correction
    ``K_I = sigma sqrt(pi a) [1 - 0.025 (2a/W)^2 + 0.06 (2a/W)^4] sqrt(sec(pi a / W))``
    (Tada, Paris & Irwin 2000, 2.1, 0.1% for H/W >= 3); in an infinite plate
    ``K_I = sigma sqrt(pi a) cos^2(beta)``, ``K_II = sigma sqrt(pi a) sin(beta) cos(beta)``
    at the tip on the +x side.
    """

    name = "center-crack"
    description = "plate with an inclined central crack under uniaxial tension"
    source = "Tada, Paris & Irwin (2000), The Stress Analysis of Cracks Handbook, 2.1 and 1.7"
    parameters = {
        "W": Param(1.0, "width", gt=0.0),
        "H": Param(3.0, "height", gt=0.0),
        "a": Param(0.1, "half crack length", gt=0.0),
        "beta_deg": Param(0.0, "crack angle from the x axis (deg)", ge=-90.0, le=90.0),
        "sigma": Param(1.0, "remote stress along y"),
        **Problem.elastic_parameters(),
        **Problem.mesh_parameters(0.1, 0.002),
        "mirror": Param(False, "build the mirror image (about the vertical axis)"),
    }

    def check(self) -> None:
        b = math.radians(self.beta_deg)
        half_w = self.a * abs(math.cos(b))
        half_h = self.a * abs(math.sin(b))
        if not (half_w < self.W / 2 and half_h < self.H / 2):
            raise ParameterError("a", self.a, "a crack that fits inside the plate")

    def base_domain(self) -> Domain:
        W, H = self.W, self.H
        return Domain.rectangle(-W / 2, -H / 2, W / 2, H / 2,
                                points={"corner_left": (-W / 2, -H / 2), "corner_right": (W / 2, -H / 2)})

    def base_cracks(self) -> list[CrackPath]:
        return [CrackPath.centered((0.0, 0.0), self.a, math.radians(self.beta_deg))]

    def boundary_conditions(self) -> list:
        s = self.sigma
        return [Traction("top", (0.0, s)), Traction("bottom", (0.0, -s)),
                Displacement("corner_left", 0.0, 0.0), Displacement("corner_right", uy=0.0)]

    def load_measure(self, sol) -> tuple[float, float]:
        """End force ``sigma W`` (per unit thickness) and the elongation between the ends."""
        return self.sigma * self.W, mean(sol, "top") - mean(sol, "bottom")

    def reference_validity(self) -> str:
        """Why :meth:`reference_K` does not hold for these parameters (empty if it does).

        ``beta = 0``: the finite-width formula is stated to 0.1% for ``H/W >= 3``.
        Inclined: the infinite-plate formula; its error grows like the
        finite-width factor ``sqrt(sec(pi a / W)) - 1`` of the straight crack,
        which is flagged above 0.5% (``2a/W`` above about 0.16).
        """
        if self.beta_deg == 0.0:
            if self.H < 3.0 * self.W:
                return f"the finite-width formula needs H/W >= 3 (H/W = {self.H / self.W:.3g})"
            return ""
        width_effect = math.sqrt(1.0 / math.cos(math.pi * self.a / self.W)) - 1.0
        if width_effect > 5e-3:
            return (f"the infinite-plate formula of the inclined crack is off by about {100 * width_effect:.2g}% "
                    f"at 2a/W = {2 * self.a / self.W:.3g} (finite-width factor of the straight crack)")
        return ""

    def reference_K(self) -> tuple[float, float]:
        """Handbook K at the tip on the +x side (finite-width factor for beta = 0 only)."""
        b = math.radians(self.beta_deg)
        k0 = self.sigma * math.sqrt(math.pi * self.a)
        if self.beta_deg == 0.0:
            r = 2 * self.a / self.W
            return k0 * (1 - 0.025 * r**2 + 0.06 * r**4) * math.sqrt(1 / math.cos(math.pi * self.a / self.W)), 0.0
        return k0 * math.cos(b) ** 2, k0 * math.sin(b) * math.cos(b)
