"""Semi-circular bend (SCB) specimen with an inclined edge crack."""
from __future__ import annotations

import math

from ..errors import ParameterError
from ..geometry import CrackPath, Domain, Line
from .base import Displacement, Param, PointForce, Problem
from .mirror import MirrorMixin
from .measures import point_deflection


#: Chords of the polygonal arc. The arc is built of straight pieces because the
#: mesher currently adds each :class:`~crackkit.geometry.Arc`'s centre as a free
#: gmsh point, which becomes an orphan mesh node (singular stiffness). With 72
#: chords the sagitta is 2.4e-4 R, far below the element size, and the
#: straight-sided triangles are polygonal at element scale anyway.
ARC_SEGMENTS = 72


class SemiCircularBend(MirrorMixin, Problem):
    """Semi-circular disc of radius ``R`` in three-point bending, with an inclined edge crack.

    Geometry (origin at the centre of the flat edge, y up)::

                         P (load point, top of the arc, (0, R))
                         |
                      .--v--.
                   .'    /    '.          arc: x^2 + y^2 = R^2, y >= 0
                  /     /beta   \\
                 |     /         |        crack: from (0, 0) to
                 |    /          |          (a sin(beta), a cos(beta))
                 '---o-----------'        flat edge y = 0, -R <= x <= R
                  ^  (0,0)   ^
             (-S, 0)        (S, 0)        supports: pin at (-S, 0),
                                                    roller (u_y = 0) at (S, 0)

    The crack of length ``a`` starts at the centre of the flat edge and is
    inclined by ``beta_deg`` from the vertical (towards +x for positive
    angles; ``mirror=true`` tilts it towards -x). ``beta = 0`` is pure mode I;
    increasing ``beta`` adds mode II until ``K_I`` vanishes (pure mode II):
    for the default ratios ``S/R = 0.43``, ``a/R = 0.3`` this model gives
    ``K_I = 0`` at ``beta = 49.7 deg``, in line with the about 50 deg reported
    for the PMMA tests (for ``S/R = 0.5`` it stays positive up to 70 deg). The load
    ``P`` (per unit thickness, downwards) acts at the top of the arc; the
    supports are a pin and a roller, so the problem is statically determinate
    and the SIFs and paths do not depend on ``E`` or ``nu``.

    Results are reported in the normalisation of Ayatollahi and co-workers,
    ``K_I,II = P sqrt(pi a) / (2 R t) Y_I,II`` (with ``P / t`` the load per
    unit thickness); :meth:`geometry_factors` converts.

    References
    ----------
    Ayatollahi, M.R., Aliha, M.R.M., Hassani, M.M. (2006), "Mixed mode brittle
    fracture in PMMA - an experimental study using SCB specimens", Mater. Sci.
    Eng. A 417:348-356 (PMMA tests, kinked fracture paths, Y_I and Y_II vs beta).
    Ayatollahi, M.R., Aliha, M.R.M. (2007), "Wide range data for crack tip
    parameters in two disc-type specimens under mixed mode loading", Comput.
    Mater. Sci. 38:660-670 (tabulated Y_I, Y_II, T*).
    Kuruppu, M.D. et al. (2014), "ISRM-suggested method for determining the
    mode I static fracture toughness using semi-circular bend specimen", Rock
    Mech. Rock Eng. 47:267-274 (mode-I fit, see :meth:`reference_Y_I_mode_I`).

    Defaults: ``R = 50``, ``a = 15``, ``S = 21.5`` (mm; ``a/R = 0.3``,
    ``S/R = 0.43``), taken to be the dimensions of the PMMA specimens of
    Ayatollahi et al. (2006) - an assumption that could not be checked against
    the paper here, supported by the pure-mode-II angle above - and nominal
    PMMA constants (MPa, plane stress), which do not affect K.
    """

    name = "scb"
    description = "semi-circular bend specimen with an inclined edge crack (mixed mode I/II)"
    source = ("Ayatollahi, Aliha & Hassani (2006), Mater. Sci. Eng. A 417:348-356; "
              "Ayatollahi & Aliha (2007), Comput. Mater. Sci. 38:660-670")
    parameters = {
        "R": Param(50.0, "radius of the semi-disc", gt=0.0),
        "a": Param(15.0, "crack length, from the centre of the flat edge", gt=0.0),
        "S": Param(21.5, "half-span: distance of each support from the centre", gt=0.0),
        "beta_deg": Param(0.0, "crack angle from the vertical (deg); 0 = pure mode I", ge=0.0, lt=90.0),
        "P": Param(1.0, "load per unit thickness at the top of the arc (downwards)", gt=0.0),
        **Problem.elastic_parameters(E=2940.0, nu=0.38, plane="stress"),
        **Problem.mesh_parameters(5.0, 0.15),
        "mirror": Param(False, "build the mirror image (crack tilted towards -x)"),
    }

    def check(self) -> None:
        R, a, S = self.R, self.a, self.S
        if not a <= 0.8 * R:
            raise ParameterError("a", a, f"a crack length <= 0.8 R = {0.8 * R:g}")
        if not S <= 0.95 * R:
            raise ParameterError("S", S, f"a half-span <= 0.95 R = {0.95 * R:g}")
        if not S >= 0.1 * R:
            raise ParameterError("S", S, f"a half-span >= 0.1 R = {0.1 * R:g}")
        # the tip must not come too close to the flat edge
        b = math.radians(self.beta_deg)
        if not a * math.cos(b) >= 0.05 * R:
            raise ParameterError("beta_deg", self.beta_deg,
                                 f"an angle with a cos(beta) >= 0.05 R (at most "
                                 f"{math.degrees(math.acos(min(1.0, 0.05 * R / a))):.1f} deg for a = {a:g})")
        if not self.h_tip <= self.h:
            raise ParameterError("h_tip", self.h_tip, f"an element size <= h = {self.h:g}")

    # -- geometry -------------------------------------------------------------------
    def base_domain(self) -> Domain:
        R, S = self.R, self.S
        n = ARC_SEGMENTS
        ang = [math.pi * k / n for k in range(n + 1)]
        rim = [(R * math.cos(t), R * math.sin(t)) for t in ang]
        rim[n // 2] = (0.0, R)  # the load point exactly
        boundary = (Line((-R, 0.0), (R, 0.0), "flat"),
                    *(Line(rim[k], rim[k + 1], "arc") for k in range(n)))
        points = {"support_left": (-S, 0.0), "support_right": (S, 0.0), "load": (0.0, R)}
        return Domain(boundary, points=points)

    def base_cracks(self) -> list[CrackPath]:
        b = math.radians(self.beta_deg)
        return [CrackPath.straight((0.0, 0.0), (self.a * math.sin(b), self.a * math.cos(b)))]

    def boundary_conditions(self) -> list:
        return [PointForce("load", fy=-self.P),
                Displacement("support_left", 0.0, 0.0),
                Displacement("support_right", uy=0.0)]

    def load_measure(self, sol) -> tuple[float, float]:
        """The load ``P`` and the load point's downward displacement (the supports do not move vertically)."""
        return self.P, point_deflection(sol, "load")

    def mesh_controls(self) -> dict:
        """Tip grading plus local refinement around the load and support points."""
        h, h_tip = self.h, self.h_tip
        hp = max(h_tip, h / 8.0)
        refine = [(x, y, hp, 2.0 * hp) for (x, y) in self.domain().points.values()]
        return {"h": h, "h_tip": h_tip, "refine": refine}

    # -- reference values ---------------------------------------------------------------
    def geometry_factors(self, K_I: float, K_II: float) -> tuple[float, float]:
        """``(Y_I, Y_II)`` of SIFs: ``Y = K 2 R / (P sqrt(pi a))`` (P per unit thickness)."""
        f = 2.0 * self.R / (self.P * math.sqrt(math.pi * self.a))
        return K_I * f, K_II * f

    def reference_Y_I_mode_I(self) -> float:
        """Mode-I geometry factor of the ISRM suggested method (Kuruppu et al. 2014).

        ``Y' = -1.297 + 9.516 (S/R) - (0.47 + 16.457 (S/R)) (a/R) + (1.071 + 34.401 (S/R)) (a/R)^2``,
        with ``S`` the half-span; a fit to finite-element results for
        ``0.5 <= S/R <= 0.8`` and ``0.2 <= a/R <= 0.6`` (beta = 0 only).
        """
        s, b = self.S / self.R, self.a / self.R
        return -1.297 + 9.516 * s - (0.47 + 16.457 * s) * b + (1.071 + 34.401 * s) * b * b
