"""An elastic block pressed onto a rigid plane and dragged: Coulomb stick and slip."""
from __future__ import annotations

import numpy as np
import skfem

from .base import Param, Problem
from ..materials import LinearElastic, NeoHookean, NeoHookeanIncompressible, SaintVenantKirchhoff


class SlidingBlock(Problem):
    """Elastic block (``W`` x ``H``) pressed with ``normal_load`` onto a rigid plane and dragged by ``slip``.

    Two phases on a pseudo-time ``t``: for ``0 <= t <= 1`` the normal load
    (force per unit thickness, a uniform pressure on the top) is ramped up
    with the top held in ``x``; for ``1 <= t <= 2`` the top is moved
    tangentially by ``slip`` at constant load. Friction ``mu`` acts on the
    bottom. Once the whole bottom slides the tangential force is
    ``mu N`` and the frictional dissipation grows by ``mu N`` per unit
    sliding distance; before that (stick, partial slip) it is below ``mu N``.
    """

    name = "sliding-block"
    analysis = "contact"
    description = "elastic block pressed onto a rigid plane and dragged (Coulomb friction)"
    source = "Coulomb's law: T = mu N in sliding, U_f = mu N s"
    parameters = {
        "W": Param(1.0, "block width", gt=0.0),
        "H": Param(0.5, "block height", gt=0.0),
        "normal_load": Param(10.0, "normal force per unit thickness", gt=0.0),
        "slip": Param(0.05, "tangential displacement of the top in phase 2"),
        "mu": Param(0.3, "friction coefficient", ge=0.0),
        **Problem.elastic_parameters(E=1000.0, nu=0.3),
        "nx": Param(10, "elements along the width", ge=1),
        "ny": Param(5, "elements along the height", ge=1),
        "element": Param("P2", "displacement element", choices=("P1", "P2")),
        "penalty_factor": Param(100.0, "normal penalty eps_N = factor E' / h", gt=0.0),
        "large_deformation": Param(False, "finite strain (total Lagrangian)"),
        "law": Param("linear-elastic", "material law (finite-strain laws with large_deformation=true)",
                     choices=("linear-elastic", "saint-venant-kirchhoff", "neo-hookean", "neo-hookean-incompressible")),
        "steps": Param(20, "steps over both phases", ge=2),
    }

    def mesh(self):
        W, H = self.W, self.H
        m = skfem.MeshTri.init_tensor(np.linspace(0.0, W, self.nx + 1), np.linspace(0.0, H, self.ny + 1))
        tol = 1e-9 * max(W, H)
        return m.with_boundaries({"bottom": lambda x: np.abs(x[1]) < tol,
                                  "top": lambda x: np.abs(x[1] - H) < tol,
                                  "left": lambda x: np.abs(x[0]) < tol,
                                  "right": lambda x: np.abs(x[0] - W) < tol})

    def material(self):
        laws = {"saint-venant-kirchhoff": SaintVenantKirchhoff, "neo-hookean": NeoHookean,
                "neo-hookean-incompressible": NeoHookeanIncompressible}
        if self.law == "linear-elastic":
            return LinearElastic(self.E, self.nu, self.plane)
        return laws[self.law](E=self.E, nu=self.nu)

    def contact_setup(self):
        # contact pulls in scipy.spatial (~0.15 s): only the contact analysis needs it, not `import crackkit.api`
        from ..contact import Body, Fix, Load, PairSpec, RigidSurface  # deferred: import cost
        from ..contact.solver import ContactSetup  # deferred: import cost

        slip = self.slip
        q = self.normal_load / self.W
        block = Body("block", self.mesh(), self.material(),
                     [Load("top", (0.0, -q)), Fix("top", ux=lambda t: slip * min(max(t - 1.0, 0.0), 1.0))],
                     element=self.element, large_deformation=self.large_deformation, seat=(0.0, -1.0))
        L = self.W + abs(slip)
        ground = RigidSurface("ground", [(-L, 0.0), (2 * L, 0.0)], side="left")
        pair = PairSpec("block", ["bottom"], "ground", mu=self.mu, penalty_factor=self.penalty_factor,
                        name="contact")
        return ContactSetup([block], [pair], [ground], t_end=2.0, steps=2 * (self.steps // 2))

    def contact_summary(self, result) -> dict:
        """Forces, dissipation and the sliding distance of the bottom (pressure-weighted)."""
        from ..contact.search import shape  # deferred: import cost

        pr = result.model.pairs[0]
        last = result.steps[-1].pairs[pr.name]
        N, T = last["normal"], abs(last["tangential"])
        pts = pr.last
        Nf, _, _ = shape(pr.slave.nn, pts.xi)
        X = np.einsum("na,naj->nj", Nf, pr.slave.X[pts.facet])
        w = pts.wj * pts.p
        s_bar = float(np.sum(w * (pts.x[:, 0] - X[:, 0])) / max(np.sum(w), 1e-300))
        ratio = [abs(s.pairs[pr.name]["tangential"]) / max(self.mu * s.pairs[pr.name]["normal"], 1e-300)
                 for s in result.steps]
        return {"normal_force": N, "tangential_force": T, "U_f": result.U_f,
                "friction_ratio": T / max(self.mu * N, 1e-300), "sliding_distance": s_bar,
                "U_f_reference": self.mu * N * s_bar,
                "U_f_error": result.U_f / max(self.mu * N * s_bar, 1e-300) - 1.0,
                "t": [s.t for s in result.steps], "T_over_muN": ratio}
