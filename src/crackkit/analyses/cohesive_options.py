"""The options and the result of the cohesive analysis (:mod:`crackkit.analyses.cohesive_growth`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .base import RUN_OPTIONS, GrowthCriteriaOptions, RunResult, option
from ..cohesive.model import CohesiveModel
from ..fracture.kink_control import KINK_CONTROLS

__all__ = ["CohesiveOptions", "CohesiveResult"]


@dataclass(frozen=True)
class CohesiveOptions(GrowthCriteriaOptions):
    """Settings of a cohesive run (the run options it understands; see :func:`run_cohesive`)."""

    analysis = "cohesive"
    ignores = RUN_OPTIONS

    criterion: str = option("msed", doc="the criterion that picks the direction")
    source: str = option("k", choices=("k", "fields"), doc="what the criteria read")
    steps: int | None = option(None, kind="int", ge=0, doc="insertions (growing paths) or load increments")
    increments: int | None = option(None, kind="int", ge=1, doc="load increments")
    solver: str = option("auto", doc="linear solver back-end")
    fields: bool = option(True, doc="write the VTU fields")
    plots: bool = option(True, doc="write the PNG plots")
    field_every: int | None = option(None, kind="int", ge=1, doc="a VTU file every this many steps")
    line_search: str = option("none", choices=("energy", "residual", "none"))
    max_iter: int = option(25, ge=1)
    rtol: float = option(1e-6, gt=0.0)
    etol: float = option(1e-12, gt=0.0)
    event_tol: float = option(0.05, gt=0.0, doc="allowed overshoot of damage onset")
    max_insertions_per_load: int = option(40, ge=1)
    r_c: float | None = option(None, kind="float", gt=0.0, doc="sampling radius of the field criteria")
    sif_radius: float | None = option(None, kind="float", gt=0.0)
    sif_method: str = option("interaction", choices=("interaction", "fit", "zone"))
    min_increment: float = option(1.0 / 32.0, gt=0.0)
    jumps: tuple = option((1.0, 2.0), kind="floats", gt=0.0)
    cycle_iterations: int = option(4, ge=1)
    stabilization: float | None = option(None, kind="float", ge=0.0)
    stabilization_span: float = option(1.0, gt=0.0)
    predictor: str = option("secant", choices=("none", "secant"))
    backoff: bool = option(True)
    kink_control: str = option("criterion", choices=KINK_CONTROLS, doc="how much of the criterion's kink is "
                               "laid: criterion (all of it) or secant (the root of the secant on local "
                               "symmetry through the tip's last two onsets)")


@dataclass
class CohesiveResult(RunResult):
    """What a cohesive run produced (also written to files when ``out`` was given)."""

    analysis = "cohesive"

    options: CohesiveOptions
    dofs: int = 0
    model: CohesiveModel | None = None
    u: np.ndarray | None = None
    insertions: int = 0
    increments: int = 0
    cutbacks: int = 0
    law: str = ""
    reference: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)
    reference_curve: Callable | None = None
    kinks: list = field(default_factory=list)
    #: whether a path grows by insertion (otherwise no criterion is involved)
    grows: bool = False

    def summary(self) -> dict:
        """``summary.json`` of a cohesive run: peak and final force, energies, insertions, kinks."""
        base = super().summary()
        F = self.column("force") if self.history else np.zeros(0)
        d = self.column("displacement") if self.history else np.zeros(0)
        err = self.column("energy_error") if self.history else np.zeros(0)
        k = int(np.nanargmax(F)) if F.size and np.isfinite(F).any() else None
        last = self.history[-1] if self.history else {}
        return {
            "problem": self.problem, "analysis": "cohesive", "parameters": self.parameters,
            "law": self.law, "criterion": self.options.criterion if self.grows else None,
            "criteria": list(self.options.criteria) if self.grows else [],
            "steps": len(self.history) - 1 if self.history else 0, "increments": self.increments,
            "insertions": self.insertions, "cutbacks": self.cutbacks, "stop_reason": self.stop_reason,
            "wall_time": self.wall_time, "dofs": self.dofs, "crackkit_version": base["crackkit_version"],
            "peak_force": None if k is None else float(F[k]),
            "peak_displacement": None if k is None else float(d[k]),
            "final_force": last.get("force"), "final_displacement": last.get("displacement"),
            "final_crack_length": last.get("crack_length"), "final_cz_length": last.get("cz_length"),
            "max_energy_error": float(np.nanmax(np.abs(err[1:]))) if err.size > 1 else 0.0,
            "U_G": last.get("U_G"), "W_ext": last.get("W_ext"),
            "da": self.options.da if self.grows else None, "reference": self.reference, "notes": self.notes, "kinks": self.kinks,
            "final_length": [c.length for c in self.paths],
        }
