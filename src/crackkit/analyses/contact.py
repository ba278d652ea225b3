"""``crackkit run`` for problems with ``analysis = "contact"``, and the run files.

A contact problem provides ``contact_setup() ->``
:class:`~crackkit.contact.solver.ContactSetup` (bodies, rigid surfaces,
pairs, schedule) and, optionally, ``contact_summary(result) -> dict`` with
its own figures (Hertz half-width, forces of the sliding block, ...).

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

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np

from .base import register_analysis
from ..contact.solver import ContactModel, ContactResult, StepRecord, solve

__all__ = ["run_contact", "ContactWriter", "nodal_contact_fields"]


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
        from ..contact.search import shape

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


class ContactWriter:
    """Writes ``history.csv``, VTU fields and ``summary.json`` of a contact run."""

    def __init__(self, out: Any, fields: bool = True):
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self.fields = fields
        self._csv = None
        self._writer = None
        self._series: list[dict] = []
        self.result: ContactResult | None = None

    def step(self, result: ContactResult, rec: StepRecord) -> None:
        self.result = result  # what there is, should the run stop part-way
        row = rec.row()
        if self._writer is None:
            self._csv = open(self.out / "history.csv", "w", newline="")
            self._writer = csv.DictWriter(self._csv, fieldnames=list(row), extrasaction="ignore")
            self._writer.writeheader()
        self._writer.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in row.items()})
        self._csv.flush()
        if self.fields:
            self._write_fields(result, rec)

    def _write_fields(self, result: ContactResult, rec: StepRecord) -> None:
        import meshio

        model = result.model
        folder = self.out / "fields"
        folder.mkdir(exist_ok=True)
        pts_all, cells, body_id, data = [], [], [], {}
        nodal = nodal_contact_fields(model)
        off = 0
        for i, b in enumerate(model.mb.bodies):
            m = b.skmesh
            nd = b.model.basis.nodal_dofs[0]
            x = result.x[model.mb.offsets[i]:model.mb.offsets[i + 1]]
            u = np.stack([x[2 * nd], x[2 * nd + 1]], axis=1)
            p = b.model.basis.doflocs[:, nd].T
            pts_all.append(np.c_[p, np.zeros(len(p))])
            cells.append(m.t.T + off)
            body_id.append(np.full(m.t.shape[1], i))
            data.setdefault("displacement", []).append(np.c_[u, np.zeros(len(u))])
            for k, v in nodal[i].items():
                data.setdefault(k, []).append(v)
            off += len(p)
        mesh = meshio.Mesh(np.vstack(pts_all), [("triangle", np.vstack(cells))],
                           point_data={k: np.concatenate(v) for k, v in data.items()},
                           cell_data={"body": [np.concatenate(body_id)]})
        name = f"step_{rec.step:04d}.vtu"
        meshio.write(folder / name, mesh)
        # the slave integration points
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
            cm = meshio.Mesh(np.c_[X, np.zeros(len(X))], [("vertex", np.arange(len(X))[:, None])],
                             point_data={"pressure": np.concatenate(ps), "shear": np.concatenate(ts),
                                         "gap": np.concatenate(gs), "slip_state": np.concatenate(ss)})
            meshio.write(folder / f"contact_{rec.step:04d}.vtu", cm)
        self._series.append({"name": f"fields/{name}", "time": rec.t})
        (self.out / "fields.vtu.series").write_text(
            json.dumps({"file-series-version": "1.0", "files": self._series}, indent=1))

    def finish(self, summary: dict) -> None:
        if self._csv is not None:
            self._csv.close()
        from ..io.runfiles import write_summary

        write_summary(self.out, summary)


def run_contact(problem: Any, *, out: Any = None, progress: Any = None, steps: int | None = None,
                solver: str | None = None, fields: bool = True, **options: Any) -> ContactResult:
    """Build the problem's contact model, run its schedule and write the run files.

    Parameters
    ----------
    problem : object
        Provides ``contact_setup()`` and optionally ``contact_summary(result)``.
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
    setup = problem.contact_setup()
    model = ContactModel(setup.bodies, setup.pairs, setup.rigid)
    writer = ContactWriter(out, fields) if out is not None else None
    try:
        res = solve(model, t_end=setup.t_end, steps=int(steps or setup.steps), backend=solver or "auto",
                    on_step=writer.step if writer else None, progress=progress,
                    seat_substeps=getattr(setup, "seat_substeps", 0))
    except BaseException as exc:  # an error or Ctrl-C: keep the steps done, say why and where in summary.json
        if writer is not None:
            from ..io.runfiles import stop_reason

            done = writer.result.steps if writer.result is not None else []
            part = writer.result.summary() if done else {"steps": 0}
            writer.finish({**part, "stop_reason": stop_reason(exc, f"step {done[-1].step + 1 if done else 1}"),
                           "problem": getattr(problem, "name", ""),
                           "parameters": dict(getattr(problem, "params", {}))})
        raise
    if hasattr(problem, "contact_summary") and res.steps:
        res.extra.update(problem.contact_summary(res))
    res.extra["problem"] = getattr(problem, "name", "")
    res.extra["parameters"] = dict(getattr(problem, "params", {}))
    res.extra["dofs"] = model.mb.ndofs
    res.extra["penalties"] = {pr.name: {"eps_N": pr.eps, "eps_T": pr.eps_t, "scheme": pr.scheme,
                                        "segmented": pr.segmented} for pr in model.pairs}
    if writer is not None:
        writer.finish(res.summary())
    return res


@register_analysis("contact")
def contact_analysis(problem: Any, *, out: Any = None, progress: Any = None, **options: Any) -> ContactResult:
    """Quasi-static frictional contact (:func:`run_contact`)."""
    keep = {k: options[k] for k in ("steps", "solver", "fields") if k in options}
    return run_contact(problem, out=out, progress=progress, **keep)
