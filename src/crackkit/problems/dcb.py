"""Double cantilever beam (DCB) in mode I with a cohesive interface along the mid-plane."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError
from ..geometry import CrackPath, Domain, Line
from .base import Displacement, Param, Problem
from ..registry import installed_components as components, parameter_names
from ..cohesive.model import CohesiveCrack


class DCB(Problem):
    """Double cantilever beam: two isotropic arms of thickness ``h`` bonded by a cohesive interface.

    The specimen spans ``0 <= x <= L``, ``-h <= y <= h``; the mid-plane ``y = 0``
    is a traction-free pre-crack from the loaded end ``x = 0`` to ``x = a0`` and
    a cohesive interface from ``a0`` to the far end (the crack cuts through
    the body, the arms are held together only by the interface). The loaded
    end faces of the arms (``left_upper``, ``left_lower``) have prescribed
    ``u_y = +-Delta/2`` (``u_x`` free, so the end sections rotate freely: a
    hinged load line), ``Delta`` growing to ``opening`` under displacement
    control. The far end is **free**, as in the standard test (ASTM D5528,
    ISO 15024): only ``u_x = 0`` at its two corners removes the rigid motions,
    which by symmetry gives no reaction.

    2D model per unit width; forces and energies are reported for the width
    ``b``. In plane strain the beam formulas use ``E' = E / (1 - nu^2)``.

    References
    ----------
    Corrected beam theory (Williams 1989; Kanninen 1973):
    ``C = Delta / P = 8 (a + chi h)^3 / (E' b h^3)`` with Williams's root-rotation
    correction for an isotropic arm
    ``chi = sqrt(E' / (11 G) (3 - 2 (Gamma / (1 + Gamma))^2))``,
    ``Gamma = 1.18 E' / G``; LEFM with the corrected length gives the
    initiation (peak) load ``P_c = b sqrt(E' G_c h^3 / 12) / (a0 + chi h)``.
    Propagation: eliminating the crack length between ``C(a)`` and
    ``G = 12 P^2 (a + chi h)^2 / (E' b^2 h^3) = G_c`` gives
    ``P = sqrt(2/3) (b G_c)^(3/4) (E' I)^(1/4) / sqrt(Delta)``,
    ``I = b h^3 / 12``, independent of ``chi``.

    J. G. Williams, "End corrections for orthotropic DCB specimens",
    *Compos. Sci. Technol.* 35 (1989) 367-376; M. F. Kanninen, "An augmented
    double cantilever beam model for studying crack propagation and arrest",
    *Int. J. Fract.* 9 (1973) 83-92.
    """

    name = "dcb"
    analysis = "cohesive"
    description = "double cantilever beam, mode I, cohesive interface along the mid-plane"
    source = "Williams (1989), Kanninen (1973): corrected beam theory of the DCB"
    parameters = {
        "L": Param(40.0, "specimen length", gt=0.0),
        "h": Param(1.0, "thickness of each arm", gt=0.0),
        "b": Param(1.0, "out-of-plane width (forces and energies are for this width)", gt=0.0),
        "a0": Param(25.0, "pre-crack length (traction-free) from the loaded end", gt=0.0),
        **Problem.elastic_parameters(E=1.0e5, nu=0.3, plane="strain"),
        "Gc": Param(0.3, "fracture energy of the interface", gt=0.0),
        "sigma_max": Param(40.0, "cohesive strength", gt=0.0),
        "law": Param("bilinear", "traction-separation law (registered name)"),
        "K0": Param(None, "initial stiffness of the interface (default 10 E / h)", gt=0.0, kind="float",
                    optional=True),
        "opening": Param(None, "final total opening Delta of the loaded ends (default 1.5 times the LEFM "
                         "peak opening: 3.78 with the defaults)", gt=0.0, kind="float", optional=True),
        "steps": Param(40, "load increments up to the final opening (adapted: cut back, grown)", ge=1),
        "n_h": Param(4, "elements through the thickness of each arm (bulk size h / n_h)", ge=1),
        "n_cz": Param(10.0, "cohesive elements in the estimated cohesive zone length", gt=0.0),
        "h_mesh": Param(None, "bulk element size (overrides n_h)", gt=0.0, kind="float", optional=True),
        "h_cohesive": Param(None, "cohesive element size (overrides n_cz)", gt=0.0, kind="float",
                            optional=True),
        "viscosity": Param(0.0, "viscous regularisation eta of the interface (0: none)", ge=0.0),
        "stabilization": Param(0.0, "automatic viscous stabilisation at a local limit point, relative to the "
                               "law's softening stiffness over one increment (0: off, the run stops there)",
                               ge=0.0),
    }

    def check(self) -> None:
        if not self.a0 < self.L - 2.0 * self.h:
            raise ParameterError("a0", self.a0, f"a pre-crack shorter than L - 2 h = {self.L - 2 * self.h:g}")

        components().cohesive_laws.get(self.law)
        if self.params["opening"] is None:
            self.params["opening"] = 1.5 * self.peak_force() * self.compliance()

    # -- geometry and loads ---------------------------------------------------------
    def domain(self) -> Domain:
        L, h = self.L, self.h
        pieces = (Line((0.0, -h), (L, -h), "bottom"), Line((L, -h), (L, 0.0), "right_lower"),
                  Line((L, 0.0), (L, h), "right_upper"), Line((L, h), (0.0, h), "top"),
                  Line((0.0, h), (0.0, 0.0), "left_upper"), Line((0.0, 0.0), (0.0, -h), "left_lower"))
        return Domain(pieces, points={"far_upper": (L, h), "far_lower": (L, -h)})

    def cracks(self) -> list[CrackPath]:
        """The whole mid-plane: pre-crack and cohesive part (a through crack)."""
        return [CrackPath(np.array([[0.0, 0.0], [self.a0, 0.0], [self.L, 0.0]]))]

    def cohesive_cracks(self) -> list:
        return [CohesiveCrack(self.cracks()[0], free=((0.0, 0.0), (self.a0, 0.0)), grow_ends=())]

    def boundary_conditions(self) -> list:
        d = 0.5 * self.opening
        return [Displacement("left_upper", uy=d), Displacement("left_lower", uy=-d),
                Displacement("far_upper", ux=0.0), Displacement("far_lower", ux=0.0)]

    def cohesive_law(self):
        """The interface law; its initial stiffness ``K0`` defaults to ``10 E / h``.

        The arms' own transverse stiffness (about ``2 E' / h``) governs the
        elastic foundation of the bonded part, so ``K0 = 10 E / h`` adds little
        compliance (the initial stiffness is within 0.2% of a stiffer
        interface), while a much stiffer interface (``1e3 E / h`` and up) makes
        the onset kink of the bilinear law so sharp that Newton's iterations
        cycle whenever a new node reaches the strength.
        """
        cls = components().cohesive_laws.get(self.law)
        kw = {"Gc": self.Gc, "sigma_max": self.sigma_max}
        accepted = parameter_names(cls)
        if accepted is None or "K0" in accepted:
            kw["K0"] = self.K0 if self.K0 is not None else 10.0 * self.E / self.h
        return components().cohesive_laws.create(self.law, **kw)

    @property
    def thickness(self) -> float:
        return self.b

    def force_measure(self) -> tuple[str, int]:
        """Where the reported force is the reaction: the upper arm's end face, y."""
        return ("left_upper", 1)

    def displacement_measure(self, lam: float) -> float:
        """Total opening of the loaded ends at load parameter ``lam``."""
        return lam * self.opening

    # -- mesh -------------------------------------------------------------------------
    def cohesive_zone_length(self) -> float:
        """Estimated cohesive zone length.

        ``l_ch = E' G_c / sigma_max^2`` (Hillerborg); in slender arms
        (``l_ch > h``) the zone is ``l_ch^(1/4) h^(3/4)`` (Yang & Cox 2005,
        Turon et al. 2007).
        """
        lch = self.E_prime * self.Gc / self.sigma_max**2
        return lch ** 0.25 * self.h ** 0.75 if lch > self.h else lch

    def cohesive_element_size(self) -> float:
        if self.h_cohesive is not None:
            return self.h_cohesive
        return min(self.bulk_element_size(), self.cohesive_zone_length() / self.n_cz)

    def bulk_element_size(self) -> float:
        return self.h_mesh if self.h_mesh is not None else self.h / self.n_h

    def mesh_controls(self) -> dict:
        hc = self.cohesive_element_size()
        return {"h": max(self.bulk_element_size(), hc), "h_tip": hc, "h_crack": hc, "growth": 0.5,
                "allow_split": True}

    # -- references ------------------------------------------------------------------
    @property
    def E_prime(self) -> float:
        return self.E / (1.0 - self.nu**2) if self.plane == "strain" else self.E

    @property
    def shear_modulus(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    def chi(self) -> float:
        """Williams's crack-length correction factor for an isotropic arm."""
        ratio = self.E_prime / self.shear_modulus
        gamma = 1.18 * ratio
        return math.sqrt(ratio / 11.0 * (3.0 - 2.0 * (gamma / (1.0 + gamma)) ** 2))

    def compliance(self, a: float | None = None) -> float:
        """Corrected beam theory ``Delta / P`` at crack length ``a`` (default ``a0``)."""
        a = self.a0 if a is None else a
        return 8.0 * (a + self.chi() * self.h) ** 3 / (self.E_prime * self.b * self.h**3)

    def peak_force(self) -> float:
        """LEFM initiation load with the corrected crack length ``a0 + chi h``."""
        return self.b * math.sqrt(self.E_prime * self.Gc * self.h**3 / 12.0) / (self.a0 + self.chi() * self.h)

    def propagation_force(self, opening) -> np.ndarray:
        """``P = sqrt(2/3) (b G_c)^(3/4) (E' I)^(1/4) / sqrt(Delta)`` during propagation."""
        EI = self.E_prime * self.b * self.h**3 / 12.0
        return math.sqrt(2.0 / 3.0) * (self.b * self.Gc) ** 0.75 * EI**0.25 / np.sqrt(np.asarray(opening, float))

    def reference(self) -> dict:
        """Closed-form values for the summary."""
        Pc = self.peak_force()
        return {"chi": self.chi(), "compliance": self.compliance(), "stiffness": 1.0 / self.compliance(),
                "peak_force": Pc, "peak_opening": Pc * self.compliance(),
                "cohesive_zone_length": self.cohesive_zone_length(), "E_prime": self.E_prime}
