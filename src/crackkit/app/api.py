"""The Python API: the same reach as the command line.

>>> from crackkit.api import run
>>> result = run("sent", criterion="mts", steps=3, parameters={"a": 0.3}, out=None)  # doctest: +SKIP
>>> result.paths[0].points  # doctest: +SKIP
"""
from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import Any, Sequence

from ..analyses.base import analysis_for
from ..errors import ParameterError
from ..io.runfiles import check_out, stop_reason, summary_on_stop
from ..analyses.lefm_growth import GrowthOptions, GrowthResult, grow, run_lefm_growth  # noqa: F401  (public names)
from ..validate import boolean
from ..plugin.manager import components
from .parallel import iter_jobs
from ..io.compare import write_comparison


def make_problem(problem: str | Any, parameters: dict | None = None):
    """A problem instance from a registered name (or pass an instance through)."""
    if not isinstance(problem, str):
        return problem

    return components().problems.create(problem, **(parameters or {}))


def build_problem(name: str | None, config: dict, overrides: dict) -> tuple[str, Any]:
    """The problem named by ``name`` (or the config's ``problem``) with the config's parameters and ``overrides``.

    Parameters
    ----------
    name : str or None
        Registered problem name; ``None`` takes ``config["problem"]``.
    config : dict
        A loaded config file (:func:`crackkit.app.config.load_config`).
    overrides : dict
        Parameters that win over the config's ``[parameters]`` (the ``--set`` flags).

    Returns
    -------
    tuple
        ``(name, problem)``.
    """
    if not name:
        name = config.get("problem")
    if not name:
        raise ParameterError("problem", None, "a problem name (argument or 'problem' in the config)")
    params = {**config.get("parameters", {}), **overrides}
    return name, make_problem(name, params)


def default_out(problem_name: str) -> Path:
    """A new folder named after the problem and the time."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    p = Path(f"{problem_name}-{stamp}")
    k = 1
    while p.exists():
        p = Path(f"{problem_name}-{stamp}-{k}")
        k += 1
    return p


def run(problem: str | Any, *, criterion: str | None = None, criteria: Sequence[str] = (), parameters: dict | None = None,
        criterion_parameters: dict | None = None, da: float | None = None, da_relative: bool | None = None,
        adaptive: bool | None = None, corrector: bool | None = None, steps: int | None = None,
        max_length: float | None = None, solver: str = "auto", sif_method: str | None = None,
        sif_radius: float | None = None, out: str | Path | None = None, overwrite: bool = False,
        fields: bool = True, plots: bool = True, progress=None, **options: Any) -> GrowthResult | Any:
    """Run ``problem``: grow its crack(s) (LEFM), or run the problem's own analysis.

    ``criterion`` defaults to the analysis's own (``mts`` for LEFM growth,
    ``msed`` for cohesive insertion), ``steps`` to 10 growth steps (LEFM) or
    the problem's own count.

    The problem's ``analysis`` (``"lefm-growth"``, the default, returns a
    :class:`GrowthResult`; ``"cohesive"``, ``"contact"``, ``"static"``,
    ``"contact-growth"``, or a plug-in's, see ``crackkit plugins``) is looked up
    in the registry of analyses and handed the problem with the options given
    here (those left at None or empty are not passed: the analysis's own
    defaults hold; any further ``**options`` of that analysis too); it returns
    its result (a :class:`crackkit.analyses.base.RunResult`: ``summary()``,
    ``history``, ``paths``). An unknown analysis name lists the registered ones.

    With ``out`` the run's files are written there (``history.csv``,
    ``path.csv``, ``summary.json``, ``fields/``, PNG plots). ``out`` is
    checked before any work starts (:func:`crackkit.io.runfiles.check_out`): it
    must be a folder that can be created and written, and empty unless
    ``overwrite=True``, which first removes the files crackkit writes there
    (other files stay). A run that stops part-way (an error, Ctrl-C) keeps
    its finished steps and writes ``summary.json`` with the ``stop_reason``
    (``"interrupted"``, or the error on one line) and ``last_step``, and the
    plots of what it has, then raises.
    """
    prob = make_problem(problem, parameters)
    analysis = analysis_for(getattr(prob, "analysis", "lefm-growth"))  # a plug-in's object may not say: LEFM
    analysis.check_problem(prob)  # one line naming what the problem must define, before out is touched
    given = {"criterion": criterion, "criteria": tuple(criteria) or None, "criterion_parameters": criterion_parameters,
             "da": da, "da_relative": da_relative, "adaptive": adaptive, "corrector": corrector, "steps": steps,
             "max_length": max_length, "solver": solver, "sif_method": sif_method, "sif_radius": sif_radius,
             "fields": fields, "plots": plots}
    kw = {k: v for k, v in {**given, **options}.items() if v is not None}
    analysis.check(**kw)
    if out is not None:
        check_out(out, overwrite=boolean("overwrite", overwrite))
    with summary_on_stop(out, prob):
        return analysis.run(prob, out=out, progress=progress, **kw)


def _run_one(kwargs: dict) -> dict:
    res = run(**kwargs)
    return {"criterion": kwargs["criterion"], "summary": res.summary(),
            "paths": [c.points.tolist() for c in res.paths], "history": res.history}


def _not_run(criterion: str, why: str) -> dict:
    """The record of a compared run that did not finish (``compare.csv`` says why)."""
    return {"criterion": criterion, "paths": [], "history": [],
            "summary": {"steps": "", "stop_reason": f"not finished: {why}", "final_length": [], "wall_time": ""}}


def compare(problem: str, criteria: Sequence[str], *, workers: int | None = None, out: str | Path | None = None,
            overwrite: bool = False, scheduler: str = "process", address: str | None = None,
            progress=None, **kwargs) -> list[dict]:
    """Run ``problem`` once per criterion, in parallel processes (one gmsh per process).

    ``scheduler="dask"`` (with a scheduler ``address``, or a local cluster)
    sends the runs to a Dask cluster instead of the local process pool.

    Returns one dict per criterion with its summary, paths and history; with
    ``out`` also writes ``compare.csv`` and ``compare_paths.png`` there and each
    run's files in ``out/<criterion>/``. ``out`` is checked first, as by
    :func:`run` (``overwrite`` clears crackkit's files in it, the runs' folders included).
    ``progress(done, total, message)``, if given, is called as each run finishes.
    """
    if out is not None:
        make_problem(problem, kwargs.get("parameters"))  # bad input fails before the folder is touched
        check_out(out, overwrite=boolean("overwrite", overwrite))
    jobs = []
    for c in criteria:
        kw = dict(kwargs, problem=problem, criterion=c, criteria=tuple(criteria), overwrite=overwrite)
        kw["out"] = None if out is None else str(Path(out) / c)
        jobs.append(kw)
    found: dict[int, dict] = {}
    if progress is not None:
        progress(0, len(jobs), "started")
    try:
        for i, res in iter_jobs(_run_one, jobs, workers=workers, scheduler=scheduler, address=address):
            found[i] = res
            if progress is not None:
                s = res["summary"]
                progress(len(found), len(jobs), f"{res['criterion']}: {s.get('steps', '?')} steps, "
                         f"{str(s.get('stop_reason', ''))[:60]}")
    except BaseException as exc:  # Ctrl-C or a failed run: the table of what finished, then re-raise
        if out is not None:
            why = stop_reason(exc, f"{len(found)} of {len(jobs)} runs done")
            write_comparison(Path(out), problem, [found.get(i, _not_run(c, why)) for i, c in enumerate(criteria)])
        raise
    results = [found[i] for i in range(len(jobs))]
    if out is not None:
        write_comparison(Path(out), problem, results)
    return results
