"""Boundary-condition types: tractions, prescribed displacements and point forces on named places.

They name boundaries and points of a :class:`crackkit.geometry.Domain`; the
meshing layer turns the names into facets and nodes. Problems, models and
bodies all take them, so they live below all of those.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

__all__ = ["Traction", "Displacement", "PointForce"]


@dataclass(frozen=True)
class Traction:
    """Dead traction on a named boundary: a vector (tx, ty) or ``f(x, y) -> (tx, ty)``."""

    boundary: str
    value: tuple[float, float] | Callable


@dataclass(frozen=True)
class Displacement:
    """Prescribed displacement components on a named boundary or named point (None = free)."""

    where: str
    ux: float | None = None
    uy: float | None = None


@dataclass(frozen=True)
class PointForce:
    """Concentrated force (per unit thickness) at a named domain point."""

    point: str
    fx: float = 0.0
    fy: float = 0.0
