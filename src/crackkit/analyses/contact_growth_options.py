"""The result and the run options of the contact-growth analysis.

:class:`ContactGrowthResult` (what :func:`crackkit.analyses.contact_growth.grow_contact`
produced, and its ``summary.json``) and :class:`ContactGrowthOptions` (its run
options, checked once).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .base import RUN_OPTIONS, GrowthCriteriaOptions, RunResult, option
from ..errors import ParameterError
from ..contact.solver import ContactModel
from ..fracture.kink_control import KINK_CONTROLS

__all__ = ["ContactGrowthResult", "ContactGrowthOptions", "TIP_READINGS"]

#: How the criteria of a contact-growth run read the cohesive tip (``tip_reading``):
#: ``"energy"``: the sampled fields at ``r_c`` (``source="fields"``; under finite strain the
#: energy density ``W(F)`` of the body's material and the Cauchy stress), ``"williams"``: ``K`` of
#: the Williams fit with the linearised material (``source="k"``; under finite strain on a ring
#: where ``|Grad u| <= strain_limit``), ``"zone"``: ``K`` of the cohesive zone's tractions
#: (:func:`crackkit.fracture.zone_k.zone_k`, ``source="k"``; no annulus: it holds with a tool
#: inside the process zone).
TIP_READINGS = ("energy", "williams", "zone")


@dataclass
class ContactGrowthResult(RunResult):
    """What :func:`grow_contact` produced (also written to files when ``out`` was given)."""

    analysis = "contact-growth"

    criterion: str
    criteria: tuple
    da: float
    r_c: float
    sif_method: str = "fit"
    tip_reading: str = "williams"
    kinks: list = field(default_factory=list)
    insertions: int = 0
    steps: int = 0
    cutbacks: int = 0
    model: ContactModel | None = None
    x: np.ndarray | None = None
    notes: list = field(default_factory=list)
    friction_transfer: str = ""
    extra: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """``summary.json`` of a contact-growth run: energies, peak force, insertions, kinks, the final path."""
        base = super().summary()
        err = self.column("energy_error")
        last = self.history[-1] if self.history else {}
        F = self.column("force")
        k = int(np.nanargmax(F)) if F.size and np.isfinite(F).any() else None
        return {"problem": self.problem, "analysis": "contact-growth", "parameters": self.parameters,
                "criterion": self.criterion, "criteria": list(self.criteria), "da": self.da, "r_c": self.r_c,
                "sif_method": self.sif_method, "tip_reading": self.tip_reading,
                "steps": self.steps, "insertions": self.insertions, "cutbacks": self.cutbacks,
                "stop_reason": self.stop_reason, "wall_time": self.wall_time,
                "crackkit_version": base["crackkit_version"],
                "max_energy_error": float(np.nanmax(np.abs(err[1:]))) if err.size > 1 else 0.0,
                "W_ext": last.get("W_ext"), "U_S": last.get("U_S"), "U_coh": last.get("U_coh"),
                "U_G": last.get("U_G"), "U_f": last.get("U_f"), "remesh_energy": last.get("remesh_energy"),
                "U_jump": last.get("U_jump"),
                "peak_force": None if k is None else float(F[k]),
                "final_crack_length": last.get("crack_length"), "final_broken_length": last.get("broken_length"),
                "kinks": self.kinks, "notes": self.notes, "friction_transfer": self.friction_transfer,
                "final_path": [c.points.tolist() for c in self.paths], **self.extra}


@dataclass(frozen=True)
class ContactGrowthOptions(GrowthCriteriaOptions):
    """The run options of a contact-growth run (see :func:`grow_contact`; the other run options are ignored)."""

    analysis = "contact-growth"
    ignores = RUN_OPTIONS

    criterion: str = option("msed", doc="the criterion that picks the direction")
    insertions: int | None = option(None, kind="int", ge=0, doc="largest number of insertions")
    r_c: float | None = option(None, kind="float", gt=0.0, doc="sampling radius of the field criteria")
    steps: int | None = option(None, kind="int", ge=1, doc="increments of the schedule")
    max_iter: int = option(30, ge=1)
    rtol: float = option(1e-8, gt=0.0)
    backend: str = option("auto", doc="linear solver back-end")
    event_tol: float = option(0.05, gt=0.0, doc="allowed overshoot of damage onset")
    event_fraction: float | None = option(0.25, kind="float", gt=0.0, optional=True, doc="stick-slip events")
    backoff: bool = option(True, doc="look for equilibrium at lower t after an insertion")
    max_insertions_per_load: int = option(20, ge=1)
    plots: bool = option(True, doc="write the PNG plots")
    sif_method: str = option("fit", choices=("fit", "none"), doc="K from the Williams fit, or field criteria")
    radii: tuple | None = option(None, kind="floats", ge=0.0, doc="fixed annulus (r_in, r_out) of the fit")
    tip_reading: str | None = option(None, kind="str", choices=TIP_READINGS, optional=True,
                                     doc="how the criteria read the tip: energy (fields at r_c), williams (K of "
                                     "the fit) or zone (K of the cohesive tractions)")
    strain_limit: float = option(0.05, gt=0.0, doc="finite strain: largest |Grad u| in the Williams fit's ring")
    fields: bool = option(True, doc="write the VTU series of every body (fields/step_NNNN.vtu, fields.vtu.series)")
    kink_control: str = option("criterion", choices=KINK_CONTROLS, doc="how much of the criterion's kink is "
                               "laid: criterion (all of it) or secant (the root of the secant on local "
                               "symmetry through the tip's last two onsets)")
    fields_every: int = option(1, ge=1, doc="VTU of every n-th converged step (the start, the insertions and the "
                               "last state always)")

    def check(self) -> None:
        """``radii`` is a pair with ``r_out > 0``; ``tip_reading="williams"`` needs ``sif_method="fit"``."""
        if self.radii is not None and (len(self.radii) != 2 or not self.radii[1] > 0.0):
            raise ParameterError("radii", self.radii, "(r_in, r_out) with r_out > 0")
        if self.tip_reading == "williams" and self.sif_method != "fit":
            raise ParameterError("tip_reading", self.tip_reading, "'energy' with sif_method='none' (the "
                                 "Williams reading is the fit: sif_method='fit')")

    @property
    def reading(self) -> str:
        """The tip reading in force: ``tip_reading``, else ``"williams"`` with the fit, ``"energy"`` without."""
        if self.tip_reading is not None:
            return self.tip_reading
        return "williams" if self.sif_method == "fit" else "energy"
