"""Geometry of the reference application: a two-segment bevel-tipped needle and a gelatine block.

The needle (Ko & Rodriguez y Baena 2013; Burrows et al. 2013) is made of two
interlocked segments of width ``b / 2`` side by side along the axis ``x = 0``,
pointing down (``-y``). Each segment ends in a single bevel: its outer edge
(``x = -b/2`` or ``+b/2``) runs into a flat face inclined at ``alpha / 2`` to the
axis that meets the inner edge (``x = 0``) at the segment's apex. With the two
apexes level (offset ``c = 0``) the tip is the symmetric wedge of included
angle ``alpha``; with an offset the *leading* segment is ahead by ``c``, its
tip is a single bevel of included angle ``alpha / 2``, and the tip forces are
asymmetric: the needle steers.

In plane strain the two segments are one body (they are advanced together,
the offset fixed). The sharp apex of the tip is rounded by a fillet of radius
``tip_radius`` tangent to both faces that meet there.

Coordinates are the user's length unit. The outline is counter-clockwise
(the body on the left), as :class:`crackkit.geometry.Domain` expects, with
named pieces ``top``, ``flank_left``, ``flank_right`` (the outer edges),
``bevel_leading``, ``bevel_trailing``, ``inner`` (the exposed inner face of
the leading segment, ``c > 0`` only) and ``tip`` (the fillet).

References
----------
S. Y. Ko, F. Rodriguez y Baena, "Toward a miniaturized needle steering
system with path planning for obstacle avoidance", *IEEE Trans. Biomed.
Eng.* 60 (2013) 910-917. C. Burrows, R. Secoli, F. Rodriguez y Baena,
"Experimental characterisation of a biologically inspired 3D steering
needle", *ICCAS* (2013) 1252-1257.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from crackkit.errors import ParameterError
from crackkit.geometry import MIN_RELATIVE_RADIUS, Arc, Domain, Line
from crackkit.validate import choice, number

__all__ = ["NeedleGeometry", "GelBlock", "fillet", "bevel_length", "SHARP_BELOW"]

#: Fillet radii below this fraction of the needle's size (and of its coordinates) give the sharp
#: tip: the arc would be indistinguishable from rounding error (``crackkit.geometry.Arc`` refuses
#: radii below ``MIN_RELATIVE_RADIUS`` of its coordinates) and could not be meshed.
SHARP_BELOW = 1e3 * MIN_RELATIVE_RADIUS


def bevel_length(b: float, tip_angle_deg: float) -> float:
    """Axial length of a bevel of a needle of diameter ``b``: ``(b / 2) / tan(alpha / 2)``."""
    return 0.5 * b / math.tan(math.radians(0.5 * tip_angle_deg))


def fillet(apex: np.ndarray, before: np.ndarray, after: np.ndarray, radius: float) -> dict:
    """Fillet of a convex corner: a circle of ``radius`` tangent to both sides.

    Parameters
    ----------
    apex : (2,) array
        The corner.
    before, after : (2,) array
        Unit vectors from the apex along the side the outline comes from and
        the side it goes on to.
    radius : float
        Fillet radius (> 0).

    Returns
    -------
    dict
        ``center``, ``start`` (tangent point on the incoming side), ``end``
        (on the outgoing side), ``setback`` (distance of the tangent points
        from the apex, ``r / tan(phi / 2)``), ``angle`` (the corner's interior
        angle ``phi``) and ``area`` removed from the sharp corner,
        ``r^2 (1 / tan(phi/2) - (pi - phi) / 2)``.
    """
    phi = math.acos(float(np.clip(before @ after, -1.0, 1.0)))
    setback = radius / math.tan(0.5 * phi)
    bis = before + after
    bis = bis / np.linalg.norm(bis)
    center = apex + bis * (radius / math.sin(0.5 * phi))
    return {"center": center, "start": apex + before * setback, "end": apex + after * setback,
            "setback": setback, "angle": phi,
            "area": radius**2 * (1.0 / math.tan(0.5 * phi) - 0.5 * (math.pi - phi))}


@dataclass(frozen=True)
class NeedleGeometry:
    """The two-segment bevel-tipped needle, pointing down, axis ``x = axis_x``.

    Parameters
    ----------
    b : float
        Needle diameter (each segment is ``b / 2`` wide).
    tip_angle_deg : float
        Included angle ``alpha`` of the tip (both bevels), degrees, in (0, 180).
    tip_radius : float
        Radius of the fillet that rounds the apex (0: sharp). A radius below
        ``SHARP_BELOW`` times the largest of ``b``, ``|axis_x|`` and ``|apex_y|``,
        too small for an arc to be built and meshed, gives the sharp tip.
    c : float
        Offset of the leading segment ahead of the trailing one (>= 0).
    length : float
        Length of the modelled needle above the leading apex (the loaded top
        edge is there).
    leading : {"left", "right"}
        Which segment leads (``left``: ``x < axis_x``); mirror images.
    apex_y : float
        Height of the leading segment's (sharp) apex.
    axis_x : float
        Abscissa of the needle axis.
    """

    b: float = 8.0
    tip_angle_deg: float = 20.0
    tip_radius: float = 0.5
    c: float = 32.0
    length: float = 80.0
    leading: str = "left"
    apex_y: float = 0.0
    axis_x: float = 0.0

    def __post_init__(self) -> None:
        number("b", self.b, gt=0.0)
        number("tip_angle_deg", self.tip_angle_deg, gt=0.0, lt=180.0)
        number("tip_radius", self.tip_radius, ge=0.0)
        number("c", self.c, ge=0.0)
        number("length", self.length, gt=0.0)
        choice("leading", self.leading, ("left", "right"))
        if self.tip_radius < SHARP_BELOW * max(self.b, abs(self.axis_x), abs(self.apex_y)):
            object.__setattr__(self, "tip_radius", 0.0)      # no arc can be built: the sharp tip
        need = self.c + self.bevel_length
        if not self.length > need:
            raise ParameterError("length", self.length,
                                 f"> c + bevel length = {need:g} (the flanks must reach above both bevels)")
        if self.tip_radius > 0.0:
            f = self._fillet()
            limit = min(self.bevel_length / math.cos(math.radians(0.5 * self.tip_angle_deg)),
                        self.c if self.c > 0.0 else math.inf)
            if not f["setback"] < limit:
                raise ParameterError("tip_radius", self.tip_radius,
                                     f"a fillet that fits on the faces at the apex (setback "
                                     f"{f['setback']:.4g} must stay below {limit:.4g})")

    # -- derived sizes --------------------------------------------------------------
    @property
    def half_angle(self) -> float:
        """``alpha / 2`` in radians: the inclination of each bevel to the axis."""
        return math.radians(0.5 * self.tip_angle_deg)

    @property
    def bevel_length(self) -> float:
        """Axial length of a bevel, ``(b / 2) / tan(alpha / 2)``."""
        return bevel_length(self.b, self.tip_angle_deg)

    @property
    def symmetric(self) -> bool:
        return self.c == 0.0

    def _s(self) -> float:
        """+1 when the leading segment is on the left (x < axis), -1 on the right."""
        return 1.0 if self.leading == "left" else -1.0

    def _corners(self) -> dict:
        """Sharp outline vertices in the frame of a left-leading needle (mirrored later if needed)."""
        hb, Lb, y0 = 0.5 * self.b, self.bevel_length, self.apex_y
        top = y0 + self.length
        return {"top_left": np.array([-hb, top]), "heel_lead": np.array([-hb, y0 + Lb]),
                "apex": np.array([0.0, y0]), "apex_trail": np.array([0.0, y0 + self.c]),
                "heel_trail": np.array([hb, y0 + self.c + Lb]), "top_right": np.array([hb, top])}

    def _fillet(self) -> dict:
        k = self._corners()
        before = k["heel_lead"] - k["apex"]
        after = (k["apex_trail"] if self.c > 0.0 else k["heel_trail"]) - k["apex"]
        return fillet(k["apex"], before / np.linalg.norm(before), after / np.linalg.norm(after), self.tip_radius)

    # -- outline ----------------------------------------------------------------------
    def pieces(self) -> list:
        """The outline as named :class:`~crackkit.geometry.Line` / :class:`~crackkit.geometry.Arc` pieces, CCW."""
        k = self._corners()
        seq: list[tuple[str, np.ndarray, np.ndarray, np.ndarray | None]] = [
            ("flank_left", k["top_left"], k["heel_lead"], None)]
        if self.tip_radius > 0.0:
            f = self._fillet()
            seq += [("bevel_leading", k["heel_lead"], f["start"], None), ("tip", f["start"], f["end"], f["center"])]
            nxt = f["end"]
        else:
            seq.append(("bevel_leading", k["heel_lead"], k["apex"], None))
            nxt = k["apex"]
        if self.c > 0.0:
            seq += [("inner", nxt, k["apex_trail"], None), ("bevel_trailing", k["apex_trail"], k["heel_trail"], None)]
        else:
            seq.append(("bevel_trailing", nxt, k["heel_trail"], None))
        seq += [("flank_right", k["heel_trail"], k["top_right"], None), ("top", k["top_right"], k["top_left"], None)]
        if self.leading == "left":
            out = seq
        else:  # mirror about the axis; reversing keeps the outline counter-clockwise
            def m(p):
                return None if p is None else np.array([-p[0], p[1]])
            names = {"flank_left": "flank_right", "flank_right": "flank_left"}
            out = [(names.get(n, n), m(b), m(a), m(c)) for n, a, b, c in reversed(seq)]
        shift = np.array([self.axis_x, 0.0])
        pieces = []
        for name, a, b, c in out:
            if c is None:
                pieces.append(Line(tuple(a + shift), tuple(b + shift), name))
            else:
                pieces.append(Arc(tuple(a + shift), tuple(b + shift), tuple(c + shift), name, ccw=True))
        return pieces

    def domain(self) -> Domain:
        """The needle as a :class:`~crackkit.geometry.Domain` with named points ``tip`` and ``top_center``."""
        return Domain(tuple(self.pieces()),
                      points={"top_center": (self.axis_x, self.apex_y + self.length)})

    def tip_point(self) -> np.ndarray:
        """Lowest point of the (rounded) tip."""
        if self.tip_radius == 0.0:
            return np.array([self.axis_x, self.apex_y])
        f = self._fillet()
        c = f["center"] * np.array([self._s(), 1.0]) + np.array([self.axis_x, 0.0])
        return np.array([c[0], c[1] - self.tip_radius])

    def area(self) -> float:
        """Closed-form area: the rectangle minus the two bevel triangles, minus the fillet's corner."""
        hb, Lb = 0.5 * self.b, self.bevel_length
        A = self.b * self.length - 0.5 * hb * Lb - (hb * self.c + 0.5 * hb * Lb)
        if self.tip_radius > 0.0:
            A -= self._fillet()["area"]
        return A

    def sample(self, n_arc: int = 64) -> np.ndarray:
        """Points along the outline (closed polyline, (n, 2)); arcs with ``n_arc`` points."""
        pts = [p.sample(n_arc if isinstance(p, Arc) else 2)[:-1] for p in self.pieces()]
        return np.vstack(pts)


@dataclass(frozen=True)
class GelBlock:
    """The gelatine block ``-width/2 <= x <= width/2``, ``-height <= y <= 0`` (the needle enters at the top).

    Named boundaries: ``top``, ``left``, ``right`` (pinned in the experiments),
    ``bottom`` (on rollers).
    """

    width: float = 235.0
    height: float = 245.0

    def __post_init__(self) -> None:
        number("width", self.width, gt=0.0)
        number("height", self.height, gt=0.0)

    def pieces(self) -> list:
        w, h = 0.5 * self.width, self.height
        return [Line((-w, -h), (w, -h), "bottom"), Line((w, -h), (w, 0.0), "right"),
                Line((w, 0.0), (-w, 0.0), "top"), Line((-w, 0.0), (-w, -h), "left")]

    def domain(self, points: dict | None = None) -> Domain:
        return Domain(tuple(self.pieces()), points=dict(points or {}))
