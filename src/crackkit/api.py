"""crackkit's public API: what a user or a plug-in author imports (listed in ``docs/api.md``).

>>> from crackkit.api import run
>>> result = run("sent", criterion="mts", steps=3, parameters={"a": 0.3}, out=None)  # doctest: +SKIP
>>> result.paths[0].points  # doctest: +SKIP

Everything here keeps its name across releases; the modules behind it may move
(``docs/architecture.md``). Running: :func:`run`, :func:`compare`, :func:`sweep`,
:func:`build_problem`, :func:`make_problem`. Writing a plug-in: :data:`hookimpl`,
:class:`Problem`, :class:`Param`, the boundary conditions :class:`Traction`,
:class:`Displacement`, :class:`PointForce`, the geometry :class:`Domain`,
:class:`Line`, :class:`Arc`, :class:`Hole`, :class:`CrackPath`, the tip
:class:`TipState`, and the bases :class:`Criterion`, :class:`CohesiveLaw`,
:class:`UncoupledLaw`, :class:`FiniteStrainMaterial`, :class:`InvariantJMaterial`
(and the :class:`Material` protocol), the problem protocols :class:`LefmProblem`,
:class:`CohesiveProblem`, :class:`StaticProblem`, :class:`ContactProblem`,
:class:`ContactGrowthProblem` and :class:`ProblemError`. :func:`components` gives the registries.
"""
from __future__ import annotations

from .app.api import build_problem, compare, default_out, make_problem, run
from .app.sweep import grid, sweep
from .cohesive.base import CohesiveLaw, UncoupledLaw
from .fem.bc import Displacement, PointForce, Traction
from .fracture.criteria.base import Criterion, critical_load_factor, is_critical
from .fracture.tip import TipState
from .geometry import Arc, CrackPath, Domain, Hole, Line
from .materials.base import FiniteStrainMaterial, InvariantJMaterial, Material
from .plugin.hookspecs import hookimpl
from .errors import ProblemError
from .plugin.manager import components
from .problems.base import Param, Problem
from .protocols import CohesiveProblem, ContactGrowthProblem, ContactProblem, LefmProblem, StaticProblem
from .validate import number

__all__ = [
    "run", "compare", "sweep", "grid", "build_problem", "make_problem", "default_out",
    "hookimpl", "components",
    "Problem", "Param", "Traction", "Displacement", "PointForce",
    "LefmProblem", "CohesiveProblem", "StaticProblem", "ContactProblem", "ContactGrowthProblem", "ProblemError",
    "Domain", "Line", "Arc", "Hole", "CrackPath",
    "TipState", "Criterion", "critical_load_factor", "is_critical",
    "CohesiveLaw", "UncoupledLaw", "Material", "FiniteStrainMaterial", "InvariantJMaterial",
    "number",
]
