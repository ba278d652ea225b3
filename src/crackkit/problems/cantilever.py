"""End-loaded cantilever: the continuum solver's benchmark against beam theory."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import Domain
from .base import Displacement, Param, Problem, Traction
from ..continuum.cases import rectangle_mesh


class Cantilever(Problem):
    """A plane-strain cantilever ``[0, L] x [-h/2, h/2]`` clamped at ``x = 0``, loaded at ``x = L``.

    The end load ``load`` (total transverse force per unit thickness, ``+y``)
    is a dead-load shear traction on ``x = L``, parabolic
    ``3 load / (2 h) (1 - 4 y^2 / h^2)`` (``traction="parabolic"``, the
    distribution of beam theory) or uniform. The clamp fixes both
    displacement components on ``x = 0``. There is no crack: the problem's
    analysis is ``"static"`` (one continuum solve, :mod:`crackkit.analyses.static`),
    meshed with a structured grid of ``nx x ny`` cells, two triangles each.
    Note that ``h`` is the *depth* of the beam here; the mesh is set by ``nx``,
    ``ny``.

    Reference (per unit thickness): Timoshenko's beam,
    ``delta = load L^3 / (3 E' I) + load L / (kappa_s G A)`` with
    ``E' = E / (1 - nu^2)`` (plane strain; ``E`` in plane stress),
    ``G = E / (2 (1 + nu))``, ``I = h^3 / 12``, ``A = h``, ``kappa_s = 5/6``
    (Timoshenko & Gere, *Mechanics of Materials*; Timoshenko & Goodier,
    *Theory of Elasticity*, 3rd ed., 1970, sec. 21, for the 2D solution). The
    2D body with a fully clamped root is slightly stiffer than the beam
    (1.6 % at ``L/h = 10``, ``nu = 0.4999``).
    """

    name = "cantilever"
    analysis = "static"
    description = "end-loaded plane-strain cantilever (beam-theory benchmark, no crack)"
    source = "Timoshenko & Goodier (1970), Theory of Elasticity, sec. 21; Timoshenko beam, kappa_s = 5/6"
    parameters = {
        "L": Param(10.0, "length", gt=0.0),
        "h": Param(1.0, "depth (unit thickness)", gt=0.0),
        "load": Param(0.01, "total transverse end force per unit thickness (+y)"),
        **Problem.elastic_parameters(E=1000.0, nu=0.3),
        "traction": Param("parabolic", "end-load distribution", choices=("parabolic", "uniform")),
        "element": Param("P2", "displacement element (P1 or P2; mixed needs P2)", choices=("P2", "P1")),
        "ny": Param(None, "cells across the depth (default 8 for P2, 16 for P1)", kind="int", ge=1,
                    optional=True),
        "nx": Param(None, "cells along the length (default ny L / h)", kind="int", ge=1, optional=True),
        "load_steps": Param(None, "initial Newton load increments (default 1, 5 with large_deformation)",
                            kind="int", ge=1, optional=True),
    }

    def check(self) -> None:
        if self.params["formulation"] == "mixed" and self.element != "P2":
            raise ParameterError("element", self.element, "'P2' with formulation=mixed (Taylor-Hood P2-P1)")

    # -- geometry and loads ---------------------------------------------------------------
    @property
    def cells(self) -> tuple[int, int]:
        """``(nx, ny)`` of the structured mesh."""
        ny = self.ny if self.ny is not None else (8 if self.element == "P2" else 16)
        nx = self.nx if self.nx is not None else max(1, int(round(ny * self.L / self.h)))
        return nx, ny

    def domain(self) -> Domain:
        L, h = self.L, self.h
        return Domain.rectangle(0.0, -h / 2, L, h / 2, names=("bottom", "right", "top", "left"),
                                points={"tip": (L, 0.0)})

    def boundary_conditions(self) -> list:
        P, h = self.load, self.h
        if self.traction == "parabolic":
            def t(x, y):
                return 0.0 * y, 1.5 * P / h * (1.0 - 4.0 * y**2 / h**2)
        else:
            def t(x, y):
                return 0.0 * y, P / h + 0.0 * y
        return [Displacement("left", 0.0, 0.0), Traction("right", t)]

    def mesh_controls(self) -> dict:
        """gmsh size for ``crackkit sif`` (the static analysis uses :meth:`continuum_mesh`)."""
        nx, ny = self.cells
        size = min(self.h / ny, self.L / nx)
        return {"h": size, "h_tip": size}

    def continuum_mesh(self):
        """Structured ``nx x ny`` triangle mesh with named sides and the ``tip`` point.

        Returns
        -------
        (skfem.MeshTri, dict)
            The mesh with boundaries ``left``, ``right``, ``top``, ``bottom`` and
            the named points present as vertices (``tip`` = ``(L, 0)`` for even ``ny``).
        """
        L, h = self.L, self.h
        nx, ny = self.cells
        tol = 1e-9 * max(L, h)
        mesh = rectangle_mesh(L, h, nx, ny).with_boundaries({
            "left": lambda x: np.abs(x[0]) < tol,
            "right": lambda x: np.abs(x[0] - L) < tol,
            "bottom": lambda x: np.abs(x[1] + h / 2) < tol,
            "top": lambda x: np.abs(x[1] - h / 2) < tol,
        })
        points = {}
        for name, (px, py) in self.domain().points.items():
            d = np.hypot(mesh.p[0] - px, mesh.p[1] - py)
            k = int(np.argmin(d))
            if d[k] < tol:
                points[name] = k
        return mesh, points

    # -- reference and summary ----------------------------------------------------------------
    def beam_theory(self) -> dict:
        """Timoshenko's tip deflection and its bending and shear parts (small strain)."""
        lin = self.material().linearized()
        E, nu = float(lin.E), float(lin.nu)
        plane = getattr(lin, "plane", "strain")
        Ep = E / (1.0 - nu**2) if plane == "strain" else E
        G = E / (2.0 * (1.0 + nu))
        L, h, P = self.L, self.h, self.load
        bending = P * L**3 / (3.0 * Ep * h**3 / 12.0)
        shear = P * L / (5.0 / 6.0 * G * h)
        return {"tip_deflection": bending + shear, "bending": bending, "shear": shear, "E_prime": Ep,
                "kappa_s": 5.0 / 6.0}

    def static_summary(self, result) -> dict:
        """Tip deflection ``u_y(L, 0)`` of a solved model, with the beam-theory value."""
        tip = result.displacement_at(np.array([[self.L], [0.0]]))[:, 0]
        ref = self.beam_theory()
        delta = float(tip[1])
        return {"tip_deflection": delta, "tip_displacement": [float(tip[0]), delta],
                "beam_theory": ref["tip_deflection"],
                "beam_theory_parts": {k: ref[k] for k in ("bending", "shear", "E_prime", "kappa_s")},
                "ratio_to_beam_theory": delta / ref["tip_deflection"] if ref["tip_deflection"] else math.nan,
                "element": self.element, "cells": list(self.cells)}
