"""Immutable geometry: domains (outer boundary, holes, named points) and crack paths.

Coordinates are in the user's length unit. A :class:`Domain` is a closed
outer boundary made of named straight and circular-arc pieces, counter-
clockwise, with optional circular holes and named points (load and support
points that become mesh nodes). A :class:`CrackPath` is a polyline: an *edge
crack* starts at a mouth on the boundary and has one tip at its last point;
an *interior crack* has a tip at each end.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .errors import GeometryError


#: Smallest arc radius relative to the magnitude of its coordinates; below it rounding
#: decides the arc's shape (a constructor that rounds a corner treats such a radius as sharp).
MIN_RELATIVE_RADIUS = 1e-9


def _point(p) -> tuple[float, float]:
    x, y = (float(v) for v in p)
    return (x, y)


@dataclass(frozen=True)
class Line:
    """Straight boundary piece from ``start`` to ``end``, named ``name``."""

    start: tuple[float, float]
    end: tuple[float, float]
    name: str = "boundary"

    def __post_init__(self):
        object.__setattr__(self, "start", _point(self.start))
        object.__setattr__(self, "end", _point(self.end))

    def distance(self, xy: np.ndarray) -> np.ndarray:
        """Distance of points ``xy`` (2, n) to this piece."""
        a, b = np.array(self.start), np.array(self.end)
        d = b - a
        t = np.clip(((xy.T - a) @ d) / (d @ d), 0.0, 1.0)
        proj = a + t[:, None] * d
        return np.linalg.norm(xy.T - proj, axis=1)

    def sample(self, n: int = 16) -> np.ndarray:
        t = np.linspace(0.0, 1.0, n)[:, None]
        return np.array(self.start) * (1 - t) + np.array(self.end) * t

    def mirrored(self, axis: str, at: float) -> "Line":
        return Line(_mirror(self.end, axis, at), _mirror(self.start, axis, at), self.name)


@dataclass(frozen=True)
class Arc:
    """Circular-arc boundary piece from ``start`` to ``end`` about ``center``.

    The arc runs counter-clockwise when ``ccw`` is true.
    """

    start: tuple[float, float]
    end: tuple[float, float]
    center: tuple[float, float]
    name: str = "boundary"
    ccw: bool = True

    def __post_init__(self):
        for k in ("start", "end", "center"):
            object.__setattr__(self, k, _point(getattr(self, k)))
        r0 = math.dist(self.start, self.center)
        r1 = math.dist(self.end, self.center)
        # coordinates carry a rounding error of ~eps |x|: a radius at that scale has no direction
        scale = max(abs(v) for p in (self.start, self.end, self.center) for v in p)
        if not max(r0, r1) > MIN_RELATIVE_RADIUS * scale:
            raise GeometryError(f"arc {self.name!r}: radius {max(r0, r1):.3g} is below {MIN_RELATIVE_RADIUS:g} "
                                f"of its coordinates ({scale:.3g}); use a corner instead")
        if abs(r0 - r1) > 1e-9 * max(r0, r1):
            raise GeometryError(f"arc {self.name!r}: start and end are not equidistant from the centre")

    @property
    def radius(self) -> float:
        return math.dist(self.start, self.center)

    def _angles(self) -> tuple[float, float]:
        cx, cy = self.center
        a0 = math.atan2(self.start[1] - cy, self.start[0] - cx)
        a1 = math.atan2(self.end[1] - cy, self.end[0] - cx)
        if self.ccw:
            while a1 <= a0:
                a1 += 2 * math.pi
        else:
            while a1 >= a0:
                a1 -= 2 * math.pi
        return a0, a1

    def distance(self, xy: np.ndarray) -> np.ndarray:
        pts = self.sample(400)
        # exact radial distance where the angle lies on the arc, else to the ends
        c = np.array(self.center)
        rel = xy.T - c
        ang = np.arctan2(rel[:, 1], rel[:, 0])
        a0, a1 = self._angles()
        lo, hi = min(a0, a1), max(a0, a1)
        on = ((ang - lo) % (2 * np.pi)) <= (hi - lo) + 1e-12
        d_rad = np.abs(np.linalg.norm(rel, axis=1) - self.radius)
        d_end = np.minimum(np.linalg.norm(xy.T - pts[0], axis=1), np.linalg.norm(xy.T - pts[-1], axis=1))
        return np.where(on, d_rad, d_end)

    def sample(self, n: int = 64) -> np.ndarray:
        a0, a1 = self._angles()
        a = np.linspace(a0, a1, n)
        return np.c_[self.center[0] + self.radius * np.cos(a), self.center[1] + self.radius * np.sin(a)]

    def mirrored(self, axis: str, at: float) -> "Arc":
        return Arc(_mirror(self.end, axis, at), _mirror(self.start, axis, at),
                   _mirror(self.center, axis, at), self.name, self.ccw)


@dataclass(frozen=True)
class Hole:
    """Circular hole (a traction-free boundary unless loaded)."""

    center: tuple[float, float]
    radius: float
    name: str = "hole"

    def __post_init__(self):
        object.__setattr__(self, "center", _point(self.center))
        if not self.radius > 0:
            raise GeometryError(f"hole {self.name!r}: radius must be > 0, got {self.radius}")
        scale = max(abs(v) for v in self.center)
        if not self.radius > MIN_RELATIVE_RADIUS * scale:
            raise GeometryError(f"hole {self.name!r}: radius {self.radius:.3g} is below {MIN_RELATIVE_RADIUS:g} "
                                f"of its centre's coordinates ({scale:.3g})")

    def distance(self, xy: np.ndarray) -> np.ndarray:
        return np.abs(np.linalg.norm(xy.T - np.array(self.center), axis=1) - self.radius)

    def contains(self, xy: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.atleast_2d(xy) - np.array(self.center), axis=1) < self.radius

    def mirrored(self, axis: str, at: float) -> "Hole":
        return Hole(_mirror(self.center, axis, at), self.radius, self.name)


def _in_polygon(poly: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Even-odd ray casting: which points (n, 2) lie inside the closed polygon (m, 2)."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    x, y = xy[:, 0:1], xy[:, 1:2]
    crosses = (a[:, 1] > y) != (b[:, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return (np.count_nonzero(crosses & (x < xint), axis=1) % 2) == 1


def sides_of_path(points: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Signed side (> 0 left) of each point ``xy`` (n, 2) relative to its nearest segment of a polyline."""
    a, b = points[:-1], points[1:]
    d = b - a  # (s, 2)
    rel = xy[:, None, :] - a[None]  # (n, s, 2)
    t = np.clip(np.einsum("nsj,sj->ns", rel, d) / np.einsum("sj,sj->s", d, d), 0.0, 1.0)
    dist = np.linalg.norm(rel - t[..., None] * d[None], axis=2)
    k = np.argmin(dist, axis=1)
    r = rel[np.arange(len(xy)), k]
    return d[k, 0] * r[:, 1] - d[k, 1] * r[:, 0]


def _mirror(p, axis: str, at: float) -> tuple[float, float]:
    x, y = p
    return (2 * at - x, y) if axis == "x" else (x, 2 * at - y)


@dataclass(frozen=True)
class Domain:
    """A 2D body: closed outer boundary, holes and named points.

    Parameters
    ----------
    boundary : sequence of Line or Arc
        Outer boundary pieces, counter-clockwise, each ending where the next starts.
    holes : sequence of Hole
    points : dict
        Named points that must be mesh nodes (load and support points),
        each on the boundary or inside the body.
    """

    boundary: tuple
    holes: tuple = ()
    points: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "boundary", tuple(self.boundary))
        object.__setattr__(self, "holes", tuple(self.holes))
        object.__setattr__(self, "points", {k: _point(v) for k, v in dict(self.points).items()})
        if len(self.boundary) < 2:
            raise GeometryError("a domain needs at least two boundary pieces")
        for a, b in zip(self.boundary, self.boundary[1:] + self.boundary[:1]):
            if math.dist(a.end, b.start) > 1e-9 * self.size:
                raise GeometryError(
                    f"boundary piece {a.name!r} ends at {a.end} but the next, {b.name!r}, starts at {b.start}")

    @classmethod
    def rectangle(cls, x0: float, y0: float, x1: float, y1: float,
                  names: Sequence[str] = ("bottom", "right", "top", "left"), **kw) -> "Domain":
        """Axis-aligned rectangle with named sides (bottom, right, top, left)."""
        c = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
        return cls(tuple(Line(c[i], c[(i + 1) % 4], names[i]) for i in range(4)), **kw)

    @property
    def outline(self) -> np.ndarray:
        """Dense polygon of the outer boundary (n, 2)."""
        return np.vstack([p.sample()[:-1] for p in self.boundary])

    @property
    def bbox(self) -> tuple[float, float, float, float]:
        o = self.outline
        return (o[:, 0].min(), o[:, 1].min(), o[:, 0].max(), o[:, 1].max())

    @property
    def size(self) -> float:
        """Characteristic size: the diagonal of the bounding box."""
        o = np.vstack([p.sample(8) for p in self.boundary])
        return float(np.hypot(*(o.max(0) - o.min(0))))

    def contains(self, xy) -> np.ndarray:
        """True for points strictly inside the body (outside holes)."""
        xy = np.atleast_2d(np.asarray(xy, float))
        inside = _in_polygon(self.outline, xy)
        for h in self.holes:
            inside &= ~h.contains(xy)
        return inside

    def distance_to_boundary(self, xy) -> np.ndarray:
        """Distance of points (n, 2) to the nearest outer boundary piece or hole."""
        xy = np.atleast_2d(np.asarray(xy, float)).T
        d = [p.distance(xy) for p in self.boundary] + [h.distance(xy) for h in self.holes]
        return np.min(d, axis=0)

    def nearest_boundary(self, xy) -> tuple[str, float]:
        """Name of, and distance to, the boundary piece or hole nearest to one point."""
        xy = np.asarray(xy, float).reshape(2, 1)
        pieces = list(self.boundary) + list(self.holes)
        d = [float(p.distance(xy)[0]) for p in pieces]
        i = int(np.argmin(d))
        return pieces[i].name, d[i]

    def mirrored(self, axis: str = "x", at: float = 0.0) -> "Domain":
        """Mirror image about the line x = at (``axis="x"``) or y = at."""
        b = tuple(p.mirrored(axis, at) for p in reversed(self.boundary))
        return Domain(b, tuple(h.mirrored(axis, at) for h in self.holes),
                      {k: _mirror(v, axis, at) for k, v in self.points.items()})


@dataclass(frozen=True)
class CrackPath:
    """An immutable crack polyline.

    Parameters
    ----------
    points : array_like, (n, 2)
        Vertices; for an edge crack the first is the mouth on the boundary
        and the last the tip.
    interior : bool
        True for a crack with a tip at each end.
    """

    points: np.ndarray
    interior: bool = False

    def __post_init__(self):
        p = np.array(self.points, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or len(p) < 2:
            raise GeometryError(f"a crack path needs at least two (x, y) points, got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise GeometryError("crack path points must be finite")
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        if np.any(seg <= 1e-12 * max(1.0, float(np.abs(p).max()))):
            raise GeometryError("crack path has a zero-length segment")
        p.setflags(write=False)
        object.__setattr__(self, "points", p)

    # -- queries -------------------------------------------------------------
    @property
    def length(self) -> float:
        """Total length (for an interior crack, tip to tip)."""
        return float(np.linalg.norm(np.diff(self.points, axis=0), axis=1).sum())

    @property
    def tip_ends(self) -> tuple[int, ...]:
        """Indices (0 or -1) of the vertices that are tips."""
        return (0, -1) if self.interior else (-1,)

    def tip(self, end: int = -1) -> tuple[np.ndarray, float]:
        """Position and forward direction (rad, global) of the tip at ``end``."""
        p = self.points
        if end == 0:
            pos, prev = p[0], p[1]
        else:
            pos, prev = p[-1], p[-2]
        d = pos - prev
        return pos.copy(), float(math.atan2(d[1], d[0]))

    def extend(self, end: int, da: float, angle: float) -> "CrackPath":
        """A new path grown by ``da`` from the tip at ``end`` in global direction ``angle``."""
        pos, _ = self.tip(end)
        new = pos + da * np.array([math.cos(angle), math.sin(angle)])
        if end == 0:
            pts = np.vstack([new, self.points])
        else:
            pts = np.vstack([self.points, new])
        return CrackPath(pts, self.interior)

    def arclength(self) -> np.ndarray:
        """Cumulative arc length at each vertex, from the first point."""
        return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(self.points, axis=0), axis=1))]

    def mirrored(self, axis: str = "x", at: float = 0.0) -> "CrackPath":
        return CrackPath(np.array([_mirror(q, axis, at) for q in self.points]), self.interior)

    @classmethod
    def straight(cls, start, end, interior: bool = False) -> "CrackPath":
        return cls(np.array([start, end], float), interior)

    @classmethod
    def centered(cls, center, half_length: float, angle: float) -> "CrackPath":
        """Straight interior crack of half-length ``half_length`` at ``angle`` (rad)."""
        c = np.asarray(center, float)
        d = half_length * np.array([math.cos(angle), math.sin(angle)])
        return cls(np.array([c - d, c + d]), interior=True)


def check_crack_in_domain(domain: Domain, crack: CrackPath, key: str = "crack") -> None:
    """Raise :class:`GeometryError` if a crack leaves the body.

    An edge crack's mouth must lie on the boundary; every other vertex and
    the segment midpoints must lie strictly inside.
    """
    pts = crack.points
    inner = pts if crack.interior else pts[1:]
    mids = 0.5 * (pts[1:] + pts[:-1])
    probe = np.vstack([inner, mids])
    ok = domain.contains(probe)
    if not np.all(ok):
        bad = probe[~ok][0]
        raise GeometryError(f"{key}: point ({bad[0]:g}, {bad[1]:g}) of the crack lies outside the body")
    if not crack.interior:
        tol = 1e-6 * domain.size
        _, d = domain.nearest_boundary(pts[0])
        if d > tol:
            raise GeometryError(
                f"{key}: the mouth ({pts[0][0]:g}, {pts[0][1]:g}) of an edge crack must lie on the boundary "
                f"(it is {d:g} away); use interior=True for an embedded crack")
