"""Wedge splitting with a crack that grows by cohesive insertion (verification of ``contact-growth``).

:class:`WedgeGrowth` is :class:`~crackkit.problems.wedge_splitting.WedgeSplitting`
(rigid wedge, Coulomb friction on the groove faces, cohesive zone ahead of a
traction-free pre-crack) with two changes: the cohesive part of the crack
starts short (``ligament``) and grows by insertion along the direction the
criterion picks (:func:`crackkit.analyses.contact_growth.grow_contact`), and the
wedge's axis of travel can be tilted by ``tilt_deg`` from the vertical
(positive: the wedge moves down and towards ``+x``), which loads the two
halves unequally. The mesh is built by gmsh on the whole block around the
current path (not mirrored: the path need not stay on the axis).

What the asymmetry predicts: with ``tilt_deg > 0`` the wedge presses the
right load face harder than the left, ``H_right > H_left``; the net
horizontal force ``H_right - H_left > 0`` on the part above the tip is
carried by shear through the ligament, ``int sigma_xy dx > 0`` below the tip,
so in the tip frame (forward ``-y``, left ``+x``) ``sigma_12 = -sigma_xy < 0``:
``K_II < 0``, and every criterion of the MTS/MSED family kinks to
``theta > 0``, towards ``+x`` (the side the wedge moves to).

Not a built-in problem yet.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from ..errors import ParameterError
from .base import Param
from .wedge_splitting import WedgeSplitting
from ..geometry import CrackPath, Domain, Line
from ..cohesive.model import CohesiveCrack
from ..mesh import build_mesh
from ..contact import Body, Fix, PairSpec, RigidSurface
from ..contact.cohesive import CohesiveSpec
from ..contact.solver import ContactSetup

__all__ = ["WedgeGrowth"]


class WedgeGrowth(WedgeSplitting):
    """Rigid wedge (optionally tilted travel) splitting a block; the cohesive crack grows by insertion.

    Parameters
    ----------
    See ``parameters`` (those of :class:`WedgeSplitting` and ``tilt_deg``,
    ``da``, ``insertions``, ``r_c``).
    """

    name = "wedge-growth"
    analysis = "contact-growth"
    description = "rigid wedge splitting a grooved block, the cohesive crack grown by insertion (verification)"
    source = ("energy balance W = U_S + U_coh + U_G + U_f (+ remesh); dU_G = G_c dL in steady growth; "
              "mirror symmetry; sign of the kink under a tilted wedge")
    parameters = {
        **WedgeSplitting.parameters,
        "ligament": Param(0.1, "initial cohesive segment below the pre-crack (grown by insertion)", gt=0.0),
        "sigma_max": Param(14.0, "cohesive strength", gt=0.0),
        "travel": Param(0.1, "travel of the wedge at t = 1 (along its tilted axis)", gt=0.0),
        "steps": Param(10, "increments of the wedge travel", ge=1),
        "tilt_deg": Param(0.0, "tilt of the wedge's axis of travel from the vertical, degrees (> 0: towards +x)",
                          ge=-20.0, le=20.0),
        "da": Param(None, "length of an inserted cohesive segment (default 2 h_cohesive)", gt=0.0, kind="float",
                    optional=True),
        "insertions": Param(12, "largest number of insertions", ge=0),
        "r_c": Param(None, "sampling radius of the field criteria (default 4 h_cohesive)", gt=0.0, kind="float",
                     optional=True),
    }

    def check(self) -> None:
        super().check()
        xc, yc = self.groove_corner()
        xf = xc - (yc - (self.y_mouth + self.tip_clearance)) * math.tan(self.alpha)
        shift = self.travel * abs(math.sin(math.radians(self.tilt_deg)))
        if not shift < xc - xf:
            raise ParameterError("tilt_deg", self.tilt_deg, f"a sideways travel travel*|sin(tilt)| = {shift:.4g} "
                                 f"smaller than the clearance {xc - xf:.4g} of the blunt tip to the slot walls")
        if self.da is None:
            self.params["da"] = 2.0 * self.h_cohesive

    # -- geometry ------------------------------------------------------------------
    def domain(self):
        """The whole block with its groove; named point ``centre`` (0, 0) holds ``u_x``."""
        W2, H, ym = 0.5 * self.W, self.H, self.y_mouth
        xc, yc = self.groove_corner()
        b = xc + self.load_face * math.tan(self.alpha)
        c = [(-W2, 0.0), (W2, 0.0), (W2, H), (b, H), (xc, yc), (xc, ym), (0.0, ym), (-xc, ym), (-xc, yc), (-b, H),
             (-W2, H)]
        names = ["bottom", "right", "top", "load_right", "groove_right", "slot_bottom", "slot_bottom",
                 "groove_left", "load_left", "top", "left"]
        return Domain(tuple(Line(c[i], c[(i + 1) % len(c)], names[i]) for i in range(len(c))),
                      points={"centre": (0.0, 0.0)})

    def growing_cracks(self) -> list:
        """The initial crack: mouth, pre-crack tip, end of the short cohesive segment; grows at its tip."""
        path = CrackPath(np.array([[0.0, self.y_mouth], [0.0, self.y_precrack_tip], [0.0, self.y_tip]]))
        return [CohesiveCrack(path, free=self.free_part(), grow_ends=(-1,))]

    def crack_mesh(self, cracks: Sequence):
        """gmsh mesh of the block around the paths: ``h_cohesive`` along the crack and at its tip."""
        hc = self.h_cohesive
        xc, yc = self.groove_corner()
        b = xc + self.load_face * math.tan(self.alpha)
        n_lf = max(int(math.ceil(self.load_face / (1.5 * hc))), 1)
        refine = [(sx * (xc + s * (b - xc)), yc + s * (self.H - yc), hc, hc)
                  for s in np.linspace(0.0, 1.0, n_lf + 1) for sx in (-1.0, 1.0)]
        r_c = self.r_c if self.r_c is not None else 4.0 * hc
        return build_mesh(self.domain(), [c.path for c in cracks], h=self.h, h_tip=hc, h_crack=hc,
                          tip_radius=1.5 * max(r_c, self.params.get("da") or 2.0 * hc), refine=refine,
                          growth=self.growth)

    # -- model -----------------------------------------------------------------------
    def wedge(self):
        """The rigid wedge of :class:`WedgeSplitting`, travelling along its tilted axis."""
        rs = super().wedge()
        tr, a = self.travel, math.radians(self.tilt_deg)
        return RigidSurface(rs.name, rs.points, side=rs.side,
                            motion=lambda t: (tr * math.sin(a) * min(max(t, 0.0), 1.0),
                                              -tr * math.cos(a) * min(max(t, 0.0), 1.0)))

    def contact_setup(self, cracks: Sequence | None = None):
        """The setup for the given crack paths (default the initial ones)."""
        cracks = list(self.growing_cracks() if cracks is None else cracks)
        mesh = self.crack_mesh(cracks)
        specs = [CohesiveSpec(self.cohesive_law(), crack=k, free=c.free) for k, c in enumerate(cracks)]
        gel = Body("gel", mesh, self.material(), [Fix("bottom", uy=0.0), Fix("centre", ux=0.0)],
                   element=self.element, large_deformation=self.large_deformation, cohesive=specs)
        pair = PairSpec("gel", ["load_left", "load_right", "groove_left", "groove_right", "top"], "wedge",
                        mu=self.mu, penalty_factor=self.penalty_factor, name="wedge")
        return ContactSetup([gel], [pair], [self.wedge()], t_end=1.0, steps=self.steps)

    # -- measures --------------------------------------------------------------------
    def contact_force(self, model) -> float:
        """Push ``P`` on the wedge along its axis of travel (from the last evaluated contact points)."""
        pts = model.pairs[0].last
        if pts is None or len(pts.p) == 0:
            return 0.0
        f = (pts.wj * pts.p)[:, None] * pts.normal - (pts.wj * pts.tau)[:, None] * pts.tangent
        a = math.radians(self.tilt_deg)
        return float(f.sum(axis=0) @ np.array([math.sin(a), -math.cos(a)]))

    def contact_displacement(self, t: float) -> float:
        """Penetration of the wedge along its axis."""
        return self.travel * min(max(float(t), 0.0), 1.0)

    def broken_length(self, body) -> float:
        """Broken length below the pre-crack tip (see :meth:`WedgeSplitting.broken_length`)."""
        return super().broken_length(body)

    def contact_summary(self, result) -> dict:
        f = self.wedge_forces(result.model.pairs[0])
        return {"H_left": f["H_left"], "H_right": f["H_right"], "P": f["P"]}


