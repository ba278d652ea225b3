"""The cohesive analysis behind ``crackkit run`` for problems with ``analysis = "cohesive"``.

Displacement control: the load parameter ``lam`` goes from 0 to 1 and
scales the problem's prescribed displacements (and dead loads). Every
increment is solved by :class:`crackkit.nonlinear.NewtonSolver`
(line search, cut-back and growth of the increment); the cohesive history
is committed only when an increment has converged.

Paths that grow (a :class:`~crackkit.cohesive.model.CohesiveCrack` with
``grow_ends``) are extended by cohesive insertion: when the leading cohesive
point at a growing end reaches damage onset (:mod:`crackkit.cohesive.insertion`),
the increment that overshot the onset by more than ``event_tol`` is cut back
(event location), the driving criterion reads the fields around the
cohesive tip and picks the direction, a cohesive segment of length ``da`` is
added, the mesh is rebuilt around the path, the displacement (side-aware)
and the cohesive history (by arc length, never decreasing) are carried over
(:mod:`crackkit.cohesive.transfer`), equilibrium is restored at the same
load, and loading goes on. Insertions repeat at a fixed load while a new
leading point is critical (unstable growth).

Energy bookkeeping at every converged step: ``W_ext`` (trapezoidal rule over
the steps of reaction times prescribed-displacement increment, plus dead
loads), ``U_S``, ``U_G`` (cohesive dissipation), ``U_coh`` (recoverable
cohesive energy), ``U_visc`` (viscous regularisation), and ``remesh`` (the
change of the stored-plus-dissipated energy when the model is rebuilt at a
fixed load); ``energy_error = (W_ext + remesh - U_S - U_G - U_coh - U_visc) / W_ext``.

The options and the result are in :mod:`~crackkit.analyses.cohesive_options`, what a run records (crack
measures, fields, plots) in :mod:`~crackkit.analyses.cohesive_record`; both are importable from here.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..protocols import CohesiveProblem, require
from .base import Analysis, Stop, recording
from .cohesive_options import CohesiveOptions, CohesiveResult
from .cohesive_record import cohesive_fields, crack_measures, finish_run, plot_cohesive, write_fields  # noqa: F401
from ..errors import GeometryError, ParameterError
from ..nonlinear import NewtonOptions, NewtonSolver, NonlinearSolverError
from ..io.run_writer import RunWriter
from ..mesh import build_mesh
from ..validate import number
from ..cohesive.insertion import cohesive_tip_state, model_criticality
from ..fracture.criteria import kink, make_criteria
from ..fracture.increment import crack_increment
from ..fracture.kink_control import make_kink_control
from ..cohesive.model import CohesiveCrack, CohesiveModel
from ..cohesive.transfer import interpolate_displacement, transfer_history

__all__ = ["CohesiveOptions", "CohesiveResult", "run_cohesive", "crack_measures"]

def _build_model(problem: Any, ccracks: list, law: Any, controls: dict) -> CohesiveModel:
    cmesh = build_mesh(problem.domain(), [c.path for c in ccracks], **controls)
    return CohesiveModel(cmesh, problem.material(), law, ccracks, problem.boundary_conditions(),
                         thickness=float(problem.thickness),
                         viscosity=float(problem.params.get("viscosity", 0.0) or 0.0))


def _check_kinematics(params: dict) -> None:
    """The cohesive analysis runs a small-strain, displacement-based (P2) bulk: refuse what it cannot honour."""
    if params.get("large_deformation"):
        raise ParameterError("large_deformation", params["large_deformation"],
                             "false: the cohesive analysis runs a small-strain bulk (finite strain with cohesive "
                             "interfaces is not built yet)")
    if params.get("formulation") == "mixed":
        raise ParameterError("formulation", "mixed", "auto or displacement: the cohesive analysis runs a "
                             "displacement-based P2 bulk (no mixed u-p yet)")


def _law_stiffness(law: Any) -> float:
    """Magnitude of a law's softening stiffness, ``sigma_max^2 / (2 G_c)`` (bilinear: ``sigma_max / delta_c``)."""
    return float(law.sigma_max) ** 2 / (2.0 * float(law.Gc))


def _solver(model: CohesiveModel, opts: CohesiveOptions, d0: float, memory: float = 0.0):
    no = NewtonOptions(max_iter=opts.max_iter, rtol=opts.rtol, etol=opts.etol, line_search=opts.line_search,
                       backend=opts.solver, initial_increment=d0, max_increment=d0,
                       min_increment=min(opts.min_increment * d0, d0), jumps=tuple(opts.jumps),
                       cycle_iterations=opts.cycle_iterations, jump_iterations=30, predictor=opts.predictor,
                       fallback_line_search="energy" if opts.line_search == "none" else "none")
    s = NewtonSolver(model, model.fixed, model.fixed_values, model.f_ext, no)
    s.force_memory = memory
    return s


def run_cohesive(problem: Any, *, out: str | Path | None = None, progress: Callable | None = None,
                 **options: Any) -> CohesiveResult:
    """Load a cohesive problem under displacement control, growing its cohesive paths.

    Parameters
    ----------
    problem : CohesiveProblem
        A :class:`crackkit.protocols.CohesiveProblem`: ``cohesive_cracks()``,
        ``cohesive_law()``, ``domain()``, ``boundary_conditions()``,
        ``mesh_controls()``, and the optional hooks ``thickness``,
        ``force_measure()``, ``displacement_measure(lam)``, ``reference()``
        (defaults in :class:`~crackkit.problems.base.Problem`); parameters
        ``steps`` (load increments), ``da``, ``insertions``, ``r_c``, ``viscosity``.
    out : str or Path, optional
        Folder for the files (history.csv, path.csv, summary.json, fields/, PNGs).
    progress : callable, optional
        ``progress(step, total, message)``.
    **options
        Run options (:class:`CohesiveOptions`); those of other analyses
        (:data:`~crackkit.analyses.base.RUN_OPTIONS`) are ignored, an unknown
        one fails naming the close ones. ``steps``
        is the maximum number of insertions when a path grows, else it overrides the
        number of load increments; ``criterion`` (default ``msed``) drives the
        direction, ``criteria`` are recorded too; ``criterion_parameters`` go to
        every criterion (``source`` defaults to ``"fields"``, ``r_c`` to the
        problem's or ``6 h_cohesive``).

    Returns
    -------
    CohesiveResult
    """
    require(problem, CohesiveProblem, "cohesive")
    opts = CohesiveOptions.from_options(options)
    t_start = time.perf_counter()
    params = dict(problem.params)
    _check_kinematics(params)
    ccracks: list[CohesiveCrack] = list(problem.cohesive_cracks())
    law = problem.cohesive_law()
    controls = dict(problem.mesh_controls())
    growing = any(c.grow_ends for c in ccracks)
    n_inc = opts.increments or (opts.steps if (opts.steps and not growing) else int(params.get("steps", 50)))
    max_insert = opts.steps if (growing and opts.steps is not None) else int(params.get("insertions", 10))
    h_c = float(controls.get("h_crack") or controls.get("h_tip") or controls["h"])
    da = crack_increment(opts.da, problem_da=params.get("da"), h=h_c, elements=5.0)
    r_c = opts.r_c or (opts.criterion_parameters or {}).get("r_c") or params.get("r_c") or 6.0 * h_c
    sif_radius = opts.sif_radius or params.get("sif_radius")
    if sif_radius is None:
        sif_radius = problem.default_sif_radius()
    stab = opts.stabilization if opts.stabilization is not None else params.get("stabilization", 0.0)
    opts = replace(opts, da=da, r_c=float(r_c), stabilization=number("stabilization", stab, ge=0.0))
    crits = make_criteria(opts.criteria, opts.criterion_parameters, r_c=float(r_c), source=opts.source) \
        if growing else {}
    where, comp = problem.force_measure() or (None, None)
    measure = problem.displacement_measure
    reference = dict(problem.reference())
    result = CohesiveResult(opts, problem=problem.name, parameters=params,
                            law=getattr(law, "name", type(law).__name__), reference=reference)
    writer = RunWriter.open(out, fields=opts.fields, plots=opts.plots)
    field_every = opts.field_every or max(1, n_inc // 10)
    result.reference_curve = problem.propagation_force
    result.grows = growing

    try:
        model = _build_model(problem, ccracks, law, controls)
    except GeometryError as exc:
        raise GeometryError(f"{problem.name}: the cohesive model could not be meshed: {exc}") from None
    d0 = 1.0 / n_inc
    solver = _solver(model, opts, d0)
    u = np.zeros(model.ndofs)
    state = model.initial_state()
    lam = 0.0
    book = {"W_ext": 0.0, "U_visc": 0.0, "remesh": 0.0, "U_jump": 0.0, "jumps": 0, "stabilizations": 0}
    R_prev = np.zeros(model.fixed.size)
    crit_names = list(opts.criteria)
    last_theta = {n: math.nan for n in crit_names}
    kink_rule = make_kink_control(opts.kink_control)
    last_laid = {"theta": math.nan}  # the kink laid at the last insertion
    last_K = (math.nan, math.nan)
    inserted: list[str] = []
    counters = {"step": 0, "increments": 0, "insertions": 0, "cutbacks": 0}
    result.model, result.u, result.dofs = model, u, model.ndofs

    def force_of(model: CohesiveModel, r_fixed: np.ndarray) -> float:
        if where is None:
            return float(np.linalg.norm(r_fixed))
        dofs = model.dofs(where, comp)
        pos = np.searchsorted(model.fixed, dofs)
        ok = (pos < model.fixed.size) & (model.fixed[np.minimum(pos, model.fixed.size - 1)] == dofs)
        return float(np.sum(r_fixed[pos[ok]]))

    def row(event: str, model: CohesiveModel, u: np.ndarray, lam: float, r_fixed: np.ndarray,
            iterations: int = 0) -> dict:
        e = model.energies(u)
        book["E_last"] = e["U_S"] + e["U_G"] + e["U_coh"]
        W = book["W_ext"]
        internal = e["U_S"] + e["U_G"] + e["U_coh"] + book["U_visc"] + book["U_jump"]
        err = (W + book["remesh"] - internal) / W if abs(W) > 0 else 0.0
        cm = crack_measures(model, 0)
        tip = (math.nan, math.nan)
        for i, c in enumerate(model.cracks):
            if c.grow_ends:
                pos, _ = c.path.tip(c.grow_ends[-1])
                tip = (float(pos[0]), float(pos[1]))
                break
        else:
            tip = (cm["front_x"], cm["front_y"])
        r = {"step": counters["step"], "event": event, "lam": lam, "force": force_of(model, r_fixed),
             "displacement": float(measure(lam)), "U_G": e["U_G"], "U_S": e["U_S"], "U_coh": e["U_coh"],
             "U_visc": book["U_visc"], "U_jump": book["U_jump"], "W_ext": W, "remesh_energy": book["remesh"],
             "energy_error": err, "jumps": book["jumps"], "stabilizations": book["stabilizations"],
             "crack_length": cm["crack_length"], "cz_length": cm["cz_length"],
             "broken_length": cm["broken_length"], "broken_dissipation": cm["broken_dissipation"],
             "front_x": cm["front_x"], "front_y": cm["front_y"], "tip_x": tip[0], "tip_y": tip[1],
             "theta_deg": math.degrees(last_laid["theta"]),
             **{f"theta_{n}_deg": math.degrees(last_theta.get(n, math.nan)) for n in crit_names},
             "K_I": last_K[0], "K_II": last_K[1], "inserted": ";".join(inserted) if event == "insertion" else "",
             "iterations": iterations,
             "cutbacks": counters["cutbacks"], "insertions": counters["insertions"], "dofs": model.ndofs}
        result.history.append(r)
        writer.row(r)
        counters["step"] += 1
        return r

    def growing_ends(model: CohesiveModel) -> list[tuple[int, int]]:
        return [(i, e) for i, c in enumerate(model.cracks) for e in c.grow_ends if model.interfaces[i] is not None]

    row("start", model, u, lam, R_prev)
    writer.path([c.path for c in model.cracks])
    write_fields(writer, 0, model, u)

    current = {"model": model, "solver": solver, "d": d0}

    def on_converged(step) -> None:
        m = current["model"]
        du = step.u - step.u0
        W0 = book["W_ext"]
        if m.fixed.size:
            book["W_ext"] += 0.5 * float((R_prev_holder[0] + step.reactions) @ du[m.fixed])
        book["W_ext"] += 0.5 * (step.lam0 + step.lam1) * float(m.f_ext @ du)
        book["U_visc"] += m.viscous_dissipation(step.u, step.u0, step.lam1 - step.lam0)
        if getattr(step, "jump", False):
            # energy released by the jump over a local limit point (what a dynamic analysis would dissipate)
            before = sum(m.energies(step.u0).values()) if book.get("E_last") is None else book["E_last"]
            after = sum(m.energies(step.u).values())
            book["U_jump"] += (book["W_ext"] - W0) - (after - before)
            book["jumps"] += 1
        R_prev_holder[0] = step.reactions.copy()
        counters["increments"] += 1
        r = row("increment", m, step.u, step.lam1, step.reactions, step.iterations)
        if counters["increments"] % field_every == 0:
            write_fields(writer, r["step"], m, step.u)
        if progress is not None:
            progress(min(counters["increments"], n_inc), n_inc,
                     f"lam={step.lam1:.4f} F={r['force']:.4g} a={r['crack_length']:.4g}")

    R_prev_holder = [R_prev]

    def accept(step):
        m = current["model"]
        worst = True
        for i, e in growing_ends(m):
            m_old = model_criticality(m, i, e, m.committed_state())
            m_new = model_criticality(m, i, e, step.state, step.u)
            if m_old < 1.0 and m_new > 1.0 + opts.event_tol and \
                    abs(step.lam1 - step.lam0) > current["solver"].options.min_increment * 4:
                f = float(np.clip((1.0 - m_old) / max(m_new - m_old, 1e-300), 0.1, 0.9))
                worst = f if worst is True else min(worst, f)
        return worst

    def stop(step) -> bool:
        m = current["model"]
        return any(model_criticality(m, i, e, m.committed_state(), step.u) >= 1.0 for i, e in growing_ends(m))

    def insert(model: CohesiveModel, u: np.ndarray) -> tuple[CohesiveModel, np.ndarray, Any, float]:
        """One round of insertions at the critical growing ends.

        Returns the re-equilibrated model, its displacement and converged step, and the load parameter of
        that equilibrium (lower than ``lam`` when the growth was unstable and ``backoff`` found one below).
        """
        nonlocal last_K
        state = model.committed_state()
        ends = [(i, e) for i, e in growing_ends(model) if model_criticality(model, i, e, state, u) >= 1.0]
        stress = model.stress(u)
        new_cracks = list(model.cracks)
        inserted.clear()
        domain = problem.domain()
        for i, e in ends:
            tip = cohesive_tip_state(model, u, i, e, stress=stress, sif_radius=sif_radius,
                                     sif_method=opts.sif_method)
            thetas = {n: kink(c, tip) for n, c in crits.items()}
            th = thetas[opts.criterion]
            if not math.isfinite(th):
                raise Stop(f"the criterion {opts.criterion!r} gave no direction at the tip of crack {i} "
                            f"(end {e})")
            laid = kink_rule.step((i, e), tip.direction, th)
            last_laid["theta"] = laid.laid
            last_theta.update(thetas)
            last_K = (tip.K_I, tip.K_II)
            result.kinks.append({"step": counters["step"], "lam": lam, "crack": i, "end": e,
                                 "x": tip.position[0], "y": tip.position[1],
                                 "direction_deg": math.degrees(tip.direction), "theta_deg": math.degrees(laid.laid),
                                 "kink_k": laid.k,
                                 **{f"theta_{n}_deg": math.degrees(v) for n, v in thetas.items()},
                                 "K_I": tip.K_I, "K_II": tip.K_II})
            inserted.append(f"{i}:{e}")
            grown = new_cracks[i].extended(e, da, tip.direction + laid.laid)
            pos, _ = grown.path.tip(e)
            if not domain.contains(pos[None])[0] or float(domain.distance_to_boundary(pos[None])[0]) < 0.5 * da:
                name, _ = domain.nearest_boundary(pos)
                raise Stop(f"the cohesive tip reached the boundary {name!r}")
            new_cracks[i] = grown
        try:
            new = _build_model(problem, new_cracks, law, controls)
        except GeometryError as exc:
            raise Stop(f"the grown geometry could not be meshed: {exc}")
        u_new = interpolate_displacement(model.basis, u, new.basis)
        hist = transfer_history(model, new)
        E_before = sum(model.energies(u).values())
        s = _solver(new, opts, current["d"], current["solver"].force_memory)
        st = s.solve(u_new, hist, lam, lam)
        if not st.converged:  # the other Newton (with / without line search), then more iterations
            st = s.using(line_search=s.options.fallback_line_search or "energy").solve(u_new, hist, lam, lam)
        if not st.converged:
            st = s.using(line_search="none", max_iter=s.options.jump_iterations).solve(u_new, hist, lam, lam)
        lam_eq = lam
        if not st.converged and opts.backoff:
            # unstable growth (a snap-back under displacement control): no equilibrium at this load with the
            # longer crack; look for one at a lower load, as a path-following method would
            for k in (0.25, 0.5, 1.0, 2.0):
                lower = max(lam - k * d0, 0.0)
                st = s.using(line_search="none", max_iter=s.options.jump_iterations).solve(u_new, hist, lam, lower)
                if st.converged:
                    lam_eq = lower
                    break
                if lower == 0.0:
                    break
        if not st.converged:
            raise Stop(f"equilibrium could not be restored after inserting a cohesive segment at load "
                        f"parameter {lam:.6g} (the growth is unstable at this load: past the peak under "
                        f"displacement control): {st.reason}: {st.message}")
        new.commit(st.state)
        E_after = sum(new.energies(st.u).values())
        if lam_eq != lam:
            # the work of the reactions while the load drops (at the new equilibrium's reactions) and the energy
            # released by the unstable growth (what a dynamic analysis would dissipate), booked like a jump
            w = float(st.reactions @ ((lam_eq - lam) * s.fixed_values)) + \
                0.5 * (lam + lam_eq) * float(new.f_ext @ (st.u - u_new))
            book["W_ext"] += w
            book["U_jump"] += w - (E_after - E_before)
            book["jumps"] += 1
            result.notes.append(f"unstable growth at load parameter {lam:.6g}: equilibrium after the insertion "
                                f"found at {lam_eq:.6g} (a snap-back; the energy released, "
                                f"{w - (E_after - E_before):.4g}, is booked as U_jump)")
        else:
            book["remesh"] += E_after - E_before
        current["solver"] = s
        R_prev_holder[0] = st.reactions.copy()
        counters["insertions"] += 1
        result.paths = [c.path for c in new.cracks]
        return new, st.u, st, lam_eq

    def on_error() -> None:
        result.insertions, result.increments = counters["insertions"], counters["increments"]
        result.cutbacks = counters["cutbacks"]
        result.wall_time = time.perf_counter() - t_start
        finish_run(writer, result)

    with recording(result, lambda: f"step {counters['step']}", on_error):
        base_viscosity = model.viscosity
        stabilized_until: float | None = None
        strength = 0.0
        while lam < 1.0 - 1e-12:
            target = 1.0 if stabilized_until is None else min(1.0, stabilized_until)
            try:
                run = current["solver"].run(u, model.committed_state(), target, lam_start=lam,
                                            increment=current["d"], on_converged=on_converged,
                                            accept=accept if growing else None,
                                            stop=stop if growing else None, commit=model.commit)
            except NonlinearSolverError as exc:
                part = getattr(exc, "result", None)
                if part is not None:
                    counters["cutbacks"] += part.cutbacks
                    u, lam = part.u, part.lam
                    result.u = u
                if exc.reason == "min-increment" and opts.stabilization > 0.0 and strength < 64.0 * opts.stabilization:
                    # a local limit point: stabilise the next increments with a small viscosity (counted in U_visc)
                    strength = opts.stabilization if stabilized_until is None else 4.0 * strength
                    eta = strength * _law_stiffness(law) * d0
                    model.set_viscosity(base_viscosity + eta)
                    stabilized_until = lam + opts.stabilization_span * d0
                    current["d"] = 0.25 * d0
                    book["stabilizations"] += 1
                    result.notes.append(f"local limit point at load parameter {lam:.6g}: viscous stabilisation "
                                        f"eta = {eta:.3g} for the next {opts.stabilization_span:g} increment(s) "
                                        "(its dissipation is counted in U_visc)")
                    continue
                hint = (" (a limit point: with displacement control this is a snap-back, unstable growth; "
                        "a viscous regularisation (viscosity > 0, or a larger stabilization) can follow it, "
                        "and finer cohesive elements make it smaller)") if exc.reason == "min-increment" else ""
                raise Stop(f"the Newton solver failed: {exc}{hint}")
            counters["cutbacks"] += run.cutbacks
            u, lam = run.u, run.lam
            if run.steps:
                current["d"] = max(min(d0, abs(run.steps[-1].lam1 - run.steps[-1].lam0) * 1.5),
                                   current["solver"].options.min_increment)
            result.u = u
            if stabilized_until is not None and lam >= stabilized_until - 1e-12:
                model.set_viscosity(base_viscosity)
                stabilized_until, strength = None, 0.0
            if not run.stopped:
                continue
            # insertions at this load while leading points are critical
            for _ in range(opts.max_insertions_per_load):
                if counters["insertions"] >= max_insert:
                    raise Stop(f"maximum number of insertions reached ({max_insert})")
                model, u, st, lam = insert(model, u)
                current["model"] = model
                result.model, result.u, result.dofs = model, u, model.ndofs
                r = row("insertion", model, u, lam, st.reactions, st.iterations)
                writer.path([c.path for c in model.cracks])
                write_fields(writer, r["step"], model, u)
                if progress is not None:
                    progress(counters["insertions"], max_insert,
                             f"insertion {counters['insertions']}: theta={r['theta_deg']:.2f} deg at lam={lam:.4f}")
                still = [(i, e) for i, e in growing_ends(model)
                         if model_criticality(model, i, e, model.committed_state(), u) >= 1.0]
                if not still:
                    break
            else:
                raise Stop(f"{opts.max_insertions_per_load} insertions at a fixed load: unstable growth "
                            "(raise max_insertions_per_load to follow it)")
        result.stop_reason = "final load reached"
    result.paths = [c.path for c in current["model"].cracks]
    result.insertions = counters["insertions"]
    result.increments = counters["increments"]
    result.cutbacks = counters["cutbacks"]
    result.wall_time = time.perf_counter() - t_start
    result.out = None if out is None else str(out)
    if result.history and (result.history[-1]["step"] % field_every != 0):
        write_fields(writer, result.history[-1]["step"], current["model"], result.u)
    finish_run(writer, result)
    return result


def cohesive_analysis(problem: Any, *, out: Any = None, progress: Callable | None = None, **options: Any):
    """``crackkit run`` entry point of problems with ``analysis = "cohesive"``."""
    return run_cohesive(problem, out=out, progress=progress, **options)


class CohesiveAnalysis(Analysis):
    """``analysis = "cohesive"``: cohesive zones, growth by cohesive insertion."""

    name = "cohesive"
    problem_type = CohesiveProblem
    run = staticmethod(cohesive_analysis)

    def check(self, **options: Any) -> None:
        """Validate the run options before the output folder is touched (:meth:`CohesiveOptions.from_options`)."""
        CohesiveOptions.from_options({k: v for k, v in options.items() if k != "overwrite"})
