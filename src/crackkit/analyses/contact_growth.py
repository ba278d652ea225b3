"""Cohesive crack growth by insertion in bodies in frictional contact (``analysis = "contact-growth"``).

The counterpart of :func:`crackkit.cohesive.analysis.run_cohesive` for
contact setups (a tool pushed into a cracked body: the needle in gelatine,
its verification version the wedge of
:class:`crackkit.problems.wedge_growth.WedgeGrowth`). A problem provides

``growing_cracks()``
    the initial :class:`~crackkit.cohesive.model.CohesiveCrack` objects of one
    body (path, traction-free part, ``grow_ends``); crack ``k`` is the body's
    cohesive interface ``k`` (``CohesiveSpec(crack=k)``);
``contact_setup(cracks)``
    the :class:`~crackkit.contact.solver.ContactSetup` (bodies, pairs, rigid
    surfaces, schedule in pseudo-time ``t``) built for the given crack paths;

and optionally ``growing_body`` (the body's name; default the first body with
cohesive interfaces), ``domain()`` (to stop at the boundary),
``contact_force(model)`` and ``contact_displacement(t)`` (a force measure and
its displacement: the push on the tool and its penetration),
``broken_length(body)``, ``contact_summary(result)``.

The loop
--------
1. The pseudo-time advances with the one load stepper,
   :class:`crackkit.nonlinear.LoadStepper`, over the contact increments
   (:class:`crackkit.contact.solver.ContactIncrements`: secant predictor;
   cut-back on failure down to ``dt_min``, stick-slip and first-touch event
   control as in :func:`~crackkit.contact.solver.solve`); the insertions are
   made in its ``on_converged`` callback, which restarts it from their state.
2. After each converged step the **leading cohesive point** of every growing
   end (the interface point nearest to the cohesive tip that can open) is
   checked with :func:`crackkit.cohesive.insertion.criticality`; a step that
   overshoots damage onset by more than ``event_tol`` is redone with a
   smaller increment (linear estimate of the onset), so insertion happens
   at the onset.
3. At onset the criterion reads ``K_I``, ``K_II`` at the cohesive tip
   from a least-squares fit of Williams' expansion (orders -3..7, both
   modes, :func:`crackkit.fracture.tipfit.fit_williams`) to the body's displacements
   in an annulus ``r_in <= r <= r_out`` (``sif_method="fit"``, the default;
   criteria created with ``source="k"``). :func:`~crackkit.fracture.tipstate.fit_radii`: ``r_in =
   max(2 l_load, 3 h_tip)`` (``l_load``: the loaded, not fully broken,
   cohesive length behind the tip, :func:`loaded_length`), ``r_out = 4
   r_in``, capped at 0.9 times the distance to the nearest boundary (the
   series' radius of convergence; on the wedge the slot bottom at the crack
   mouth) and 0.9 times the distance to the nearest active contact point of
   the body (:func:`contact_distance`: faces the tool loads are not
   traction-free), then ``r_in <= r_out / 2``. An interaction integral is not
   used: it is not valid when the tool loads the crack faces (the needle
   does); the fit only needs traction-free faces in the annulus.
   ``sif_method="none"`` gives the former behaviour: no K, the criteria read
   the FE stress at ``r_c`` (a :class:`~crackkit.fem.fields.FESampler`,
   ``source="fields"``). The fit's annulus, K and T are recorded with each
   kink (``fit_*``). ``tip_reading`` ("williams": K of the fit, "energy": the
   fields at ``r_c``) picks the criteria's source; a finite-strain body is read
   by ``W(F)`` and the Cauchy stress, the fit on a ring of small ``|Grad u|``
   (``docs/contact.md``, "Finite strain in contact-growth").

   The measured kinks, ``K_II / K_I``, path drift and the sensitivity to
   the annulus on :class:`~crackkit.problems.wedge_growth.WedgeGrowth` are in
   ``docs/contact.md``, section "Contact-growth: measured".
4. The path is extended by ``da`` in the chosen direction, the problem builds
   the setup on a new mesh, and the state is carried over: the body's
   displacement by side-aware interpolation
   (:func:`crackkit.cohesive.transfer.interpolate_displacement`; bodies whose
   mesh did not change are copied), the cohesive history by arc length
   (never decreasing; new segments virgin), the friction history of every
   pair: the **accumulated dissipation is kept**, and the slip anchors (and
   accumulated slip, last traction) are **moved by nearest point** (reference
   positions of the history points) when the pair's master surface is
   unchanged (a rigid tool, an unchanged body); when the master itself was
   remeshed they are **re-initialised** (the next contact sets them).
5. Equilibrium is restored at the same ``t``; without one (unstable growth:
   a snap-back under displacement control) it is looked for at lower ``t``
   (``t - k dt0``, ``k = 1/4, 1/2, 1``; ``backoff``). The change of the
   stored-plus-dissipated energy by the transfer at fixed ``t`` is booked as
   ``remesh_energy``; after a back-off the energy released is booked as
   ``U_jump`` (as in the cohesive analysis). While the new leading point is
   critical, more segments are inserted at that ``t``.

Energy bookkeeping at every converged step by the energy book of
:func:`~crackkit.contact.solver.solve`, :class:`crackkit.contact.energy.WorkBook`
(the stepper, :class:`~crackkit.analyses.contact_growth_stepper._Stepper`, runs on it):
``energy_error = (W_ext + remesh_energy - U_S - U_coh - U_G - U_f - U_jump) / W_ext``.
The measured energy error, ``remesh_energy`` and dissipation slope are in
``docs/contact.md``, section "Contact-growth: measured".

Files in ``out`` (:mod:`crackkit.analyses.contact_growth_output`): ``history.csv`` (one row per
converged step, ``event = step``, and per insertion, ``event = insertion``; ``wall_time``, the seconds
since the run started, times each insertion; with ``K_I``, ``K_II``,
``T`` of the last insertion's fit and the problem's ``contact_columns``), ``summary.json``,
``path.csv``, ``path.png``, ``energy.png``, when the problem defines a force measure
``force_penetration.png``, with a ``deflection`` column ``deflection_penetration.png``, and
(``fields=True``) the VTU series of every body, ``fields/step_NNNN.vtu`` listed in
``fields.vtu.series`` (``NNNN`` the history row), with the slave contact points
``fields/contact_NNNN.vtu``; a run that stops part-way writes its last converged state too.
"""
from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..protocols import ContactGrowthProblem, require
from .base import Analysis, Stop, recording
from ..errors import GeometryError, ParameterError, ProblemError
from ..io.run_writer import RunWriter
from ..validate import number
from ..contact.solver import ContactIncrements, ContactModel, event_jump, newton, stepping_options
from ..fracture.criteria import kink, make_criteria
from ..nonlinear import LoadStepper, NonlinearSolverError, Redo, StepResult
from ..fracture.increment import crack_increment
from ..fracture.kink_control import make_kink_control
from .contact_growth_options import ContactGrowthOptions, ContactGrowthResult
from .contact_growth_output import FieldRecorder, finish_contact_growth, stop_location, tip_columns
from .contact_growth_stepper import _Stepper
from .contact_growth_tip import (FitFailed, body_criticality, body_fields, body_tip_state, contact_distance,
                                 kinks_at_new_tips, loaded_length, read_tip)
from .contact_growth_transfer import _same_mesh, _same_surface, transfer_state  # noqa: F401 (re-exported)

__all__ = ["ContactGrowthResult", "ContactGrowthOptions", "grow_contact", "body_criticality", "body_tip_state",
           "loaded_length", "contact_distance"]


def grow_contact(problem: Any, *, out: str | Path | None = None, progress: Callable | None = None,
                 criterion: str = "msed", criteria: Sequence[str] | str = (),
                 criterion_parameters: dict | None = None, da: float | None = None, insertions: int | None = None,
                 r_c: float | None = None, steps: int | None = None, max_iter: int = 30, rtol: float = 1e-8,
                 backend: str = "auto", event_tol: float = 0.05, event_fraction: float | None = 0.25,
                 backoff: bool = True, max_insertions_per_load: int = 20, plots: bool = True,
                 sif_method: str = "fit", radii: tuple[float, float] | None = None,
                 tip_reading: str | None = None, strain_limit: float = 0.05, fields: bool = True,
                 fields_every: int = 1, kink_control: str | None = None, **ignored: Any) -> ContactGrowthResult:
    """Push a contact problem through its schedule, growing its cohesive cracks by insertion.

    Parameters
    ----------
    problem : ContactGrowthProblem
        Provides ``growing_cracks()`` and ``contact_setup(cracks)``
        (:class:`crackkit.protocols.ContactGrowthProblem`, the optional hooks
        defaulted by :class:`~crackkit.problems.base.Problem`); parameters
        ``da``, ``insertions``, ``r_c`` and ``h_cohesive`` (the cohesive element size) are used as defaults.
    out : str or Path, optional
        Folder for the run's files (see the module).
    progress : callable, optional
        ``progress(step, total, message)``.
    criterion : str
        Registered criterion that picks the direction (default ``msed``),
        created with ``source="k"`` (``sif_method="fit"``) or
        ``source="fields"`` and ``r_c`` (``sif_method="none"``).
    criteria : sequence of str or str
        More criteria evaluated and recorded (``theta_<name>_deg``).
    criterion_parameters : dict, optional
        Parameters for every criterion (each takes those it accepts).
    da : float, optional
        Length of an inserted segment (default the problem's ``da``, else 4 ``h_cohesive``).
    insertions : int, optional
        Largest number of insertions (default the problem's ``insertions`` parameter, else 10).
    r_c : float, optional
        Sampling radius of the field criteria (default the problem's, else 4 ``h_cohesive``).
    steps : int, optional
        Increments of the schedule (default the setup's).
    max_iter, rtol, backend : Newton controls (:func:`crackkit.contact.solver.newton`).
    event_tol : float
        Allowed overshoot of damage onset at the leading point before a step is cut back.
    event_fraction : float or None
        Stick-slip event control (as in :func:`~crackkit.contact.solver.solve`).
    backoff : bool
        Look for equilibrium at lower ``t`` when there is none after an insertion.
    max_insertions_per_load : int
        Insertions at one ``t`` before the run stops (unstable growth).
    plots : bool
        Write the PNG files.
    sif_method : {"fit", "none"}
        ``"fit"`` (default): ``K_I``, ``K_II`` at the cohesive tip from the
        Williams fit (:func:`crackkit.fracture.tipfit.fit_williams`) in the annulus
        :func:`~crackkit.fracture.tipstate.fit_radii`, criteria driven by K (``source="k"``). ``"none"``:
        no K, the criteria read the FE stress at ``r_c`` (``source="fields"``;
        the behaviour before the fit).
    radii : (float, float), optional
        Fixed annulus ``(r_in, r_out)`` of the fit (default :func:`~crackkit.fracture.tipstate.fit_radii`
        at every insertion).
    tip_reading : {"energy", "williams"}, optional
        How the criteria read the tip (:class:`ContactGrowthOptions`; default the problem's parameter
        ``tip_reading`` if it has one, else ``"williams"`` with ``sif_method="fit"``, ``"energy"`` with
        ``"none"``): ``"energy"``, the sampled fields at
        ``r_c`` (``source="fields"``; a finite-strain body gives the energy density ``W(F)`` of its
        material and the Cauchy stress), ``"williams"``, K of the fit (``source="k"``). With the fit
        the driving criterion is evaluated in the other reading too (``theta_energy_deg``,
        ``theta_williams_deg`` of every kink); a fit that fails stops a run it drives and is only
        recorded (``fit_failed``, no K) in a run read by ``"energy"``.
    strain_limit : float
        Finite strain: the fit's ring is moved out until ``|Grad u| <= strain_limit`` on it
        (:func:`~crackkit.analyses.contact_growth_tip.small_strain_ring`; not with fixed ``radii``).
    fields : bool
        Write the VTU series of every body (:class:`~crackkit.analyses.contact_growth_output.FieldRecorder`).
    fields_every : int
        With ``fields``: every ``fields_every``-th converged step (the start, the insertions and the
        last converged state always).
    kink_control : {"criterion", "secant"}, optional
        How much of the criterion's kink is laid (:mod:`crackkit.fracture.kink_control`; default the
        problem's parameter ``kink_control`` if it has one, else ``"criterion"``): the criterion's, or
        the root of the secant through the last two onsets of the tip (``"secant"``: for a load that
        turns the crack back between insertions, such as a tool following the tip). Every kink records
        the criterion's (``theta_<criterion>_deg``), the laid one (``theta_deg``) and the response
        ``kink_k``.

    Returns
    -------
    ContactGrowthResult
    """
    require(problem, ContactGrowthProblem, "contact-growth")
    if tip_reading is None:  # the problem's own reading, validated with the run's options
        tip_reading = dict(problem.params).get("tip_reading")
    if kink_control is None:
        kink_control = dict(problem.params).get("kink_control")
    opts = ContactGrowthOptions.from_options({
        "criterion": criterion, "criteria": criteria, "criterion_parameters": criterion_parameters, "da": da,
        "insertions": insertions, "r_c": r_c, "steps": steps, "max_iter": max_iter, "rtol": rtol,
        "backend": backend, "event_tol": event_tol, "event_fraction": event_fraction, "backoff": backoff,
        "max_insertions_per_load": max_insertions_per_load, "plots": plots, "sif_method": sif_method,
        "radii": radii, "tip_reading": tip_reading, "strain_limit": strain_limit, "fields": fields,
        "fields_every": fields_every, "kink_control": kink_control, **ignored})
    criterion, criterion_parameters, steps = opts.criterion, opts.criterion_parameters, opts.steps
    max_iter, rtol, backend, event_tol = opts.max_iter, opts.rtol, opts.backend, opts.event_tol
    event_fraction, backoff, max_insertions_per_load = opts.event_fraction, opts.backoff, opts.max_insertions_per_load
    plots, sif_method, radii, reading = opts.plots, opts.sif_method, opts.radii, opts.reading
    params = dict(problem.params)
    max_insert = opts.insertions if opts.insertions is not None else int(params.get("insertions") or 10)
    h_c = params.get("h_cohesive")
    r_c = opts.r_c if opts.r_c is not None else (criterion_parameters or {}).get("r_c", params.get("r_c"))
    if (opts.da is None and not params.get("da") or r_c is None) and h_c is None:
        raise ParameterError("da / r_c", (opts.da or params.get("da") or None, r_c), "given, or a problem "
                             "parameter h_cohesive (cohesive element size) to default them to 4 h_cohesive")
    da = crack_increment(opts.da, problem_da=params.get("da"), h=h_c, elements=4.0)
    r_c = number("r_c", r_c if r_c is not None else 4.0 * float(h_c), gt=0.0)
    sources = {"williams": "k", "energy": "fields", "zone": "k"}
    other = "energy" if reading == "williams" else "williams"
    crits = make_criteria(opts.criteria, criterion_parameters, r_c=r_c, source=sources[reading])
    others = ({other: make_criteria([criterion], criterion_parameters, r_c=r_c, source=sources[other])[criterion]}
              if sif_method == "fit" else {})  # the driving criterion in the other reading, for the record
    cracks = list(problem.growing_cracks())
    if not any(c.grow_ends for c in cracks):
        raise ParameterError("growing_cracks", cracks, "at least one CohesiveCrack with grow_ends")
    setup = problem.contact_setup(cracks)
    model = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    name = problem.growing_body or next(
        (b.name for b in model.mb.bodies if b.interfaces), None)
    if name is None:
        raise ParameterError("contact_setup", "no cohesive body", "a body with cohesive interfaces (Body(cohesive=...))")

    def body_of(m: ContactModel) -> tuple[int, Any]:
        i = m.mb.index(name)
        if i < 0:
            raise ParameterError("growing_body", name, "a deformable body")
        b = m.mb.bodies[i]
        if len(b.interfaces) < len(cracks):
            raise ParameterError("contact_setup", len(b.interfaces), f"one cohesive interface per growing crack "
                                 f"({len(cracks)}) on body {name!r}")
        return i, b

    ib, body = body_of(model)
    t_end = float(setup.t_end)
    n_steps = steps if steps is not None else int(setup.steps)
    dt0 = t_end / n_steps
    dt_min, event_min = dt0 / 64.0, dt0 / 16.0
    try:
        domain = problem.domain()
    except ProblemError:  # no body outline (the Problem default): the run does not stop at the boundary
        domain = None
    names = list(opts.criteria)
    kink_rule = make_kink_control(opts.kink_control)
    last_laid = {"theta": math.nan}  # the kink laid at the last insertion
    result = ContactGrowthResult(criterion, tuple(names), da, r_c, sif_method=sif_method, tip_reading=reading,
                                 problem=problem.name, parameters=params)
    if body.large_deformation:
        result.notes.append(f"finite strain in the growing body: tip read by {reading!r} (r_c = {r_c:g}; "
                            f"Williams ring at |Grad u| <= {opts.strain_limit:g})")
    writer = RunWriter.open(out, plots=plots, fields=opts.fields)
    recorder = FieldRecorder(writer, opts.fields_every)
    t_start = time.perf_counter()

    # the start: equilibrium at t = 0 (initial penetrations), fresh histories
    for pr in model.pairs:
        pr.reset()
    for _, ci in model.mb.interfaces:
        ci.reset()
    x = np.zeros(model.mb.ndofs)
    ok0, x_eq, _, _, _ = newton(model, x, 0.0, max_iter=max_iter, rtol=rtol, backend=backend)
    if ok0:
        x = x_eq
    stepper = _Stepper(model, x, 0.0)
    book = {"remesh": 0.0, "U_jump": 0.0}
    counters = {"row": 0, "steps": 0, "insertions": 0, "cutbacks": 0}
    last_theta = {n: math.nan for n in names}
    last_e = {"U_S": 0.0, "U_coh": 0.0, "U_G": 0.0, "U_f": 0.0}

    def ends(m: ContactModel) -> list[tuple[int, int]]:
        return [(k, e) for k, c in enumerate(cracks) for e in c.grow_ends]

    def critical(m: ContactModel, trial: bool = False) -> float:
        _, b = body_of(m)
        return max((body_criticality(b.interfaces[k], e, trial) for k, e in ends(m)), default=0.0)

    def row(event: str, m: ContactModel, x: np.ndarray, t: float, e: dict, its: int = 0) -> dict:
        last_e.update({k: e[k] for k in last_e})
        W = stepper.W
        total = e["U_S"] + e["U_coh"] + e["U_G"] + e["U_f"] + book["U_jump"]
        scale = max(abs(W), abs(e["U_S"]) + abs(e["U_coh"]) + abs(e["U_G"]) + abs(e["U_f"]), 1e-300)
        _, b = body_of(m)
        tip = cracks[0].path.tip(cracks[0].grow_ends[0])[0] if cracks[0].grow_ends else (math.nan, math.nan)
        r = {"step": counters["row"], "event": event, "t": t,
             "force": float(problem.contact_force(m)),
             "displacement": float(problem.contact_displacement(t)),
             **problem.contact_columns(m, x, t),
             "W_ext": W, "U_S": e["U_S"], "U_coh": e["U_coh"], "U_G": e["U_G"], "U_f": e["U_f"],
             "remesh_energy": book["remesh"], "U_jump": book["U_jump"],
             "energy_error": (W + book["remesh"] - total) / scale if W != 0 or total != 0 else 0.0,
             "crack_length": float(sum(c.path.length for c in cracks)),
             "broken_length": float(problem.broken_length(b)),
             "leading_criticality": critical(m), "tip_x": float(tip[0]), "tip_y": float(tip[1]),
             "theta_deg": math.degrees(last_laid["theta"]),
             **{f"theta_{n}_deg": math.degrees(last_theta.get(n, math.nan)) for n in names},
             **tip_columns(result.kinks),
             "iterations": its, "cutbacks": counters["cutbacks"], "insertions": counters["insertions"],
             "dofs": m.mb.ndofs, "wall_time": time.perf_counter() - t_start}
        for pname, f in stepper.forces.items():
            for key in ("normal", "tangential", "active", "slipping"):
                r[f"{pname}:{key}"] = f[key]
        r.update(stepper.diag)
        result.history.append(r)
        writer.row(r)
        recorder.state(counters["row"], event, m, x)
        counters["row"] += 1
        return r

    def kink_after(m: ContactModel, x: np.ndarray, grown_ends: list[tuple[int, int, int]]) -> None:
        """Record the driving criterion's kink at each new tip in equilibrium (``theta_after_deg``)."""
        i, b = body_of(m)
        tips = [(cracks[k].path, e, b.interfaces[k]) for k, e, _ in grown_ends]
        after = kinks_at_new_tips(m, i, b, x[m.mb.offsets[i]:m.mb.offsets[i + 1]], tips,
                                  criterion=crits[criterion], sif_method=sif_method, radii=radii, domain=domain,
                                  strain_limit=opts.strain_limit, zone=reading == "zone")
        for (_, _, j), (theta, why) in zip(grown_ends, after):
            result.kinks[j]["theta_after_deg"] = math.degrees(theta)
            if why:
                result.kinks[j]["theta_after_failed"] = why

    def insert(m: ContactModel, x: np.ndarray, t: float) -> tuple[ContactModel, np.ndarray, float, int]:
        """One round of insertions at the critical ends; the re-equilibrated model, state and ``t``."""
        i, b = body_of(m)
        u_b = x[m.mb.offsets[i]:m.mb.offsets[i + 1]]
        pre = body_fields(b, u_b)
        grown_ends: list[tuple[int, int, int]] = []  # (crack, end, its record in result.kinks)
        for k, e in ends(m):
            if body_criticality(b.interfaces[k], e) < 1.0:
                continue
            try:
                tip, thetas, alt, fit = read_tip(m, i, b, u_b, cracks[k].path, e, b.interfaces[k], criteria=crits,
                                                 others=others, sif_method=sif_method, radii=radii, domain=domain,
                                                 strain_limit=opts.strain_limit, pre=pre,
                                                 fit_required=reading == "williams", zone=reading == "zone")
            except FitFailed as exc:
                raise Stop(f"the Williams fit failed at the tip of crack {k} (end {e}): {exc}")
            th = thetas[criterion]
            if not math.isfinite(th):
                raise Stop(f"the criterion {criterion!r} gave no direction at the tip of crack {k} (end {e})")
            laid = kink_rule.step((k, e), tip.direction, th)
            last_laid["theta"] = laid.laid
            last_theta.update(thetas)
            result.kinks.append({"row": counters["row"], "t": t, "crack": k, "end": e, "x": tip.position[0],
                                 "y": tip.position[1], "direction_deg": math.degrees(tip.direction),
                                 "theta_deg": math.degrees(laid.laid), "kink_k": laid.k, "reading": reading,
                                 f"theta_{reading}_deg": math.degrees(th),
                                 **{f"theta_{r}_deg": math.degrees(v) for r, v in alt.items()},
                                 **{f"theta_{n}_deg": math.degrees(v) for n, v in thetas.items()},
                                 **{f"fit_{key}": v for key, v in fit.items()}})
            if reading == "zone" and fit.get("zone_trusted") is False:  # said, not silently used
                result.notes.append(f"insertion {counters['insertions'] + 1} (t = {t:.6g}): the zone reading of "
                                    f"the tip's K cannot be vouched for ({fit.get('zone_untrusted_why')})")
            elif reading != "zone" and fit.get("trusted") is False:
                result.notes.append(f"insertion {counters['insertions'] + 1} (t = {t:.6g}): the tip's K is from "
                                    f"a fit that cannot be vouched for ({fit.get('untrusted_why')})")
            grown = cracks[k].extended(e, da, tip.direction + laid.laid)
            pos, _ = grown.path.tip(e)
            if domain is not None and (not domain.contains(pos[None])[0]
                                       or float(domain.distance_to_boundary(pos[None])[0]) < 0.5 * da):
                raise Stop(f"the cohesive tip reached the boundary {domain.nearest_boundary(pos)[0]!r}")
            cracks[k] = grown
            grown_ends.append((k, e, len(result.kinks) - 1))
        try:
            st = problem.contact_setup(cracks)
        except GeometryError as exc:
            raise Stop(f"the grown geometry could not be meshed: {exc}")
        new = ContactModel(st.bodies, st.pairs, st.rigid)
        x_new, how = transfer_state(m, new, x)
        result.friction_transfer = ", ".join(f"{k}: anchors {v}" for k, v in how.items())
        before = last_e["U_S"] + last_e["U_coh"] + last_e["U_G"] + last_e["U_f"]
        snap = new.snapshot()
        t_eq, ok, its, why = t, False, 0, ""
        for t_try, iters in [(t, max_iter), (t, 3 * max_iter)] + (
                [(max(t - q * dt0, 0.0), 3 * max_iter) for q in (0.25, 0.5, 1.0)] if backoff else []):
            new.restore(snap)
            ok, x_a, its, _, why = newton(new, x_new, t_try, max_iter=iters, rtol=rtol, backend=backend)
            if ok:
                t_eq = t_try
                break
        if not ok:
            raise Stop(f"equilibrium could not be restored after an insertion at t = {t:.6g}: {why}")
        kink_after(new, x_a, grown_ends)
        old_state = stepper.state
        stepper.restart(new, x_a, t_eq)  # evaluates the contact points of x_a
        e = stepper.commit(x_a, t_eq)
        after = e["U_S"] + e["U_coh"] + e["U_G"] + e["U_f"]
        if t_eq != t:
            # the tool moved back: its work at the new equilibrium's forces, the rest released (snap-back)
            w = sum(float(a @ (o1 - o0)) for a, o1, o0 in
                    zip(new.rigid_forces(), new.rigid_offsets(t_eq), old_state["off"]))
            fx, vals = new.mb.fixed(t_eq)
            _, vals0 = new.mb.fixed(t)
            w += float(stepper.state["r_int"][fx] @ (vals - vals0))
            stepper.W += w
            book["U_jump"] += w - (after - before)
            result.notes.append(f"unstable growth at t = {t:.6g}: equilibrium after the insertion found at "
                                f"t = {t_eq:.6g}; energy released {w - (after - before):.4g} booked as U_jump")
        else:
            book["remesh"] += after - before
        stepper.forces = {pr.name: pr.forces() for pr in new.pairs}
        counters["insertions"] += 1
        row("insertion", new, x_a, t_eq, e, its)
        return new, x_a, t_eq, its

    e0 = stepper.energies(x)
    row("start", model, x, 0.0, e0)

    def on_error() -> None:
        result.insertions, result.steps, result.cutbacks = (counters["insertions"], counters["steps"],
                                                            counters["cutbacks"])
        result.wall_time = time.perf_counter() - t_start
        result.paths = [c.path for c in cracks]
        finish_contact_growth(writer, result, stepper.model, stepper.state["x"], stepper.state["t"], recorder)

    incs = ContactIncrements(stepper, max_iter=max_iter, rtol=rtol, backend=backend, multipliers=False)
    # the one stepper (an empty schedule, t_end <= 0, takes no step)
    steps_ = LoadStepper(incs, stepping_options(t_end, n_steps), model) if t_end > 0 else None

    def accept(step: StepResult) -> bool | Redo:
        """Event control: first touch, stick-slip transitions, damage onset at the leading point."""
        m, x_new, t, t_new = stepper.model, step.u, step.lam0, step.lam1
        stepper.evaluate(x_new, t_new)  # the trial histories and contact points of the converged state
        forces = {pr.name: pr.forces() for pr in m.pairs}
        redo = None
        if event_fraction is not None and t_new - t > event_min * (1 + 1e-9):
            if event_jump(m.pairs, forces, stepper.forces) > event_fraction:
                redo = max(0.5 * (t_new - t), event_min)
        m_old, m_new = critical(m), critical(m, trial=True)
        if redo is None and m_old < 1.0 and m_new > 1.0 + event_tol and t_new - t > 4 * dt_min:
            frac = float(np.clip((1.0 - m_old) / max(m_new - m_old, 1e-300), 0.1, 0.9))
            redo = max(frac * (t_new - t), dt_min)
        return True if redo is None else Redo(redo)

    def on_converged(step: StepResult) -> None:
        """Book the step, its row; the insertions at the critical ends (the stepper goes on from their state)."""
        counters["cutbacks"] = steps_.result.cutbacks
        m, x, t, its = stepper.model, step.u, step.lam1, step.iterations
        e = stepper.accept(x, t)
        counters["steps"] += 1
        r = row("step", m, x, t, e, its)
        if progress is not None:
            progress(counters["insertions"], max_insert, f"t={t:.4g} its={its} F={r['force']:.4g}")
        for _ in range(max_insertions_per_load):
            if critical(m) < 1.0:
                break
            if counters["insertions"] >= max_insert:
                raise Stop(f"maximum number of insertions reached ({max_insert})")
            m, x, t, _ = insert(m, x, t)
            steps_.restart(x, None, t, model=m)
            if progress is not None:
                progress(counters["insertions"], max_insert,
                         f"insertion {counters['insertions']} at t={t:.4g}: {criterion} kink "
                         f"{math.degrees(last_theta[criterion]):+.2f} deg")
        else:
            raise Stop(f"{max_insertions_per_load} insertions at one t: unstable growth")

    with recording(result, lambda: stop_location(result, counters["row"]), on_error):
        try:
            if steps_ is not None:
                steps_.run(x, None, t_end, accept=accept, on_converged=on_converged, keep_steps=False)
        except NonlinearSolverError as err:
            if err.reason != "min-increment":
                raise
            raise Stop(f"step to t={err.last.lam1:.6g} failed ({err.last.message}); "
                       f"increment below dt_min={dt_min:.3g}")
        finally:
            if steps_ is not None and steps_.result is not None:
                counters["cutbacks"] = steps_.result.cutbacks
        result.stop_reason = "end of schedule"
    result.paths = [c.path for c in cracks]
    result.model, result.x = stepper.model, stepper.state["x"]
    result.insertions, result.steps, result.cutbacks = counters["insertions"], counters["steps"], counters["cutbacks"]
    result.wall_time = time.perf_counter() - t_start
    try:
        result.extra.update(problem.contact_summary(result))
    except Exception as exc:  # the problem's figures are extras: keep the run
        result.notes.append(f"contact_summary failed: {exc}")
    result.out = None if writer.out is None else str(writer.out)
    finish_contact_growth(writer, result, stepper.model, stepper.state["x"], stepper.state["t"], recorder)
    return result


def contact_growth_analysis(problem: Any, *, out: Any = None, progress: Callable | None = None, **options: Any):
    """``crackkit run`` entry point of problems with ``analysis = "contact-growth"``."""
    return grow_contact(problem, out=out, progress=progress, **options)


class ContactGrowthAnalysis(Analysis):
    """``analysis = "contact-growth"``: cohesive insertion in bodies in contact."""

    name = "contact-growth"
    problem_type = ContactGrowthProblem
    run = staticmethod(contact_growth_analysis)

    def check(self, **options: Any) -> None:
        """Validate the run options before the output folder is touched (:class:`ContactGrowthOptions`)."""
        ContactGrowthOptions.from_options(options)
