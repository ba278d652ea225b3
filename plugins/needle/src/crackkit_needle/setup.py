"""The needle-in-gelatine contact setup: bodies, walls, pairs and schedule (plane strain).

The needle (:class:`~crackkit_needle.geometry.NeedleGeometry`) starts with
its tip inserted by ``notch_depth`` into the gelatine block
(:class:`~crackkit_needle.geometry.GelBlock`), in a notch of exactly its
shape (the puncture: the flanks touch without gap or pressure, a conforming
start; a closed crack mouth under the rounded tip makes the first contact
chatter, the Newton iterations stall). A cohesive crack of length ``a_cz``
runs ahead of the notch root along the axis. The needle is pushed down by
``depth`` (its top edge:
``u_y = -depth t``, ``u_x = 0``, the insertion fixture), guided above the gel
by two fixed frictionless rigid walls along its flanks. Contact: the gel's
crack faces and top are the slave surface, the needle the master (the other
way round the gel's mouth corners sink between the needle's points), Coulomb
friction ``mu``; needle flanks against the walls without friction. The block's
lateral sides are pinned and its bottom is on rollers.

Units are the user's (the defaults are N, mm, MPa: ``E = 0.0148`` MPa is
14.8 kPa, ``G_c = 1.1e-3`` N/mm is 1.1 J/m^2).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from crackkit.errors import ParameterError
from crackkit.geometry import CrackPath
from crackkit.validate import choice, number

from .geometry import GelBlock, NeedleGeometry

__all__ = ["NeedleSetup"]


@dataclass(frozen=True)
class NeedleSetup:
    """Parameters of the needle-insertion model; :meth:`contact_setup` builds the contact problem."""

    needle: NeedleGeometry = field(default_factory=NeedleGeometry)
    block: GelBlock = field(default_factory=GelBlock)
    E_gel: float = 0.0148
    nu_gel: float = 0.475
    E_needle: float = 16 * 0.0148
    nu_needle: float = 0.475
    Gc: float = 1.1e-3
    sigma_max: float = 0.003
    law: str = "bilinear"
    mu: float = 0.3
    notch_depth: float = 2.0
    a_cz: float = 2.0
    depth: float = 10.0
    steps: int = 40
    h_gel: float = 10.0
    h_crack: float = 0.25
    h_needle: float = 1.0
    h_needle_tip: float = 0.15
    large_deformation: bool = False
    penalty_factor: float = 10.0
    #: augmented Lagrangian on the needle-gel pair: deepest penetration over the gel's element size
    #: (``None``: pure penalty)
    penetration_tol: float | None = None
    #: radius of the rounded corners of the gel's mouth (0: sharp)
    mouth_radius: float = 0.0
    #: element size around the rounded mouth corners (``None``: ``mouth_radius / 3``, at most
    #: ``h_crack``): the lip is stretched round the needle's bevel and dragged down by friction, and
    #: one element across its arc distorts first (``benchmarks/README.md``, "The mouth")
    h_mouth: float | None = None
    #: master geometry of the needle-gel pair: ``"hermite"``, the needle's outline C1-smoothed (its tip
    #: arc and the bevel-flank vertices; the step of an offset tip stays sharp), or ``"none"``, its facets.
    #: Gel points sliding round the faceted tip switch facet at its vertices, where the normal jumps, from
    #: one Newton iteration to the next and the iteration orbits the kink
    smoothing: str = "hermite"
    #: the needle's tip arc as curved (isoparametric P2) facets; off by default: against the gel's straight
    #: chords of the same arc the curved tip starts interpenetrating (depth ~ h^2 / 8 R), which put the
    #: indentation's energy error at 0.7 % where the chords on both sides give 0.4 %
    curved_tip: bool = False
    #: the entry cut by the puncture: ``"sharp"`` (default), a notch of the needle's flanks and bevels meeting in
    #: a sharp apex, the crack starting there, the rounded tip (``tip_radius``) ``notch_depth`` below the surface
    #: and short of the apex by the fillet's recession -- the flanks wedge the notch open and the crack opens
    #: ahead of the tip, as in wedge splitting; ``"conforming"``, a notch of the needle's rounded shape with the
    #: crack at its root: the tip presses on the root and the crack under it stays shut (Hertz: compressive
    #: across the axis), the needle indents instead of cutting
    entry: str = "sharp"
    #: length of the traction-free crack between the notch's root and the cohesive segment (the cut of the
    #: puncture that the tip sits in)
    free_crack: float = 0.0
    #: clearance between each flank and its guiding wall (0: the walls touch the flanks)
    wall_gap: float = 0.0
    #: element size at the cohesive tip, within ``tip_disc`` of it (``None``: ``h_crack``); the needle's
    #: apex sits 0.4-0.7 mm behind the tip when it cuts, and the tip reading needs elements well inside that
    h_tip: float | None = None
    #: radius of the refined disc around the entry (the origin), meshed at ``h_crack``: the needle's
    #: bevel and shaft open the gel there (``None``: two needle diameters)
    refine_radius: float | None = None
    #: radius of the refined disc around the cohesive tip (``None``: ``4 h_crack``)
    tip_disc: float | None = None

    def __post_init__(self) -> None:
        for key in ("E_gel", "E_needle", "Gc", "sigma_max", "notch_depth", "a_cz", "depth", "h_gel", "h_crack",
                    "h_needle", "h_needle_tip", "penalty_factor"):
            number(key, getattr(self, key), gt=0.0)
        if self.h_mouth is not None:
            number("h_mouth", self.h_mouth, gt=0.0)
        number("mu", self.mu, ge=0.0)
        number("free_crack", self.free_crack, ge=0.0)
        number("wall_gap", self.wall_gap, ge=0.0)
        if self.h_tip is not None and not 0.0 < self.h_tip <= self.h_crack:
            raise ParameterError("h_tip", self.h_tip, f"in (0, h_crack = {self.h_crack:g}] (the tip is the finest)")
        for key in ("tip_disc", "refine_radius"):
            if getattr(self, key) is not None:
                number(key, getattr(self, key), gt=0.0)
        for key in ("nu_gel", "nu_needle"):
            number(key, getattr(self, key), gt=-1.0, lt=0.5)
        root = -float(self.notch_outline().tip_point()[1])  # depth of the notch's root (sharp apex or rounded)
        if not root + self.free_crack + self.a_cz < 0.5 * self.block.height:
            raise ParameterError("a_cz", self.a_cz, f"notch root depth {root:.4g} + free_crack + a_cz below half "
                                 f"the block height {0.5 * self.block.height:g}")
        g = self.needle
        reach = g.bevel_length
        if not self.notch_depth < 0.9 * reach:
            raise ParameterError("notch_depth", self.notch_depth, f"< {0.9 * reach:.4g}: the notch must stay on the "
                                 "needle's tip faces (below the heel of the leading bevel)")
        choice("entry", self.entry, ("sharp", "conforming"))
        choice("smoothing", self.smoothing, ("hermite", "none"))
        if not self.needle.b < 0.5 * self.block.width:
            raise ParameterError("b", self.needle.b, f"a needle narrower than half the block {0.5 * self.block.width:g}")

    # -- geometry ---------------------------------------------------------------------
    def placed_needle(self) -> NeedleGeometry:
        """The needle with its rounded tip ``notch_depth`` below the gel's surface ``y = 0``."""
        from dataclasses import replace

        g = self.needle
        tip = g.tip_point()
        return replace(g, apex_y=g.apex_y - float(tip[1]) - self.notch_depth, axis_x=0.0)

    def notch_outline(self) -> NeedleGeometry:
        """The needle whose outline below ``y = 0`` cuts the notch: sharp (``entry="sharp"``) or the placed needle."""
        from dataclasses import replace

        g = self.placed_needle()
        return replace(g, tip_radius=0.0) if self.entry == "sharp" else g

    def gel_domain(self):
        """The block with the notch of the needle's tip: the outline of :meth:`notch_outline` below ``y = 0``, reversed."""
        from crackkit.geometry import Arc, Domain, Line

        below = []
        for p in self.notch_outline().pieces():
            if p.name in ("top", "flank_left", "flank_right"):
                continue
            if isinstance(p, Arc):
                below.append(p)
                continue
            q = _clip_below(p)
            if q is not None:
                below.append(q)
        notch = [Arc(p.end, p.start, p.center, "notch_root", ccw=not p.ccw) if isinstance(p, Arc)
                 else Line(p.end, p.start, "notch") for p in reversed(below)]
        w, h = 0.5 * self.block.width, self.block.height
        xr, xl = notch[0].start[0], notch[-1].end[0]
        top_r, top_l = Line((w, 0.0), (xr, 0.0), "top"), Line((xl, 0.0), (-w, 0.0), "top")
        mouth_r = mouth_l = []
        if self.mouth_radius > 0.0:  # round the mouth corners: top_r -> notch[0], notch[-1] -> top_l
            top_r, first, mouth_r = _fillet(top_r, notch[0], self.mouth_radius)
            last, top_l, mouth_l = _fillet(notch[-1], top_l, self.mouth_radius)
            notch = [first, *notch[1:-1], last] if len(notch) > 1 else notch
        pieces = [Line((-w, -h), (w, -h), "bottom"), Line((w, -h), (w, 0.0), "right"),
                  top_r, *mouth_r, *notch, *mouth_l, top_l, Line((-w, 0.0), (-w, -h), "left")]
        return Domain(tuple(pieces))

    def crack(self) -> CrackPath:
        """The crack ahead of the notch's root (its sharp apex, or the rounded root), down the axis.

        Traction-free over ``free_crack`` (:meth:`free_part`), then cohesive over ``a_cz``.
        """
        x, y = (float(v) for v in self.notch_outline().tip_point())
        return CrackPath(np.array([[x, y], [x, y - self.free_crack - self.a_cz]]))

    def free_part(self):
        """The ends of the traction-free part (``free_crack`` from the notch's root), or None if it is 0."""
        if self.free_crack <= 0.0:
            return None
        x, y = (float(v) for v in self.notch_outline().tip_point())
        return ((x, y), (x, y - self.free_crack))

    # -- meshes -------------------------------------------------------------------------
    def gel_mesh(self, cracks=None):
        from crackkit.mesh import build_mesh

        cracks = [self.crack()] if cracks is None else [getattr(c, "path", c) for c in cracks]
        radius = 2.0 * self.needle.b if self.refine_radius is None else self.refine_radius
        refine = [(0.0, 0.0, self.h_crack, radius)]
        h_mouth = self.mouth_radius / 3.0 if self.h_mouth is None else self.h_mouth
        if self.mouth_radius > 0.0 and h_mouth < self.h_crack:
            for arc in self.mouth_arcs():
                refine.append((float(arc.center[0]), float(arc.center[1]), h_mouth,
                               max(4.0 * self.mouth_radius, 2.0 * self.h_crack)))
        h_tip = self.h_crack if self.h_tip is None else self.h_tip
        r_tip = 4.0 * self.h_crack if self.tip_disc is None else self.tip_disc
        return build_mesh(self.gel_domain(), cracks, h=self.h_gel, h_tip=h_tip,
                          h_crack=self.h_crack, tip_radius=r_tip, growth=0.3, refine=refine)

    def mouth_arcs(self) -> list:
        """The rounded corners of the gel's mouth (the pieces named ``mouth``; none if ``mouth_radius = 0``)."""
        return [p for p in self.gel_domain().boundary if p.name == "mouth"]

    def needle_mesh(self):
        from crackkit.mesh import build_mesh

        from crackkit.contact.bodies import curved_mesh
        from crackkit.geometry import Arc

        g = self.placed_needle()
        tip = g.tip_point()
        mesh = build_mesh(g.domain(), [], h=self.h_needle, h_tip=self.h_needle_tip,
                          refine=[(float(tip[0]), float(tip[1]), self.h_needle_tip, 2.0)])
        # the rounded tip as curved (isoparametric) facets on its true arc: the gel slides over it, and the
        # kinks of a polygonal fillet make the contact normal jump from facet to facet
        arcs = {p.name: (p.center, float(np.hypot(*np.subtract(p.start, p.center)))) for p in g.pieces()
                if isinstance(p, Arc)}
        return curved_mesh(mesh, arcs) if arcs and self.curved_tip else mesh

    # -- the contact problem -------------------------------------------------------------
    def materials(self):
        """Gel and needle: linear elastic in small strain, neo-Hookean (isochoric/volumetric split) in finite strain."""
        from crackkit.materials import LinearElastic, NeoHookeanIncompressible

        if self.large_deformation:
            return (NeoHookeanIncompressible(E=self.E_gel, nu=self.nu_gel),
                    NeoHookeanIncompressible(E=self.E_needle, nu=self.nu_needle))
        return (LinearElastic(self.E_gel, self.nu_gel, "strain"), LinearElastic(self.E_needle, self.nu_needle, "strain"))

    def cohesive_law(self):
        from crackkit.plugin.manager import components

        return components().cohesive_laws.create(self.law, Gc=self.Gc, sigma_max=self.sigma_max)

    def walls(self) -> list:
        """The two guide walls ``wall_left``, ``wall_right``: vertical, ``wall_gap`` clear of the flanks.

        They run from just above the gel's surface (``y = 0.5``) to 10 above the needle's top. A gap
        (default of the ``needle`` problem 0.01) keeps the flanks off the walls at the start: touching
        them at zero gap, the flank points flip open and closed at round-off and Newton chatters
        (an offset tip's first increments).
        """
        from crackkit.contact import RigidSurface

        g = self.placed_needle()
        xw, top, y0 = 0.5 * g.b + self.wall_gap, g.apex_y + g.length, 0.5
        return [RigidSurface("wall_left", [(-xw, top + 10.0), (-xw, y0)], side="left"),
                RigidSurface("wall_right", [(xw, y0), (xw, top + 10.0)], side="left")]

    def contact_setup(self, cracks=None, free=None):
        """Bodies ``gel`` and ``needle``, walls ``wall_left``/``wall_right``, pairs ``gel-needle``, ``walls``."""
        from crackkit.contact import Body, Fix, PairSpec
        from crackkit.contact.cohesive import CohesiveSpec
        from crackkit.contact.solver import ContactSetup

        gel_mat, needle_mat = self.materials()
        gm = self.gel_mesh(cracks)
        if free is None and cracks is not None and hasattr(cracks[0], "free"):
            free = cracks[0].free
        spec = CohesiveSpec(self.cohesive_law(), crack=0, free=free if free is not None else self.free_part())
        gel = Body("gel", gm, gel_mat, [Fix("left", ux=0.0, uy=0.0), Fix("right", ux=0.0, uy=0.0),
                                        Fix("bottom", uy=0.0)],
                   large_deformation=self.large_deformation, cohesive=spec)
        d = self.depth
        needle = Body("needle", self.needle_mesh(), needle_mat,
                      [Fix("top", ux=0.0, uy=lambda t: -d * min(max(t, 0.0), 1.0))],
                      large_deformation=self.large_deformation)
        g = self.placed_needle()
        walls = self.walls()
        master = ["tip", "bevel_leading", "bevel_trailing", "flank_left", "flank_right"] + \
            (["inner"] if g.c > 0 else [])
        slave = ["notch", "crack0_plus", "crack0_minus", "top"] + (["notch_root"] if self.entry == "conforming" else []) \
            + (["mouth"] if self.mouth_radius > 0 else [])
        pairs = [PairSpec("gel", slave, "needle", master, mu=self.mu, smoothing=self.smoothing,
                          penalty_factor=self.penalty_factor, penetration_tol=self.penetration_tol,
                          name="gel-needle"),
                 PairSpec("needle", ["flank_left"], "wall_left", name="wall-left"),
                 PairSpec("needle", ["flank_right"], "wall_right", name="wall-right")]
        return ContactSetup([gel, needle], pairs, walls, t_end=1.0, steps=self.steps)


def _clip_below(line):
    """The part of a straight piece below ``y = 0`` (None if it lies above)."""
    from crackkit.geometry import Line

    a, b = np.array(line.start), np.array(line.end)
    if a[1] <= 0.0 and b[1] <= 0.0:
        return line
    if a[1] > 0.0 and b[1] > 0.0:
        return None
    q = a + (a[1] / (a[1] - b[1])) * (b - a)
    q[1] = 0.0
    return Line(tuple(q), tuple(b), line.name) if a[1] > 0.0 else Line(tuple(a), tuple(q), line.name)


def _fillet(first, second, radius: float):
    """Round the corner where the straight piece ``first`` ends and ``second`` starts: ``(first', second', [arc])``.

    The arc (named ``mouth``) is tangent to both pieces; they are shortened by
    ``radius tan(theta / 2)``, ``theta`` the turning angle.
    """
    from crackkit.errors import ParameterError
    from crackkit.geometry import Arc, Line

    p = np.array(first.end, float)
    a = p - np.array(first.start, float)
    b = np.array(second.end, float) - p
    la, lb = np.linalg.norm(a), np.linalg.norm(b)
    a, b = a / la, b / lb
    theta = float(np.arccos(np.clip(a @ b, -1.0, 1.0)))
    cut = radius * np.tan(0.5 * theta)
    if not cut < 0.9 * min(la, lb):
        raise ParameterError("mouth_radius", radius, f"below {0.9 * min(la, lb) / np.tan(0.5 * theta):.3g} "
                             "(the rounded corner must fit on the pieces it joins)")
    left = a[0] * b[1] - a[1] * b[0] > 0
    normal = np.array([-a[1], a[0]]) if left else np.array([a[1], -a[0]])
    t1, t2 = p - cut * a, p + cut * b
    centre = t1 + radius * normal
    arc = Arc(tuple(t1), tuple(t2), tuple(centre), "mouth", ccw=bool(left))
    return (Line(first.start, tuple(t1), first.name), Line(tuple(t2), second.end, second.name), [arc])
