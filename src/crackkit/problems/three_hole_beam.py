"""Asymmetrically notched three-point bending beam with three holes (Bittencourt et al. 1996)."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import CrackPath, Domain, Hole
from .base import Displacement, Param, PointForce, Problem
from .mirror import MirrorMixin
from .measures import point_deflection

#: Beam length and depth (in).
LENGTH, DEPTH = 20.0, 8.0
#: Support and load abscissae (in), origin at the bottom-left corner.
SUPPORT_LEFT_X, SUPPORT_RIGHT_X, LOAD_X = 1.0, 19.0, 10.0
#: Hole centres (in) and radius (diameter 0.5 in), bottom to top.
HOLES = ((6.0, 2.75), (6.0, 4.75), (6.0, 6.75))
HOLE_RADIUS = 0.25
#: The two experimental notch configurations: (notch_x, notch_depth) in inches.
CONFIGURATIONS = {"A": (5.0, 1.5), "B": (4.0, 1.0)}


class ThreeHoleBeam(MirrorMixin, Problem):
    """A 20 x 8 in beam in asymmetric three-point bending, with a bottom notch and three holes.

    Geometry in inches, origin at the bottom-left corner (the configuration
    tested in PMMA by Ingraffea & Grigoriu (1990) and analysed by Bittencourt,
    Wawrzynek, Ingraffea & Sousa (1996))::

          y
          ^            P (load point (10, 8), downwards)
        8 +------------------v-----------------+
          |      o (6, 6.75)                   |
          |      o (6, 4.75)   holes: diameter 0.5
          |      o (6, 2.75)                   |
          |   |  notch: (notch_x, 0) to (notch_x, notch_depth)
        0 +-^-|---------------------------------^-+--> x
            1 notch_x                           19      20
          pin (1, 0)                  roller (19, 0)

    The notch is modelled as a straight edge crack (zero width) normal to the
    bottom face. The supports are a pin at ``(1, 0)`` and a roller
    (``u_y = 0``) at ``(19, 0)``; the load ``P`` (per unit thickness) acts
    downwards at ``(10, 8)``. The problem is statically determinate and all
    holes are traction-free, so the SIFs and paths do not depend on ``E`` or
    ``nu``. The mesh is refined around the load and support points (so that
    their singular fields are resolved and do not pollute the solution) and
    around the holes.

    The two experimental configurations (Bittencourt et al. 1996):

    ``A``: ``notch_x = 5``, ``notch_depth = 1.5`` (5 in left of mid-span);
    ``B``: ``notch_x = 4``, ``notch_depth = 1.0`` (6 in left of mid-span), the
    default, also used by Ambati, Gerasimov & De Lorenzis (2015, Comput. Mech.
    55:383-405, section 4.5) for phase-field validation. Both are in the
    module constant ``CONFIGURATIONS``.

    In both tests the crack curves towards the load point, i.e. towards the
    holes, and runs into one of them (see ``benchmarks/data/`` for what is
    known of the paths). ``mirror=true`` builds the mirror image about
    ``x = 10`` (holes and notch on the right).

    References
    ----------
    Bittencourt, T.N., Wawrzynek, P.A., Ingraffea, A.R., Sousa, J.L. (1996),
    "Quasi-automatic simulation of crack propagation for 2D LEFM problems",
    Eng. Fract. Mech. 55:321-334.
    Ingraffea, A.R., Grigoriu, M. (1990), "Probabilistic fracture mechanics: a
    validation of predictive capability", Report 90-8, Dept. of Structural
    Engineering, Cornell University.
    """

    name = "three-hole-beam"
    description = "asymmetrically notched three-point bending beam with three holes (PMMA, in)"
    source = ("Bittencourt, Wawrzynek, Ingraffea & Sousa (1996), Eng. Fract. Mech. 55:321-334; "
              "experiments of Ingraffea & Grigoriu (1990)")
    parameters = {
        "notch_x": Param(4.0, "abscissa of the notch from the left end (in); 4 or 5 in the tests", gt=0.0,
                         lt=LENGTH),
        "notch_depth": Param(1.0, "depth of the notch (in); 1.0 or 1.5 in the tests", gt=0.0, lt=DEPTH),
        "P": Param(1.0, "load per unit thickness at (10, 8), downwards", gt=0.0),
        **Problem.elastic_parameters(E=4.5e5, nu=0.3, plane="stress"),
        **Problem.mesh_parameters(0.4, 0.01),
        "mirror": Param(False, "build the mirror image about x = 10 (notch and holes on the right)"),
    }

    def check(self) -> None:
        x, d = self.notch_x, self.notch_depth
        gap = 0.1  # in: keep the notch mouth clear of the supports and the tip clear of the holes
        for name, xs in (("left support", SUPPORT_LEFT_X), ("right support", SUPPORT_RIGHT_X)):
            if abs(x - xs) < gap:
                raise ParameterError("notch_x", x, f"a notch at least {gap:g} in from the {name} at x = {xs:g}")
        if not (gap <= x <= LENGTH - gap):
            raise ParameterError("notch_x", x, f"a notch between x = {gap:g} and {LENGTH - gap:g}")
        if not d <= DEPTH - 1.0:
            raise ParameterError("notch_depth", d, f"a depth <= {DEPTH - 1.0:g} (the beam is {DEPTH:g} deep)")
        for cx, cy in HOLES:
            # distance from the hole centre to the notch segment (x, 0)-(x, d): only a notch that
            # is too deep can come close to a hole (the holes are above the bottom face)
            dist = math.hypot(cx - x, cy - min(max(cy, 0.0), d))
            if dist < HOLE_RADIUS + gap:
                raise ParameterError("notch_depth", d, f"a notch whose tip stays {gap:g} in clear of the hole "
                                                       f"at ({cx:g}, {cy:g}) (radius {HOLE_RADIUS:g})")
        if not self.h_tip <= self.h:
            raise ParameterError("h_tip", self.h_tip, f"an element size <= h = {self.h:g}")

    # -- geometry -------------------------------------------------------------------
    def base_domain(self) -> Domain:
        holes = tuple(Hole(c, HOLE_RADIUS, f"hole{k + 1}") for k, c in enumerate(HOLES))
        points = {"support_left": (SUPPORT_LEFT_X, 0.0), "support_right": (SUPPORT_RIGHT_X, 0.0),
                  "load": (LOAD_X, DEPTH)}
        return Domain.rectangle(0.0, 0.0, LENGTH, DEPTH, holes=holes, points=points)

    def base_cracks(self) -> list[CrackPath]:
        return [CrackPath.straight((self.notch_x, 0.0), (self.notch_x, self.notch_depth))]

    def boundary_conditions(self) -> list:
        return [PointForce("load", fy=-self.P),
                Displacement("support_left", 0.0, 0.0),
                Displacement("support_right", uy=0.0)]

    def load_measure(self, sol) -> tuple[float, float]:
        """The load ``P`` and the load point's downward displacement (the supports do not move vertically)."""
        return self.P, point_deflection(sol, "load")

    def mesh_controls(self) -> dict:
        """Tip grading plus local refinement at the load/support points and around the holes."""
        h, h_tip = self.h, self.h_tip
        d = self.domain()
        hp = max(h_tip, h / 8.0)
        refine = [(x, y, hp, 2.0 * hp) for (x, y) in d.points.values()]
        hh = min(h, 2.0 * math.pi * HOLE_RADIUS / 24.0)  # 24 elements round each hole
        refine += [(hole.center[0], hole.center[1], hh, HOLE_RADIUS + 2.0 * hh) for hole in d.holes]
        return {"h": h, "h_tip": h_tip, "refine": refine}

    # -- helpers ----------------------------------------------------------------------
    def nearest_hole(self, xy) -> tuple[str, float]:
        """Name of, and distance to the rim of, the hole nearest to point ``xy``."""
        xy = np.asarray(xy, float)
        best = min(self.domain().holes, key=lambda h: float(np.hypot(*(xy - np.array(h.center)))))
        return best.name, float(np.hypot(*(xy - np.array(best.center))) - best.radius)
