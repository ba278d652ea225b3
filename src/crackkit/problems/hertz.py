"""Hertz line contact: an elastic cylinder pressed onto a rigid plane or an elastic half-space."""
from __future__ import annotations

import math

import numpy as np

from ..geometry import Arc, Domain, Line
from .base import Param, Problem
from ..mesh import build_mesh
from ..materials import LinearElastic, NeoHookean, NeoHookeanIncompressible, SaintVenantKirchhoff


def hertz_2d(load: float, R: float, E_star: float) -> tuple[float, float]:
    """Half-width ``a = sqrt(4 P R / (pi E*))`` and peak pressure ``p0 = 2 P / (pi a)`` (plane strain)."""
    a = math.sqrt(4.0 * load * R / (math.pi * E_star))
    return a, 2.0 * load / (math.pi * a)


def edge_of_contact(x: np.ndarray, p: np.ndarray) -> float:
    """Where the pressure profile ``p(x)`` (``x >= 0``) vanishes.

    ``p^2`` is extrapolated linearly to zero from the last two loaded points
    (a square-root edge, as any smooth contact edge has, gives a straight line
    in ``p^2``); no global shape is assumed.
    """
    o = np.argsort(x)
    x, p = x[o], p[o]
    on = np.nonzero(p > 0)[0]
    if len(on) < 2:
        return float(x[on[-1]]) if len(on) else 0.0
    i2 = on[-1]
    i1 = on[-2]
    q1, q2 = p[i1] ** 2, p[i2] ** 2
    if q1 <= q2:
        return float(x[i2])
    return float(x[i2] + q2 * (x[i2] - x[i1]) / (q1 - q2))


class Hertz(Problem):
    """Elastic cylinder (radius ``R``) pressed with ``load`` (force per unit thickness) onto a plane.

    Plane strain, linear elastic (``large_deformation=true`` for finite
    strain). By symmetry the right half is modelled: a quarter disc, centre
    ``(0, R)``, touching the plane ``y = 0`` at the origin, with ``u_x = 0``
    on its axis and the load as a uniform traction on its flat top. With
    ``rigid=true`` the plane is a rigid surface; with ``rigid=false`` it is
    the top of an elastic block of the same material (``half_width`` x
    ``depth``, bottom fixed, ``u_x = 0`` on the axis).

    Reference: Johnson, *Contact Mechanics* (1985), sect. 4.2 / 5.6:
    ``a = sqrt(4 P R / (pi E*))``, ``p(x) = p0 sqrt(1 - x^2/a^2)``,
    ``p0 = 2 P / (pi a)``, ``1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2``.
    """

    name = "hertz"
    analysis = "contact"
    description = "Hertz line contact of a cylinder on a rigid plane or an elastic half-space"
    source = "Johnson (1985), Contact Mechanics, 4.2"
    parameters = {
        "R": Param(1.0, "cylinder radius", gt=0.0),
        "load": Param(10.0, "force per unit thickness", gt=0.0),
        "rigid": Param(True, "rigid plane (true) or elastic half-space of the same material (false)"),
        **Problem.elastic_parameters(E=1000.0, nu=0.3),
        "h": Param(0.125, "element size away from the contact (x R)", gt=0.0),
        "h_contact": Param(0.05, "element size in the contact zone, relative to the Hertz half-width", gt=0.0),
        "half_width": Param(1.0, "half-width of the half-space block (x R)", gt=0.0),
        "depth": Param(1.0, "depth of the half-space block (x R)", gt=0.0),
        "mu": Param(0.0, "friction coefficient", ge=0.0),
        "penalty_factor": Param(None, "normal penalty eps_N = factor E' / h (default 100 rigid, 10 elastic)",
                                gt=0.0, kind="float", optional=True),
        "scheme": Param("sts", "contact discretisation", choices=("sts", "nts")),
        "large_deformation": Param(False, "finite strain (total Lagrangian)"),
        "law": Param("linear-elastic", "material law (finite-strain laws with large_deformation=true)",
                     choices=("linear-elastic", "saint-venant-kirchhoff", "neo-hookean", "neo-hookean-incompressible")),
        "steps": Param(4, "load steps", ge=1),
    }

    def E_star(self) -> float:
        Ep = self.E / (1.0 - self.nu**2)
        return Ep if self.rigid else Ep / 2.0

    def reference(self) -> dict:
        a, p0 = hertz_2d(self.load, self.R, self.E_star())
        return {"hertz_half_width": a, "hertz_peak_pressure": p0, "E_star": self.E_star()}

    def domain(self) -> Domain:
        R = self.R
        return Domain((Arc((0.0, 0.0), (R, R), (0.0, R), "surface"), Line((R, R), (0.0, R), "top"),
                       Line((0.0, R), (0.0, 0.0), "axis")))

    def block_domain(self) -> Domain:
        W, D = self.half_width * self.R, self.depth * self.R
        return Domain.rectangle(0.0, -D, W, 0.0, names=("bottom", "right", "top", "axis"))

    def _mesh(self, dom: Domain):
        a = self.reference()["hertz_half_width"]
        hc = self.h_contact * a
        h = max(self.h * self.R, hc)
        return build_mesh(dom, [], h=h, h_tip=hc, refine=[(0.0, 0.0, hc, 1.6 * a)], growth=0.3)

    def material(self):
        laws = {"saint-venant-kirchhoff": SaintVenantKirchhoff, "neo-hookean": NeoHookean,
                "neo-hookean-incompressible": NeoHookeanIncompressible}
        if self.law == "linear-elastic":
            return LinearElastic(self.E, self.nu, self.plane)
        return laws[self.law](E=self.E, nu=self.nu)

    def contact_setup(self):
        # contact pulls in scipy.spatial (~0.15 s): only the contact analysis needs it, not `import crackkit.api`
        from ..contact import Body, Fix, Load, PairSpec, RigidSurface  # deferred: import cost
        from ..contact.bodies import curved_mesh  # deferred: import cost
        from ..contact.solver import ContactSetup  # deferred: import cost

        mat = self.material()
        half = 0.5 * self.load / self.R
        mesh = curved_mesh(self._mesh(self.domain()), {"surface": ((0.0, self.R), self.R)})
        cyl = Body("cylinder", mesh, mat,
                   [Fix("axis", ux=0.0), Load("top", (0.0, -half))],
                   large_deformation=self.large_deformation, seat=(0.0, -1.0))
        bodies = [cyl]
        rigid = []
        if self.rigid:
            rigid = [RigidSurface("plane", [(-self.R, 0.0), (2.0 * self.R, 0.0)], side="left")]
            pair = PairSpec("cylinder", ["surface"], "plane", mu=self.mu, penalty_factor=self.penalty_factor,
                            scheme=self.scheme, name="contact")
        else:
            blk = Body("halfspace", self._mesh(self.block_domain()), mat,
                       [Fix("axis", ux=0.0), Fix("bottom", ux=0.0, uy=0.0)],
                       large_deformation=self.large_deformation)
            bodies.append(blk)
            pair = PairSpec("cylinder", ["surface"], "halfspace", ["top"], mu=self.mu,
                            penalty_factor=self.penalty_factor, scheme=self.scheme, name="contact")
        # the cylinder is seated and loaded from first touch: the approach grows like
        # P (c - ln P), so the first step's work is integrated over geometric internal nodes
        return ContactSetup(bodies, [pair], rigid, t_end=1.0, steps=self.steps, seat_substeps=5)

    def nominal_profile(self, result) -> dict:
        """Pressure per reference length at the reference positions of the slave points.

        Hertz's theory is linear: its pressure and half-width refer to the
        undeformed surface. The contact itself works in the current
        configuration (Cauchy pressure per current length at current
        positions); at Hertz strains of a few per cent the two differ by that
        much, so the comparison uses ``p j / j0`` at ``X``.
        """
        from ..contact.search import shape  # deferred: import cost

        pr = result.model.pairs[0]
        pts = pr.last
        N, dN, _ = shape(pr.slave.nn, pts.xi)
        X = np.einsum("na,naj->nj", N, pr.slave.X[pts.facet])
        j0 = np.linalg.norm(np.einsum("na,naj->nj", dN, pr.slave.X[pts.facet]), axis=1)
        j = pts.wj / pts.w
        o = np.argsort(X[:, 0])
        return {"x": X[o, 0], "p": (pts.p * j / j0)[o], "x_current": pts.x[o, 0], "p_current": pts.p[o]}

    def contact_summary(self, result) -> dict:
        pr = result.model.pairs[0]
        pts = pr.last
        prof = self.nominal_profile(result)
        a = edge_of_contact(prof["x"], prof["p"])
        p_peak = float(prof["p"].max()) if len(prof["p"]) else 0.0
        ref = self.reference()
        on = pts.p > 0
        h_c = float(np.median(pr.slave.L0[np.unique(pts.facet[on])])) if on.any() else pr.slave.h
        pen = float(max(0.0, -pts.gap.min())) if len(pts.gap) else 0.0
        return {"contact_half_width": a, "peak_pressure": p_peak, **ref,
                "half_width_error": a / ref["hertz_half_width"] - 1.0,
                "peak_pressure_error": p_peak / ref["hertz_peak_pressure"] - 1.0,
                "contact_half_width_current": edge_of_contact(prof["x_current"], prof["p_current"]),
                "peak_pressure_current": float(prof["p_current"].max()) if len(prof["p"]) else 0.0,
                "total_force": 2.0 * float(np.sum(pts.wj * pts.p)),
                "max_penetration": pen, "element_size_contact": h_c, "penetration_over_h": pen / h_c,
                "penalty": pr.eps}

    def profile(self, result) -> dict:
        """Nominal pressure profile ``x, p`` (see :meth:`nominal_profile`)."""
        return self.nominal_profile(result)
