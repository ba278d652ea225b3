"""``crackkit run`` for problems with ``analysis = "contact"``, and the run files.

A contact problem (:class:`crackkit.protocols.ContactProblem`) provides
``contact_setup() ->`` :class:`~crackkit.contact.solver.ContactSetup`
(bodies, rigid surfaces, pairs, schedule) and, optionally,
``contact_summary(result) -> dict`` with its own figures (Hertz half-width,
forces of the sliding block, ...; default none). The run options are
:class:`ContactOptions`.

Files written into ``out``:

``history.csv``
    One row per converged step: time, Newton iterations, cut-backs,
    ``W_ext``, ``U_S``, ``U_f``, the relative energy error, and per pair the
    normal and tangential contact forces, active and slipping points and the
    largest penetration; the reactions of each body.
``summary.json``
    :meth:`ContactResult.summary` plus the problem's summary.
``fields/step_NNNN.vtu`` (+ ``fields.vtu.series``)
    All bodies in their reference configuration, point data
    ``displacement``, ``contact_pressure``, ``contact_shear``, ``contact_slip``
    (accumulated slip) and ``contact_gap`` on the slave-surface vertices, cell
    data ``body``.
``fields/contact_NNNN.vtu``
    The slave integration points (vertex cells) at their current positions
    with ``pressure``, ``shear``, ``gap``, ``slip_state``.
"""
from __future__ import annotations

from dataclasses import dataclass, fields as dataclass_fields
from typing import Any

import numpy as np

from ..protocols import ContactProblem, require
from .base import RUN_OPTIONS, Analysis, Options, RunResult, option, recording
from ..contact.search import shape
from ..contact.solver import ContactModel, ContactResult, StepRecord, solve
from ..io.run_writer import RunWriter

__all__ = ["run_contact", "ContactRunResult", "ContactAnalysis", "ContactOptions", "contact_fields",
           "nodal_contact_fields", "body_field_data", "write_slave_points"]


@dataclass(frozen=True)
class ContactOptions(Options):
    """The run options of a contact run (the other run options are ignored)."""

    analysis = "contact"
    ignores = RUN_OPTIONS

    steps: int | None = option(None, kind="int", ge=1, doc="increments of the schedule (default the problem's)")
    solver: str = option("auto", doc="linear solver back-end")
    fields: bool = option(True, doc="write the VTU fields")


def nodal_contact_fields(model: ContactModel) -> list[dict[str, np.ndarray]]:
    """Per body, vertex values of pressure, shear, slip and gap on its slave surfaces."""
    out = []
    for b in model.mb.bodies:
        nv = b.model.basis.nodal_dofs.shape[1]
        out.append({k: np.zeros(nv) for k in ("contact_pressure", "contact_shear", "contact_slip", "contact_gap")})
    for pr in model.pairs:
        pts = pr.last
        surf = pr.slave
        if pts is None or surf.verts is None or len(pts.p) == 0:
            continue
        f = out[surf.owner]
        N, _, _ = shape(surf.nn, pts.xi)
        wN = N[:, :2] * pts.wj[:, None]
        v = surf.verts[pts.facet]
        nv = len(f["contact_pressure"])
        den = np.bincount(v.ravel(), weights=wN.ravel(), minlength=nv)
        ok = den > 0
        for key, val in (("contact_pressure", pts.p), ("contact_shear", pts.tau), ("contact_gap", pts.gap)):
            num = np.bincount(v.ravel(), weights=(wN * val[:, None]).ravel(), minlength=nv)
            f[key][ok] = num[ok] / den[ok]
        slip = pr.history.nodal_slip()[:, :2]
        cnt = np.bincount(surf.verts.ravel(), minlength=nv)
        s = np.bincount(surf.verts.ravel(), weights=slip.ravel(), minlength=nv)
        f["contact_slip"][cnt > 0] = s[cnt > 0] / cnt[cnt > 0]
    return out


@dataclass
class ContactRunResult(RunResult, ContactResult):
    """A contact run: the :class:`~crackkit.contact.solver.ContactResult` of the schedule, a :class:`RunResult`."""

    analysis = "contact"

    def summary(self) -> dict:
        """:meth:`ContactResult.summary` (with the problem's figures in ``extra``)."""
        return ContactResult.summary(self)


def body_field_data(model: ContactModel, x: np.ndarray) -> tuple[np.ndarray, list, dict, dict]:
    """``(points, cells, point_data, cell_data)`` of all bodies in their reference configuration.

    The vertices of every body, one after the other (body ``i``'s vertex ``k`` is point
    ``offset_i + k``), one ``triangle`` block, point data ``displacement`` and the slave-surface
    fields of :func:`nodal_contact_fields`, cell data ``body`` (the body's index); for
    :meth:`~crackkit.io.run_writer.RunWriter.field_step`.
    """
    pts_all, cells, body_id, data = [], [], [], {}
    nodal = nodal_contact_fields(model)
    off = 0
    for i, b in enumerate(model.mb.bodies):
        m = b.skmesh
        nd = b.model.basis.nodal_dofs[0]
        xb = x[model.mb.offsets[i]:model.mb.offsets[i + 1]]
        u = np.stack([xb[2 * nd], xb[2 * nd + 1]], axis=1)
        p = b.model.basis.doflocs[:, nd].T
        pts_all.append(p)
        cells.append(m.t.T + off)
        body_id.append(np.full(m.t.shape[1], i))
        data.setdefault("displacement", []).append(u)
        for k, v in nodal[i].items():
            data.setdefault(k, []).append(v)
        off += len(p)
    return (np.vstack(pts_all), [("triangle", np.vstack(cells))], {k: np.concatenate(v) for k, v in data.items()},
            {"body": [np.concatenate(body_id)]})


def write_slave_points(writer: RunWriter, name: str, model: ContactModel) -> None:
    """``out/name``: the slave integration points of every pair (vertex cells, current positions).

    Point data ``pressure``, ``shear``, ``gap``, ``slip_state`` (0 open, 1 stick, 2 slip) of the last
    evaluation; nothing when no pair has points.
    """
    xs, ps, ts, gs, ss = [], [], [], [], []
    for pr in model.pairs:
        q = pr.last
        if q is None or len(q.p) == 0:
            continue
        xs.append(q.x)
        ps.append(q.p)
        ts.append(q.tau)
        gs.append(q.gap)
        ss.append(np.where(q.p > 0, np.where(q.slip, 2, 1), 0))
    if xs:
        X = np.vstack(xs)
        writer.field_file(name, X, [("vertex", np.arange(len(X))[:, None])],
                          point_data={"pressure": np.concatenate(ps), "shear": np.concatenate(ts),
                                      "gap": np.concatenate(gs), "slip_state": np.concatenate(ss)})


def contact_fields(model: ContactModel, x: np.ndarray, step: int, writer: RunWriter, t: float) -> None:
    """``fields/step_NNNN.vtu`` (all bodies, reference configuration) and ``fields/contact_NNNN.vtu``."""
    points, cells, pd, cd = body_field_data(model, x)
    writer.field_step(step, points, cells, point_data=pd, cell_data=cd, time=t)
    write_slave_points(writer, f"fields/contact_{step:04d}.vtu", model)


def run_contact(problem: Any, *, out: Any = None, progress: Any = None, steps: int | None = None,
                solver: str | None = None, fields: bool = True, **options: Any) -> ContactResult:
    """Build the problem's contact model, run its schedule and write the run files.

    Parameters
    ----------
    problem : ContactProblem
        Provides ``contact_setup()`` and optionally ``contact_summary(result)``
        (:class:`crackkit.protocols.ContactProblem`).
    out : path, optional
        Output folder (nothing is written without it).
    progress : callable, optional
    steps : int, optional
        Overrides the problem's number of steps.
    solver : str, optional
        Linear solver back-end.
    fields : bool
        Write VTU fields.
    """
    require(problem, ContactProblem, "contact")
    setup = problem.contact_setup()
    model = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    writer = RunWriter.open(out, fields=fields, digits=10)
    partial: list[ContactResult] = []

    def on_step(result: ContactResult, rec: StepRecord) -> None:
        partial[:] = [result]  # what there is, should the run stop part-way
        writer.row(rec.row())
        if writer.fields:
            contact_fields(result.model, result.x, rec.step, writer, rec.t)

    problem_info = {"problem": problem.name, "parameters": dict(problem.params)}
    part = ContactRunResult(model, np.zeros(0), **problem_info)

    def on_error() -> None:
        done = partial[0].steps if partial else []
        head = partial[0].summary() if done else {"steps": 0}
        writer.finish({**head, "stop_reason": part.stop_reason, **problem_info})

    with recording(part, lambda: f"step {partial[0].steps[-1].step + 1 if partial and partial[0].steps else 1}",
                   on_error):
        res = solve(model, t_end=setup.t_end, steps=int(steps or setup.steps), backend=solver or "auto",
                    on_step=on_step if out is not None else None, progress=progress,
                    seat_substeps=getattr(setup, "seat_substeps", 0))
    if res.steps:
        res.extra.update(problem.contact_summary(res))
    res.extra["problem"] = problem.name
    res.extra["parameters"] = dict(problem.params)
    res.extra["dofs"] = model.mb.ndofs
    res.extra["penalties"] = {pr.name: {"eps_N": pr.eps, "eps_T": pr.eps_t, "scheme": pr.scheme,
                                        "segmented": pr.segmented} for pr in model.pairs}
    result = ContactRunResult(**{f.name: getattr(res, f.name) for f in dataclass_fields(ContactResult)}, **problem_info,
                              history=[r.row() for r in res.steps], out=None if out is None else str(out))
    writer.finish(result.summary())
    return result


def contact_analysis(problem: Any, *, out: Any = None, progress: Any = None, **options: Any) -> ContactResult:
    """Quasi-static frictional contact (:func:`run_contact`)."""
    opts = ContactOptions.from_options(options)
    return run_contact(problem, out=out, progress=progress, steps=opts.steps, solver=opts.solver,
                       fields=opts.fields)


class ContactAnalysis(Analysis):
    """``analysis = "contact"``: quasi-static frictional contact."""

    name = "contact"
    problem_type = ContactProblem
    run = staticmethod(contact_analysis)

    def check(self, **options: Any) -> None:
        """Validate the run options before the output folder is touched (:class:`ContactOptions`)."""
        ContactOptions.from_options(options)
