"""The ``static`` analysis: one continuum solve of a problem (``crackkit run PROBLEM``).

A problem whose ``analysis`` is ``"static"`` is solved once by
:class:`~crackkit.continuum.ContinuumModel` with its material selection
(``material``, ``large_deformation``, ``formulation``) and boundary conditions,
Newton with load stepping and cut-back taking the load factor from 0 to 1.

The mesh is the problem's ``continuum_mesh() -> (skfem mesh with named
boundaries, {point name: vertex})`` if it has one, else the gmsh mesh of its
domain and cracks (:func:`crackkit.mesh.build_mesh` with its
``mesh_controls()``); the problem is a :class:`crackkit.protocols.StaticProblem`.
Optional problem hooks (defaults in :class:`~crackkit.problems.base.Problem`): ``static_summary(result) -> dict``
adds problem-specific results (the cantilever's tip deflection and beam
theory); the parameters ``element`` (``"P2"``/``"P1"``) and ``load_steps``.

Files written into ``out``: ``summary.json`` and ``field.vtu`` (vertex
displacement, the pressure of the mixed formulation, element-mean Cauchy
stress; not with ``fields=False``).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..protocols import StaticProblem, require
from .base import Analysis, RunResult
from ..fem.conditions import apply_boundary_conditions
from ..io.run_writer import RunWriter
from ..validate import boolean, integer
from ..mesh import build_mesh
from ..continuum.model import ContinuumModel
from ..continuum.newton import solve

__all__ = ["StaticResult", "StaticAnalysis", "static_analysis", "solve_static"]

#: Run options of ``crackkit run`` that a static solve has no use for.
_GROWTH_OPTIONS = ("criterion", "criteria", "criterion_parameters", "da", "da_relative", "adaptive",
                   "corrector", "max_length", "sif_method", "sif_radius")


@dataclass
class StaticResult(RunResult):
    """Outcome of a static analysis: the solved model and the summary."""

    analysis = "static"

    model: Any
    result: Any
    info: dict = field(default_factory=dict)

    def summary(self) -> dict:
        """JSON-able summary (also written to ``summary.json``)."""
        base = super().summary()
        return {"problem": self.problem, "analysis": self.analysis, "parameters": dict(self.parameters),
                **self.info, "crackkit_version": base["crackkit_version"]}


def _mesh_of(problem):
    given = problem.continuum_mesh()
    if given is not None:
        return given

    cm = build_mesh(problem.domain(), problem.cracks(), **problem.mesh_controls())
    return cm.mesh, cm.points


def solve_static(problem, *, steps: int | None = None):
    """Build and solve the continuum model of ``problem``.

    Parameters
    ----------
    problem : Problem
    steps : int, optional
        Initial load increments; default the problem's ``load_steps`` if set,
        else 1 (small strain) or 5 (large deformation).

    Returns
    -------
    (ContinuumModel, ContinuumResult, mesh, points)
    """
    params = problem.params
    mesh, points = _mesh_of(problem)
    large = boolean("large_deformation", params.get("large_deformation", False))
    model = ContinuumModel(mesh, problem.material(), element=params.get("element", "P2"),
                           formulation=params.get("formulation", "auto"), large_deformation=large)
    apply_boundary_conditions(model, mesh, points, problem.boundary_conditions())
    if params.get("load_steps") is not None:
        steps = params["load_steps"]
    if steps is None:
        steps = 5 if model.large_deformation else 1
    res = solve(model, steps=integer("steps", steps, ge=1))
    return model, res, mesh, points


def cell_stress(model, x: np.ndarray) -> np.ndarray:
    """Element-mean in-plane Cauchy stress ``(3, nel)``: ``sxx, syy, sxy``.

    The stress of the formulation solved (with the pressure of the mixed
    formulation); at finite strain ``sigma = P F^T / J``.
    """
    X, S, _, _ = model._stress_tangent(x, tangent=False)  # the model's own stress definition
    if model.finite:
        J = X[0, 0] * X[1, 1] - X[0, 1] * X[1, 0]
        S = np.einsum("iJeq,kJeq->ikeq", S, X) / J
    w = model.dx / model.dx.sum(axis=1, keepdims=True)
    s = np.einsum("ijeq,eq->ije", S, w)
    return np.array([s[0, 0], s[1, 1], 0.5 * (s[0, 1] + s[1, 0])])


def write_field(writer: RunWriter, model, res, mesh) -> None:
    """``field.vtu``: the vertex displacement (+ pressure) and the element-mean Cauchy stress."""
    nodes = model.basis.nodal_dofs[0]
    u = res.u
    disp = np.c_[u[2 * nodes], u[2 * nodes + 1], np.zeros(nodes.size)]
    point_data = {"displacement": disp}
    if model.mixed:
        point_data["pressure"] = np.asarray(res.p)[model.basis_p.nodal_dofs[0]]
    s = cell_stress(model, res.x)
    cell_data = {"stress_xx": [s[0]], "stress_yy": [s[1]], "stress_xy": [s[2]]}
    writer.field_file("field.vtu", mesh.p.T, [("triangle", mesh.t.T)], point_data=point_data, cell_data=cell_data)


def static_analysis(problem, *, out=None, progress=None, fields: bool = True, steps: int | None = None,
                    solver: str | None = None, **options) -> StaticResult:
    """One continuum solve of ``problem``; writes ``summary.json`` (+ ``field.vtu``) into ``out``.

    Parameters
    ----------
    problem : Problem
    out : str or Path, optional
        Output folder.
    progress : callable, optional
        ``progress(step, total, message)``.
    fields : bool
        Write ``field.vtu``.
    steps : int, optional
        ``crackkit run --steps``: initial load increments (the problem's
        ``load_steps`` wins when set).
    solver : str, optional
        Accepted for the command line's sake; the Newton solves use
        :func:`crackkit.solvers.linear.factorize` with ``backend="auto"``.
    **options
        Growth options (``criterion``, ``da``, ...) have no meaning here; set
        ones are listed in the summary as ``ignored_options``.
    """
    t0 = time.perf_counter()
    require(problem, StaticProblem, "static")
    fields = boolean("fields", fields)
    if steps is not None:
        steps = integer("steps", steps, ge=1)
    writer = RunWriter.open(out, fields=fields)      # the folder exists from the start: a stop leaves summary.json
    if progress:
        progress(0, 1, "solving")
    model, res, mesh, points = solve_static(problem, steps=steps)
    ignored = sorted(k for k, v in options.items() if k in _GROWTH_OPTIONS and v not in (None, {}, (), [], False))
    ignored += sorted(k for k in options if k not in _GROWTH_OPTIONS)
    if solver not in (None, "auto"):
        ignored.append("solver")
    info: dict[str, Any] = {
        "formulation": res.formulation,
        "large_deformation": res.large_deformation,
        "material": problem.params.get("material"),
        "solved_material": model.material.name,
        "element": model.element,
        "dofs": res.dofs,
        "displacement_dofs": model.n_u,
        "pressure_dofs": model.n_p,
        "steps": len(res.load_factors) - 1,
        "stop_reason": "equilibrium at load factor 1",
        "load_factors": list(res.load_factors),
        "newton_iterations": list(res.iterations),
        "cutbacks": res.cutbacks,
        "strain_energy": res.strain_energy,
        "notes": list(res.notes),
    }
    info.update(problem.static_summary(res))
    if ignored:
        info["ignored_options"] = ignored
    files = []
    if writer.fields:
        write_field(writer, model, res, mesh)
        files.append("field.vtu")
    if out is not None:
        files.append("summary.json")
    info["files"] = files
    info["wall_time"] = time.perf_counter() - t0
    sr = StaticResult(model=model, result=res, info=info, problem=problem.name, parameters=dict(problem.params),
                      stop_reason=info["stop_reason"], wall_time=info["wall_time"],
                      out=None if out is None else str(out))
    writer.finish(sr.summary())
    if progress:
        progress(1, 1, "done")
    return sr


class StaticAnalysis(Analysis):
    """``analysis = "static"``: one (nonlinear) continuum solve."""

    name = "static"
    problem_type = StaticProblem
    run = staticmethod(static_analysis)
