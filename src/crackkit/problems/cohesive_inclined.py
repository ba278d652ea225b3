"""The inclined centre crack of ``center-crack`` with a cohesive zone ahead of each tip."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import CrackPath, Domain
from .base import Displacement, Param, Problem
from ..registry import installed_components as components
from ..cohesive.model import CohesiveCrack


class CohesiveInclined(Problem):
    """A ``W`` x ``H`` plate with a traction-free central crack of half-length ``a`` at ``beta_deg``,
    continued at each tip by a straight cohesive segment of length ``a_cz``.

    Displacement control: ``u_y = +-Delta/2`` on the top and bottom edges
    (``u_x`` free, ``u_x = 0`` at the bottom-left corner), ``Delta`` growing to
    ``opening``. Both cohesive tips grow by insertion of cohesive segments of
    length ``da`` in the direction chosen by the criterion when the leading
    cohesive point reaches damage onset (``analysis = "cohesive"``).

    With a process zone small compared with ``a`` the first kink should be
    the LEFM kink of the same criterion for the traction-free crack
    (:meth:`cracks` is that crack alone, so ``crackkit.fracture.lefm.solve_problem(problem)``
    solves the LEFM configuration):
    the straight cohesive extension keeps the crack's inclination, hence its
    mode mixity. The cohesive zone length is estimated as Hillerborg's
    ``E' G_c / sigma_max^2``.
    """

    name = "cohesive-inclined"
    analysis = "cohesive"
    description = "inclined centre crack with cohesive zones ahead of the tips, grown by cohesive insertion"
    source = "center-crack with cohesive tips; LEFM kink of Erdogan & Sih (1963), Sih (1974), Hussain et al. (1974)"
    parameters = {
        "W": Param(1.0, "width", gt=0.0),
        "H": Param(1.0, "height", gt=0.0),
        "a": Param(0.1, "half length of the traction-free crack", gt=0.0),
        "beta_deg": Param(30.0, "crack angle from the x axis (deg)", ge=-90.0, le=90.0),
        **Problem.elastic_parameters(E=1.0, nu=0.3, plane="strain"),
        "Gc": Param(1.0e-3, "fracture energy of the cohesive law", gt=0.0),
        "sigma_max": Param(0.45, "cohesive strength", gt=0.0),
        "law": Param("bilinear", "traction-separation law (registered name)"),
        "K0": Param(None, "initial cohesive stiffness (default: the law's)", gt=0.0, kind="float", optional=True),
        "opening": Param(None, "final relative displacement Delta of the top and bottom edges (default 1.6 "
                         "times the LEFM estimate of the critical opening: 0.0995 with the defaults)", gt=0.0,
                         kind="float", optional=True),
        "steps": Param(40, "load increments up to the final opening", ge=1),
        "a_cz": Param(0.002, "length of the initial cohesive segment ahead of each tip", gt=0.0),
        "da": Param(0.002, "length of each inserted cohesive segment", gt=0.0),
        "h": Param(0.1, "element size away from the crack", gt=0.0),
        "h_cohesive": Param(0.001, "element size along the cohesive parts", gt=0.0),
        "r_c": Param(None, "sampling radius of field-based criteria (default 6 h_cohesive)", gt=0.0,
                     kind="float", optional=True),
        "sif_radius": Param(None, "radius of the interaction integral at a cohesive tip "
                            "(default 2.5 (a_cz + da))", gt=0.0, kind="float", optional=True),
        "insertions": Param(10, "maximum number of cohesive insertions", ge=0),
        "viscosity": Param(0.0, "viscous regularisation eta of the interface (0: none)", ge=0.0),
        "stabilization": Param(0.0, "automatic viscous stabilisation at a local limit point, relative to the "
                               "law's softening stiffness over one increment (0: off, the run stops there)",
                               ge=0.0),
    }

    def check(self) -> None:
        b = math.radians(self.beta_deg)
        reach = self.a + self.a_cz + 2 * self.da
        if not (reach * abs(math.cos(b)) < self.W / 2 and reach * abs(math.sin(b)) < self.H / 2):
            raise ParameterError("a", self.a, "a crack (with its cohesive segments) that fits inside the plate")
        if not self.h_cohesive <= self.h:
            raise ParameterError("h_cohesive", self.h_cohesive, f"a size <= h = {self.h:g}")

        components().cohesive_laws.get(self.law)
        if self.params["opening"] is None:
            self.params["opening"] = 1.6 * self.critical_opening()

    def critical_opening(self) -> float:
        """LEFM estimate of the opening at which the crack starts to grow.

        Remote stress ``sigma = E' Delta / H``; the energy release rate of the
        inclined crack in an infinite plate, ``G = (K_I^2 + K_II^2) / E'`` with
        ``K_I = sigma sqrt(pi a) cos^2 b``, ``K_II = sigma sqrt(pi a) sin b cos b``,
        i.e. ``sqrt(G E') = sigma sqrt(pi a) |cos b|``, equals ``G_c``
        (``|cos b|`` is kept above 0.25: a crack along the load has no driving force).
        """
        Ep = self.E / (1.0 - self.nu**2) if self.plane == "strain" else self.E
        c = max(abs(math.cos(math.radians(self.beta_deg))), 0.25)
        sigma_c = math.sqrt(Ep * self.Gc / (math.pi * self.a)) / c
        return sigma_c * self.H / Ep

    # -- geometry and loads ---------------------------------------------------------
    def domain(self) -> Domain:
        W, H = self.W, self.H
        return Domain.rectangle(-W / 2, -H / 2, W / 2, H / 2,
                                points={"corner_left": (-W / 2, -H / 2), "corner_right": (W / 2, -H / 2)})

    def _ends(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        b = math.radians(self.beta_deg)
        d = np.array([math.cos(b), math.sin(b)])
        return -self.a * d, self.a * d, d

    def cracks(self) -> list[CrackPath]:
        """The traction-free crack alone (the LEFM configuration)."""
        p0, p1, _ = self._ends()
        return [CrackPath(np.array([p0, p1]), interior=True)]

    def cohesive_cracks(self) -> list:
        p0, p1, d = self._ends()
        c = self.a_cz
        path = CrackPath(np.array([p0 - c * d, p0, p1, p1 + c * d]), interior=True)
        return [CohesiveCrack(path, free=(tuple(p0), tuple(p1)), grow_ends=(0, -1))]

    def boundary_conditions(self) -> list:
        d = 0.5 * self.opening
        return [Displacement("top", uy=d), Displacement("bottom", uy=-d), Displacement("corner_left", ux=0.0)]

    def cohesive_law(self):
        kw = {"Gc": self.Gc, "sigma_max": self.sigma_max}
        if self.K0 is not None:
            kw["K0"] = self.K0
        return components().cohesive_laws.create(self.law, **kw)

    @property
    def thickness(self) -> float:
        return 1.0

    def force_measure(self) -> tuple[str, int]:
        return ("top", 1)

    def displacement_measure(self, lam: float) -> float:
        return lam * self.opening

    # -- mesh -------------------------------------------------------------------------
    def cohesive_zone_length(self) -> float:
        """Hillerborg's characteristic length ``E' G_c / sigma_max^2``."""
        Ep = self.E / (1.0 - self.nu**2) if self.plane == "strain" else self.E
        return Ep * self.Gc / self.sigma_max**2

    def mesh_controls(self) -> dict:
        """Fine (``h_cohesive``) around each cohesive end, over the cohesive segments and beyond."""
        hc = self.h_cohesive
        return {"h": self.h, "h_tip": hc, "tip_radius": self.a_cz + self.da + 2.0 * hc, "growth": 0.25}

    def default_sif_radius(self) -> float:
        """Interaction-integral radius at a cohesive tip: its plateau (0.3 of it) holds the cohesive segment."""
        return self.sif_radius if self.sif_radius is not None else 2.5 * (self.a_cz + self.da)

    def reference(self) -> dict:
        b = math.radians(self.beta_deg)
        return {"cohesive_zone_length": self.cohesive_zone_length(),
                "K_I_infinite_plate_per_stress": math.sqrt(math.pi * self.a) * math.cos(b) ** 2,
                "K_II_infinite_plate_per_stress": math.sqrt(math.pi * self.a) * math.sin(b) * math.cos(b)}
