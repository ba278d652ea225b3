"""Quasi-static LEFM crack growth with remeshing, problem-agnostic.

Each step: mesh the body with the present cracks, solve, compute K_I, K_II
and J at every tip, build the tip states, ask the driving criterion for the
kink angle and the critical load factor (and every other requested
criterion for the record), extend the critical tips by ``da`` and go on.

LEFM growth is rate-independent and the fields are linear in the load, so
each step reports the load factor at which the tip is critical; multiplied
by the problem's nominal load it gives the force-displacement record of a
brittle specimen.

Increment control: ``da`` is a length, or a fraction of the specimen size
(``da_relative``); by default a tenth of the shortest initial crack, at most
2% of the specimen size; ``adaptive`` shortens the step where the path turns
(``da_k = da * clip(theta_ref / |theta|, min_fraction, 1)``); ``corrector``
applies Heun's predictor-corrector: a trial segment along the predicted
direction ``phi_p`` is added, the kink ``theta_1`` at its end is computed,
and the segment is laid along ``phi_p + theta_1 / 2`` (the chord of a smooth
path), which makes the path converge at second order as ``da`` shrinks.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..fracture.criteria.base import critical_load_factor
from ..errors import GeometryError, ParameterError
from ..fem.fields import FESampler, nodal_stress
from ..geometry import CrackPath
from ..fracture.lefm import LinearSolution, solve_problem
from ..io.runfiles import stop_reason
from ..fracture.tip import TipState
from ..validate import boolean, integer, number


@dataclass(frozen=True)
class GrowthOptions:
    """Settings of a growth run (validated by :meth:`checked`)."""

    criterion: str = "mts"
    criteria: tuple = ()
    criterion_parameters: dict = field(default_factory=dict)
    da: float | None = None
    da_relative: bool = False
    adaptive: bool = False
    corrector: bool = False
    steps: int = 10
    max_length: float | None = None
    solver: str = "auto"
    sif_method: str = "interaction"
    sif_radius: float | None = None
    fields: bool = True
    theta_ref_deg: float = 10.0
    min_fraction: float = 0.25
    growth_tolerance: float = 0.02
    elements_per_step: float = 6.0

    def checked(self) -> "GrowthOptions":
        from ..registry import installed_components as components

        comps = components()
        comps.criteria.get(self.criterion)
        crit = tuple(dict.fromkeys((self.criterion, *self.criteria)))
        for c in crit:
            comps.criteria.get(c)
        da = None if self.da is None else number("da", self.da, gt=0.0)
        if self.da_relative and da is not None and not da < 1:
            raise ParameterError("da", da, "a fraction of the specimen size < 1 with da_relative")
        return replace(
            self, criteria=crit, da=da, da_relative=boolean("da_relative", self.da_relative),
            adaptive=boolean("adaptive", self.adaptive), corrector=boolean("corrector", self.corrector),
            steps=integer("steps", self.steps, ge=0),
            max_length=None if self.max_length is None else number("max_length", self.max_length, gt=0.0),
            sif_method=self.sif_method if self.sif_method in ("interaction", "dcm")
            else _bad("sif_method", self.sif_method, "interaction or dcm"),
            fields=boolean("fields", self.fields))


def _bad(key, value, allowed):
    raise ParameterError(key, value, allowed)


@dataclass
class GrowthResult:
    """What a growth run produced (also written to files when ``out`` was given)."""

    problem: str
    parameters: dict
    options: GrowthOptions
    history: list = field(default_factory=list)
    paths: list = field(default_factory=list)
    stop_reason: str = ""
    wall_time: float = 0.0
    dofs: int = 0
    out: str | None = None
    last_solution: LinearSolution | None = None
    #: the crack increment actually used (a length: the default, or ``da`` times the size if relative)
    da: float | None = None

    @property
    def states(self) -> int:
        """Solved configurations: the initial one and one after each growth step."""
        return max((r["step"] for r in self.history), default=-1) + 1

    def summary(self) -> dict:
        """``summary.json``: ``steps`` counts growth steps (extensions), ``states`` the solved configurations."""
        from .._version import __version__

        return {"problem": self.problem, "parameters": self.parameters, "criterion": self.options.criterion,
                "criteria": list(self.options.criteria), "steps": max(self.states - 1, 0), "states": self.states,
                "stop_reason": self.stop_reason, "wall_time": self.wall_time,
                "dofs": self.dofs, "crackkit_version": __version__,
                "da": self.da if self.da is not None else self.options.da,
                "corrector": self.options.corrector, "adaptive": self.options.adaptive,
                "final_length": [c.length for c in self.paths]}


def tip_states(sol: LinearSolution, with_fields: bool = True) -> list[TipState]:
    """Tip states of every tip of a solved configuration."""
    stress = nodal_stress(sol.basis, sol.u, sol.material, getattr(sol, "pressure", None)) if with_fields else None
    out = []
    for tip, k in zip(sol.cmesh.tips, sol.sifs):
        sampler = FESampler(sol.cmesh.mesh, stress, tip.position, tip.direction) if with_fields else None
        out.append(TipState(float(k.K_I), float(k.K_II), sol.material, float(k.J),
                            (float(tip.position[0]), float(tip.position[1])), float(tip.direction), sampler))
    return out


class _Stop(Exception):
    def __init__(self, reason: str):
        self.reason = reason


def grow(problem, options: GrowthOptions, *, writer=None, progress: Callable | None = None) -> GrowthResult:
    """Run crack growth for ``problem``.

    Parameters
    ----------
    problem : Problem
    options : GrowthOptions
    writer : optional
        Receives each step as it happens (see :class:`crackkit.io.writer.RunWriter`).
    progress : callable, optional
        ``progress(step, total, message)``.
    """
    from ..registry import installed_components as components

    opts = options.checked()
    comps = components()
    params = dict(opts.criterion_parameters)
    crits = {}
    for name in opts.criteria:
        cls = comps.criteria.get(name)
        from ..registry import parameter_names

        accepted = parameter_names(cls)
        kw = {k: v for k, v in params.items() if accepted is None or k in accepted}
        crits[name] = comps.criteria.create(name, **kw)
    Gc = float(params.get("Gc", 1.0))
    size = problem.size
    cracks0 = list(problem.cracks())
    if opts.da is None:  # default: a tenth of the shortest initial crack, at most 2% of the specimen size
        da0 = min(0.02 * size, 0.1 * min((c.length for c in cracks0), default=size))
    else:
        da0 = opts.da * size if opts.da_relative else opts.da
    base_controls = problem.mesh_controls()
    h_tip = min(base_controls.get("h_tip", da0), da0 / opts.elements_per_step)
    overrides = {"h_tip": h_tip}
    driver = crits[opts.criterion]
    result = GrowthResult(problem.name, dict(problem.params), opts, da=float(da0))
    cracks = cracks0
    if not cracks:
        raise ParameterError("problem", problem.name, "a problem with at least one crack")
    domain = problem.domain()
    t_start = time.perf_counter()

    def solve(cr):
        return solve_problem(problem, cr, backend=opts.solver, sif_method=opts.sif_method,
                             sif_radius=opts.sif_radius, mesh_overrides=overrides)

    def kink(tip: TipState) -> float:
        return float(driver.kink_angle(tip))

    step = 0
    try:
        while True:
            try:
                sol = solve(cracks)
            except GeometryError as exc:
                raise _Stop(f"the body separates or the geometry failed: {exc}")
            result.dofs = sol.dofs
            result.last_solution = sol
            tips = tip_states(sol)
            lam = np.array([critical_load_factor(driver, t, Gc) for t in tips])
            thetas = {n: [float(c.kink_angle(t)) for t in tips] for n, c in crits.items()}
            rows = []
            for i, (info, t) in enumerate(zip(sol.cmesh.tips, tips)):
                row = {"step": step, "tip": i, "crack": info.crack,
                       "crack_length": cracks[info.crack].length, "tip_x": t.position[0], "tip_y": t.position[1],
                       "K_I": t.K_I, "K_II": t.K_II, "J": t.J, "load_factor": float(lam[i]),
                       "criterion": opts.criterion, "theta_deg": math.degrees(thetas[opts.criterion][i])}
                for n in crits:
                    row[f"theta_{n}_deg"] = math.degrees(thetas[n][i])
                k = sol.sifs[i]
                row.update({"sif_valid": bool(getattr(k, "valid", True)), "sif_reason": getattr(k, "reason", "")})
                row.update({"dofs": sol.dofs, **{f"t_{k}": v for k, v in sol.timings.items()}})
                rows.append(row)
            if hasattr(problem, "load_measure"):
                F, d = problem.load_measure(sol)
                lmin = float(np.min(lam)) if np.isfinite(np.min(lam)) else float("nan")
                for row in rows:
                    row["force"], row["displacement"] = lmin * F, lmin * d
            result.history.extend(rows)
            result.paths = list(cracks)
            if writer is not None:
                writer.step(step, rows, sol, cracks)
            if progress is not None:
                progress(step, opts.steps, f"a={cracks[0].length:.4g} K_I={tips[0].K_I:.4g} "
                         f"theta={rows[0]['theta_deg']:.2f} deg")
            # --- stop checks ---------------------------------------------------
            if step >= opts.steps:
                raise _Stop(f"maximum number of steps reached ({opts.steps})")
            if opts.max_length is not None and max(c.length for c in cracks) >= opts.max_length:
                raise _Stop(f"maximum crack length reached ({opts.max_length:g})")
            if not np.isfinite(lam).any():
                raise _Stop("no growth: the criterion reports no critical tip (closed crack or zero load)")
            lmin = float(np.min(lam))
            growing = [i for i in range(len(tips)) if lam[i] <= lmin * (1 + opts.growth_tolerance)]
            # --- extend --------------------------------------------------------
            new = list(cracks)
            for i in growing:
                info, t = sol.cmesh.tips[i], tips[i]
                th = thetas[opts.criterion][i]
                da = da0
                if opts.adaptive and abs(th) > 0:
                    da = da0 * float(np.clip(math.radians(opts.theta_ref_deg) / abs(th), opts.min_fraction, 1.0))
                phi = t.direction + th
                new[info.crack] = new[info.crack].extend(info.end, da, phi)
            if opts.corrector:
                try:
                    trial = solve(new)
                except GeometryError:
                    trial = None
                if trial is not None:
                    ttips = tip_states(trial, with_fields=False)
                    corrected = list(cracks)
                    for i in growing:
                        info = sol.cmesh.tips[i]
                        # the same tip in the trial mesh: same crack and end
                        j = next(k for k, ti in enumerate(trial.cmesh.tips)
                                 if ti.crack == info.crack and ti.end == info.end)
                        th1 = kink(ttips[j])
                        pts = new[info.crack].points
                        seg = pts[-1] - pts[-2] if info.end == -1 else pts[0] - pts[1]
                        phi_p = math.atan2(seg[1], seg[0])
                        da = float(np.linalg.norm(seg))
                        corrected[info.crack] = corrected[info.crack].extend(info.end, da, phi_p + 0.5 * th1)
                    new = corrected
            for ci, c in enumerate(new):
                for end in c.tip_ends:
                    pos, _ = c.tip(end)
                    if not domain.contains(pos[None])[0]:
                        name, _ = domain.nearest_boundary(pos)
                        raise _Stop(f"the tip reached the boundary {name!r}")
                    name, d = domain.nearest_boundary(pos)
                    if d < 1.5 * h_tip:
                        raise _Stop(f"the tip reached the boundary {name!r}")
                    for cj, other in enumerate(new):
                        pts = other.points
                        if cj == ci:
                            pts = pts[:-2] if end == -1 else pts[2:]
                        if len(pts) and np.min(np.linalg.norm(pts - pos, axis=1)) < 1.5 * h_tip:
                            raise _Stop("the crack met another crack")
            cracks = new
            step += 1
    except _Stop as stop:
        result.stop_reason = stop.reason
    except BaseException as exc:  # an error or Ctrl-C: keep the steps done, say why and where in summary.json
        result.stop_reason = stop_reason(exc, f"step {step}")
        result.wall_time = time.perf_counter() - t_start
        if writer is not None:
            writer.finish(result)
        raise
    result.paths = list(cracks) if not result.paths else result.paths
    result.wall_time = time.perf_counter() - t_start
    if writer is not None:
        writer.finish(result)
    return result


def run_lefm_growth(problem, *, criterion: str | None = None, criteria=(), criterion_parameters: dict | None = None,
                    da: float | None = None, da_relative: bool = False, adaptive: bool = False,
                    corrector: bool = False, steps: int | None = None, max_length: float | None = None,
                    solver: str = "auto", sif_method: str = "interaction", sif_radius: float | None = None,
                    out=None, overwrite: bool = False, fields: bool = True, plots: bool = True,
                    progress: Callable | None = None) -> GrowthResult:
    """The ``lefm-growth`` analysis: :func:`grow` with its options checked and its files written to ``out``.

    ``criterion`` defaults to ``mts`` and ``steps`` to 10 growth steps. ``out``
    is checked before any work (:func:`crackkit.io.runfiles.check_out`); a run that
    stops part-way writes ``summary.json`` saying where and why
    (:func:`crackkit.io.runfiles.summary_on_stop`). See :func:`crackkit.api.run`.
    """
    from ..io.writer import RunWriter
    from ..io.runfiles import check_out, summary_on_stop

    opts = GrowthOptions(criterion=criterion or "mts", criteria=tuple(criteria or ()),
                         criterion_parameters=dict(criterion_parameters or {}),
                         da=da, da_relative=da_relative, adaptive=adaptive, corrector=corrector,
                         steps=10 if steps is None else steps,
                         max_length=max_length, solver=solver, sif_method=sif_method, sif_radius=sif_radius,
                         fields=fields).checked()
    if out is not None:
        check_out(out, overwrite=boolean("overwrite", overwrite))
    with summary_on_stop(out, problem):
        writer = RunWriter(out, fields=fields, plots=plots) if out is not None else None
        res = grow(problem, opts, writer=writer, progress=progress)
    res.out = None if out is None else str(out)
    return res
